#include "algo/diffusion.hpp"

#include <opencv2/core/hal/intrin.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>

namespace roomsense::algo {
namespace {

constexpr std::uint8_t kLeft = 1, kRight = 2, kUp = 4, kDown = 8, kFree = 16;

inline float bit(std::uint8_t links, std::uint8_t b) { return (links & b) != 0 ? 1.0f : 0.0f; }

// The couplings of a links byte as floats (a table lookup instead of four bit tests per pixel).
struct Couplings {
    float left, right, up, down;
};
struct CouplingTable {
    Couplings entry[32];
    constexpr CouplingTable() : entry{} {
        for (int m = 0; m < 32; ++m)
            entry[m] = Couplings{(m & kLeft) ? 1.0f : 0.0f, (m & kRight) ? 1.0f : 0.0f, (m & kUp) ? 1.0f : 0.0f,
                                 (m & kDown) ? 1.0f : 0.0f};
    }
};
constexpr CouplingTable kCouplings;

inline int link_count(std::uint8_t links) {
    return ((links & kLeft) != 0) + ((links & kRight) != 0) + ((links & kUp) != 0) + ((links & kDown) != 0);
}

// Union-find with the smaller index as the root, so that parent[p] <= p always holds and one pass in
// index order flattens every tree.
inline std::int32_t find_root(std::int32_t* parent, std::int32_t p) {
    while (parent[p] != p) {
        parent[p] = parent[parent[p]];  // path halving
        p = parent[p];
    }
    return p;
}

inline void unite(std::int32_t* parent, std::int32_t a, std::int32_t b) {
    a = find_root(parent, a);
    b = find_root(parent, b);
    if (a < b) parent[b] = a;
    else if (b < a) parent[a] = b;
}

}  // namespace

Diffusion::Diffusion(const DiffusionConfig& cfg, cv::Size size, Arena& arena) : cfg_(cfg) {
    if (cfg.levels < 1 || cfg.levels > 8) throw std::invalid_argument("diffusion.levels must be 1..8");
    if (cfg.max_iterations < 1) throw std::invalid_argument("diffusion.max_iterations must be >= 1");
    if (cfg.block_px < 4 || cfg.block_px > kMaxBlock) throw std::invalid_argument("diffusion.block_px must be 4..256");
    if (!(cfg.abs_err_tol_px > 0)) throw std::invalid_argument("diffusion.abs_err_tol_px must be > 0");
    if (cfg.filtering && !(cfg.data_weight > 0)) throw std::invalid_argument("diffusion.data_weight must be > 0");
    if (size.width < 1 || size.height < 1) throw std::invalid_argument("diffusion: empty image size");
    const int T = cfg.block_px;
    int w = size.width, h = size.height;
    for (int k = 0; k < cfg.levels; ++k) {
        Level& l = levels_[k];
        l.width = w;
        l.height = h;
        l.stride = w + 2;
        const auto n = static_cast<std::size_t>((w + 2) * (h + 2));
        l.known = arena.array<float>(n, "diffusion known");
        l.region = arena.array<std::uint16_t>(n, "diffusion regions");
        l.value = arena.array<float>(n, "diffusion values");
        l.links = arena.array<std::uint8_t>(n, "diffusion matrix");
        l.data = arena.array<float>(n, "diffusion matrix");
        l.g_row = arena.array<float>(n, "diffusion recurrences");
        l.q_row = arena.array<float>(n, "diffusion recurrences");
        l.ga_row = arena.array<float>(n, "diffusion recurrences");
        l.ga_col = arena.array<float>(n, "diffusion recurrences");
        l.g_col = arena.array<float>(n, "diffusion recurrences");
        l.q_col = arena.array<float>(n, "diffusion recurrences");
        // The frame stays empty for good: no region, no couplings, value 0.
        std::fill(l.known, l.known + n, 0.0f);
        std::fill(l.region, l.region + n, std::uint16_t{0});
        std::fill(l.value, l.value + n, 0.0f);
        std::fill(l.links, l.links + n, std::uint8_t{0});
        std::fill(l.data, l.data + n, 0.0f);
        l.blocks_x = (w + T - 1) / T;
        l.blocks_y = (h + T - 1) / T;
        l.dirty = arena.array<std::uint8_t>(static_cast<std::size_t>(l.blocks_x * l.blocks_y), "diffusion blocks");
        level_count_ = k + 1;
        if (w < 2 * T || h < 2 * T) break;  // the coarsest level is at least one block
        w = (w + 1) / 2;
        h = (h + 1) / 2;
    }
    parent_ = arena.array<std::int32_t>(static_cast<std::size_t>((size.width + 2) * (size.height + 2)), "diffusion components");
    block_m_ = arena.array<float>(static_cast<std::size_t>(T * T), "diffusion block");
    zero_line_ = arena.array<float>(static_cast<std::size_t>(T), "diffusion block");
    std::fill(zero_line_, zero_line_ + T, 0.0f);
    border_ = arena.array<float>(static_cast<std::size_t>(4 * T), "diffusion block");
}

Diffusion::Block Diffusion::block(const Level& l, int index) const {
    const int T = cfg_.block_px, bx = index % l.blocks_x, by = index / l.blocks_x;
    return Block{bx * T, by * T, std::min(l.width, (bx + 1) * T), std::min(l.height, (by + 1) * T)};
}

void Diffusion::setup(Level& l) {
    // The matrix of the steady state (seed 000: lambda u_i - sum_j c_ij u_j = 0, lambda = 1/phi = 4
    // inside a region). The diagonal here is the sum of the pixel's couplings: 4 inside a region as the
    // seed has it, and at a region border the number of same-region neighbours, so that a border pixel
    // is the mean of its own region's neighbours instead of being pulled towards 0 (the seed's constant
    // lambda on every row would do that). Pixels joined to no known pixel of their region get no
    // estimate (their block of A would be singular).
    const int W = l.width, H = l.height, S = l.stride, T = cfg_.block_px;
    const std::uint16_t* region = l.region;
    const float* known = l.known;
    std::uint8_t* links = l.links;
    // Couplings and the components of the region map (4-connected, one label), by union-find.
    for (int y = 0; y < H; ++y) {
        const int row = l.at(0, y);
        for (int p = row; p < row + W; ++p) {
            const std::uint16_t r = region[p];
            parent_[p] = p;
            if (r == 0) {
                links[p] = 0;
                continue;
            }
            const std::uint8_t m = static_cast<std::uint8_t>((region[p - 1] == r ? kLeft : 0) | (region[p + 1] == r ? kRight : 0) |
                                                             (region[p - S] == r ? kUp : 0) | (region[p + S] == r ? kDown : 0));
            links[p] = m;
            // p is new: join it to the component above, then to the one on the left unless the
            // pixel up-left (of the same region) already joins those two.
            if (m & kUp) parent_[p] = find_root(parent_, p - S);
            if ((m & kLeft) && !((m & kUp) && region[p - S - 1] == r)) unite(parent_, p, p - 1);
        }
    }
    // Per component: how many known pixels and their sum (the start of pixels no coarser level
    // reaches, and of the whole coarsest level). Two of the row recurrences' images hold these until
    // the row recurrences are computed, last.
    float* count = l.ga_row;
    float* sum = l.g_row;
    const int first = l.at(0, 0), last = l.at(W - 1, H - 1);
    std::fill(count + first, count + last + 1, 0.0f);
    std::fill(sum + first, sum + last + 1, 0.0f);
    for (int y = 0; y < H; ++y) {
        const int row = l.at(0, y);
        for (int p = row; p < row + W; ++p) {
            parent_[p] = parent_[parent_[p]];  // flattened: parent_[p] is now the root
            if (region[p] != 0 && known[p] > 0) {
                count[parent_[p]] += 1;
                sum[parent_[p]] += known[p];
            }
        }
    }
    // Line recurrences (they depend on the matrix only): G = 1 / (b - a Q_prev), Q = G c, with a the
    // coupling to the previous pixel of the line (-1 or 0), c to the next, b the diagonal; a line
    // restarts at every block border (the coupling across it is a fringe term of B). Stored: G, G a
    // negated (the weight of M_prev in M) and Q.
    const float w = static_cast<float>(cfg_.data_weight);
    const float known_weight = cfg_.filtering ? w : 0.0f;
    // Row by row: the pixel's row of A (couplings, data, start value), then the column recurrences of
    // the row (they need this row and the one above only), 4 pixels at a time.
    for (int y = 0; y < H; ++y) {
        const int row = l.at(0, y);
        for (int p = row; p < row + W; ++p) {
            l.data[p] = 0;
            l.value[p] = 0;
            if (region[p] == 0) continue;
            const std::int32_t root = parent_[p];
            if (count[root] <= 0) {
                links[p] = 0;  // no estimate
            } else if (known[p] > 0 && !cfg_.filtering) {
                links[p] = 0;  // a fixed row: u = known
                l.data[p] = l.value[p] = known[p];
            } else {
                links[p] |= kFree;
                if (cfg_.filtering && known[p] > 0) l.data[p] = w * known[p];
                l.value[p] = sum[root] / count[root];  // the start where no coarser value reaches
            }
        }
        const bool line_start = y % T == 0, line_end = (y + 1) % T == 0 || y + 1 == H;
        int i = 0;
#if CV_SIMD128
        const cv::v_uint32x4 zero_u = cv::v_setzero_u32();
        const cv::v_float32x4 one = cv::v_setall_f32(1.0f), zero = cv::v_setzero_f32();
        const cv::v_float32x4 start = cv::v_setall_f32(line_start ? 0.0f : 1.0f), end = cv::v_setall_f32(line_end ? 0.0f : 1.0f);
        const cv::v_float32x4 kw = cv::v_setall_f32(known_weight);
        auto mask = [&](const cv::v_uint32x4& m, unsigned b) { return cv::v_reinterpret_as_f32((m & cv::v_setall_u32(b)) != zero_u); };
        for (; i + 4 <= W; i += 4) {
            const int p = row + i;
            alignas(16) std::uint8_t four[16] = {};
            std::memcpy(four, links + p, 4);
            const cv::v_uint32x4 m = cv::v_load_expand_q(four);
            const cv::v_float32x4 free = mask(m, kFree);
            const cv::v_float32x4 links_n = (one & mask(m, kLeft)) + (one & mask(m, kRight)) + (one & mask(m, kUp)) +
                                            (one & mask(m, kDown));
            const cv::v_float32x4 has_known = cv::v_reinterpret_as_f32(cv::v_load(known + p) > zero);
            const cv::v_float32x4 b = cv::v_select(free, links_n + (kw & has_known), one);
            const cv::v_float32x4 up = (one & mask(m, kUp)) * start, down = (one & mask(m, kDown)) * end;
            const cv::v_float32x4 q_prev = y > 0 ? cv::v_load(l.q_col + p - S) : zero;
            const cv::v_float32x4 g = one / (b + up * q_prev);
            cv::v_store(l.g_col + p, g);
            cv::v_store(l.ga_col + p, g * up);
            cv::v_store(l.q_col + p, zero - g * down);
        }
#endif
        for (; i < W; ++i) {
            const int p = row + i;
            const std::uint8_t m = links[p];
            const float b = (m & kFree) ? static_cast<float>(link_count(m)) + (known[p] > 0 ? known_weight : 0.0f) : 1.0f;
            const float up = (m & kUp) && !line_start ? 1.0f : 0.0f, down = (m & kDown) && !line_end ? 1.0f : 0.0f;
            const float g = 1.0f / (b + up * (y > 0 ? l.q_col[p - S] : 0.0f));
            l.g_col[p] = g;
            l.ga_col[p] = g * up;
            l.q_col[p] = -g * down;
        }
    }
    // The row recurrences, a band of block_px rows at a time, column by column inside the band: the
    // divisions of different rows do not wait on each other as they would along one row, and the
    // band stays in the cache.
    for (int y0 = 0; y0 < H; y0 += T) {
        const int y1 = std::min(H, y0 + T);
        for (int x = 0; x < W; ++x) {
            const bool line_start = x % T == 0, line_end = (x + 1) % T == 0 || x + 1 == W;
            for (int y = y0; y < y1; ++y) {
                const int p = l.at(x, y);
                const std::uint8_t m = links[p];
                const float b = (m & kFree) ? static_cast<float>(link_count(m)) + (known[p] > 0 ? known_weight : 0.0f) : 1.0f;
                const float left = (m & kLeft) && !line_start ? 1.0f : 0.0f, right = (m & kRight) && !line_end ? 1.0f : 0.0f;
                const float g = 1.0f / (b + left * (line_start ? 0.0f : l.q_row[p - 1]));
                l.g_row[p] = g;
                l.ga_row[p] = g * left;
                l.q_row[p] = -g * right;
            }
        }
    }
}

Diffusion::Change Diffusion::visit(Level& l, const Block& b) {
    // One IBS iteration on a block (the seed's ForwardSubstitution, BackwardSubstitution), first along
    // its rows, then along its columns: with G and Q set up once, M = G (B - a M_prev) and
    // X = M - Q X_next; B holds the data term and the couplings to the fringes (the neighbouring lines,
    // and across the block border the neighbouring blocks, with their latest values). Pixels that are
    // not free have G = 1, Q = 0, no couplings and B = their value, so they come out unchanged.
    const int S = l.stride, bw = b.x1 - b.x0, bh = b.y1 - b.y0;
    float* value = l.value;
    const float* data = l.data;
    const std::uint8_t* links = l.links;
    // The block's border lines before the visit: their change decides which neighbours need a visit.
    const int top = l.at(b.x0, b.y0), bottom = l.at(b.x0, b.y1 - 1);
    float* border_top = border_;
    float* border_bottom = border_ + bw;
    float* border_left = border_ + 2 * cfg_.block_px;
    float* border_right = border_left + bh;
    for (int i = 0; i < bw; ++i) border_top[i] = value[top + i], border_bottom[i] = value[bottom + i];
    for (int i = 0; i < bh; ++i) border_left[i] = value[top + i * S], border_right[i] = value[top + i * S + bw - 1];
    float change = 0;

    // Rows in two colours (even rows of the block, then odd: zebra line Gauss-Seidel). The rows of one
    // colour do not depend on each other, so their recurrences run interleaved, x outer and rows
    // inner: the chains M(x-1) -> M(x) of different rows overlap instead of waiting on each other.
    float carry[kMaxBlock / 2 + 1];
    for (int parity = 0; parity < 2; ++parity) {
        const int rows = (bh - parity + 1) / 2;
        const int first_row = top + parity * S;
        for (int r = 0; r < rows; ++r) carry[r] = 0;
        for (int i = 0; i < bw; ++i) {
            const float left_fringe = i == 0 ? 1.0f : 0.0f, right_fringe = i == bw - 1 ? 1.0f : 0.0f;
            for (int r = 0; r < rows; ++r) {
                const int p = first_row + 2 * r * S + i;
                const Couplings& c = kCouplings.entry[links[p]];
                const float rhs = data[p] + c.up * value[p - S] + c.down * value[p + S] + left_fringe * c.left * value[p - 1] +
                                  right_fringe * c.right * value[p + 1];
                carry[r] = l.g_row[p] * rhs + l.ga_row[p] * carry[r];
                block_m_[(parity + 2 * r) * bw + i] = carry[r];
            }
        }
        for (int r = 0; r < rows; ++r) carry[r] = 0;
        for (int i = bw - 1; i >= 0; --i)
            for (int r = 0; r < rows; ++r) {
                const int p = first_row + 2 * r * S + i;
                const float v = block_m_[(parity + 2 * r) * bw + i] - l.q_row[p] * carry[r];
                change = std::max(change, std::abs(v - value[p]));
                value[p] = v;
                carry[r] = v;
            }
    }
    // Columns, all of the block's at once walking down for M and up for X (contiguous memory, 4 lanes
    // at a time; the left and right fringes are the values the rows just left).
    const float* g_col = l.g_col;
    const float* q_col = l.q_col;
#if CV_SIMD128
    const cv::v_uint32x4 zero_u = cv::v_setzero_u32();
    const cv::v_uint32x4 left_bit = cv::v_setall_u32(kLeft), right_bit = cv::v_setall_u32(kRight);
    const cv::v_uint32x4 up_bit = cv::v_setall_u32(kUp), down_bit = cv::v_setall_u32(kDown);
    cv::v_float32x4 change4 = cv::v_setzero_f32();
#endif
    for (int j = 0; j < bh; ++j) {
        const int row = top + j * S;
        const float* m_up = j > 0 ? block_m_ + (j - 1) * bw : zero_line_;
        float* m_row = block_m_ + j * bw;
        const float top_fringe = j == 0 ? 1.0f : 0.0f, bottom_fringe = j == bh - 1 ? 1.0f : 0.0f;
        int i = 0;
#if CV_SIMD128
        const cv::v_float32x4 top4 = cv::v_setall_f32(top_fringe), bottom4 = cv::v_setall_f32(bottom_fringe);
        for (; i + 4 <= bw; i += 4) {
            const int p = row + i;
            // Through an aligned copy: OpenCV's v_load_expand_q reads the 4 bytes as one int.
            alignas(16) std::uint8_t four[16] = {};
            std::memcpy(four, links + p, 4);
            const cv::v_uint32x4 m = cv::v_load_expand_q(four);
            const cv::v_float32x4 ml = cv::v_reinterpret_as_f32((m & left_bit) != zero_u);
            const cv::v_float32x4 mr = cv::v_reinterpret_as_f32((m & right_bit) != zero_u);
            const cv::v_float32x4 mu = cv::v_reinterpret_as_f32((m & up_bit) != zero_u);
            const cv::v_float32x4 md = cv::v_reinterpret_as_f32((m & down_bit) != zero_u);
            const cv::v_float32x4 g = cv::v_load(g_col + p);
            const cv::v_float32x4 rhs = cv::v_load(data + p) + (cv::v_load(value + p - 1) & ml) + (cv::v_load(value + p + 1) & mr) +
                                        top4 * (cv::v_load(value + p - S) & mu) + bottom4 * (cv::v_load(value + p + S) & md);
            cv::v_store(m_row + i, g * rhs + cv::v_load(l.ga_col + p) * cv::v_load(m_up + i));
        }
#endif
        for (; i < bw; ++i) {
            const int p = row + i;
            const std::uint8_t m = links[p];
            const float up = bit(m, kUp), g = g_col[p];
            const float rhs = data[p] + bit(m, kLeft) * value[p - 1] + bit(m, kRight) * value[p + 1] +
                              top_fringe * up * value[p - S] + bottom_fringe * bit(m, kDown) * value[p + S];
            m_row[i] = g * rhs + l.ga_col[p] * m_up[i];
        }
    }
    for (int j = bh - 1; j >= 0; --j) {
        const int row = top + j * S;
        const float* m_row = block_m_ + j * bw;
        const float* below = j + 1 < bh ? value + row + S : zero_line_;
        int i = 0;
#if CV_SIMD128
        for (; i + 4 <= bw; i += 4) {
            const cv::v_float32x4 u = cv::v_load(value + row + i);
            const cv::v_float32x4 v = cv::v_load(m_row + i) - cv::v_load(q_col + row + i) * cv::v_load(below + i);
            change4 = cv::v_max(change4, cv::v_abs(v - u));
            cv::v_store(value + row + i, v);
        }
#endif
        for (; i < bw; ++i) {
            const float v = m_row[i] - q_col[row + i] * below[i];
            change = std::max(change, std::abs(v - value[row + i]));
            value[row + i] = v;
        }
    }
#if CV_SIMD128
    change = std::max(change, cv::v_reduce_max(change4));
#endif
    Change ch;
    ch.all = change;
    for (int i = 0; i < bw; ++i) {
        ch.top = std::max(ch.top, std::abs(value[top + i] - border_top[i]));
        ch.bottom = std::max(ch.bottom, std::abs(value[bottom + i] - border_bottom[i]));
    }
    for (int i = 0; i < bh; ++i) {
        ch.left = std::max(ch.left, std::abs(value[top + i * S] - border_left[i]));
        ch.right = std::max(ch.right, std::abs(value[top + i * S + bw - 1] - border_right[i]));
    }
    return ch;
}

float Diffusion::residual(const Level& l, const Block& b) const {
    // |A u - B| / diag of each free pixel (the seed's ComputeMaximumResidual), exact.
    const int S = l.stride;
    const float* u = l.value;
    const float w = cfg_.filtering ? static_cast<float>(cfg_.data_weight) : 0.0f;
    float worst = 0;
    for (int y = b.y0; y < b.y1; ++y) {
        const int row = l.at(0, y);
        for (int p = row + b.x0; p < row + b.x1; ++p) {
            const std::uint8_t m = l.links[p];
            if (!(m & kFree)) continue;
            const float diag = static_cast<float>(link_count(m)) + (l.known[p] > 0 ? w : 0.0f);
            const float sum = l.data[p] + bit(m, kLeft) * u[p - 1] + bit(m, kRight) * u[p + 1] + bit(m, kUp) * u[p - S] +
                              bit(m, kDown) * u[p + S];
            worst = std::max(worst, std::abs(diag * u[p] - sum) / diag);
        }
    }
    return worst;
}

void Diffusion::restrict_level(const Level& fine, Level& coarse) {
    // A coarse pixel takes the region most of its 2x2 fine pixels have, and the mean known value of
    // those fine pixels in that region. (Fine pixels past an odd edge are the empty frame.)
    for (int Y = 0; Y < coarse.height; ++Y)
        for (int X = 0; X < coarse.width; ++X) {
            const int f = fine.at(2 * X, 2 * Y), S = fine.stride;
            const int kids[4] = {f, f + 1, f + S, f + S + 1};
            std::uint16_t best = 0;
            int best_count = 0;
            for (int i = 0; i < 4; ++i) {
                const std::uint16_t label = fine.region[kids[i]];
                if (label == 0) continue;
                int count = 0;
                for (int j = 0; j < 4; ++j) count += fine.region[kids[j]] == label;
                if (count > best_count) best_count = count, best = label;
            }
            float sum = 0;
            int known = 0;
            for (int i = 0; i < 4; ++i)
                if (best != 0 && fine.region[kids[i]] == best && fine.known[kids[i]] > 0) sum += fine.known[kids[i]], ++known;
            const int c = coarse.at(X, Y);
            coarse.region[c] = best;
            coarse.known[c] = known > 0 ? sum / static_cast<float>(known) : 0.0f;
        }
}

void Diffusion::prolong(const Level& coarse, Level& fine) {
    // Bilinear prolongation inside a region: a free fine pixel starts from the 4 coarse pixels around
    // it (weights 9, 3, 3, 1 / 16 by distance) that have an estimate and are of its region, renormalised;
    // with none of them, from any coarse neighbour of its region; with none at all it keeps its
    // component's mean (setup). The block sweeps do the rest.
    static constexpr int kOffsets[9][2] = {{0, 0}, {-1, 0}, {1, 0}, {0, -1}, {0, 1}, {-1, -1}, {1, -1}, {-1, 1}, {1, 1}};
    for (int y = 0; y < fine.height; ++y)
        for (int x = 0; x < fine.width; ++x) {
            const int p = fine.at(x, y);
            if (!(fine.links[p] & kFree)) continue;
            const int X = std::min(x / 2, coarse.width - 1), Y = std::min(y / 2, coarse.height - 1);
            // The coarse pixel centres nearest to this fine pixel's centre: (x + 0.5) / 2 - 0.5 in coarse units.
            const int dx = (x % 2 == 0) ? -1 : 1, dy = (y % 2 == 0) ? -1 : 1;
            const int base = coarse.at(X, Y);
            const int taps[4] = {base, base + dx, base + dy * coarse.stride, base + dx + dy * coarse.stride};
            static constexpr float kWeights[4] = {9.0f, 3.0f, 3.0f, 1.0f};
            float sum = 0, weight = 0;
            for (int k = 0; k < 4; ++k) {
                const int c = taps[k];  // the frame is never estimated and has no region
                const bool estimated = (coarse.links[c] & kFree) || coarse.data[c] > 0;
                if (estimated && coarse.region[c] == fine.region[p]) sum += kWeights[k] * coarse.value[c], weight += kWeights[k];
            }
            if (weight > 0) {
                fine.value[p] = sum / weight;
                continue;
            }
            for (const auto& o : kOffsets) {
                const int c = base + o[0] + o[1] * coarse.stride;
                const bool estimated = (coarse.links[c] & kFree) || coarse.data[c] > 0;
                if (estimated && coarse.region[c] == fine.region[p]) {
                    fine.value[p] = coarse.value[c];
                    break;
                }
            }
        }
}

void Diffusion::solve_level(Level& l, float tol, DiffusionStats* stats) {
    const int n = l.blocks_x * l.blocks_y, BX = l.blocks_x;
    std::fill(l.dirty, l.dirty + n, std::uint8_t{1});
    long long updates = 0;
    int pass = 0;
    float worst = 0;
    bool converged = false;
    while (pass < cfg_.max_iterations) {
        ++pass;
        bool any = false;
        // Raster order, reversed every other pass, so that values travel both ways equally fast.
        for (int i = 0; i < n; ++i) {
            const int k = pass % 2 == 1 ? i : n - 1 - i;
            if (!l.dirty[k]) continue;
            const Block b = block(l, k);
            const Change c = visit(l, b);
            updates += (b.x1 - b.x0) * (b.y1 - b.y0);
            l.dirty[k] = c.all > tol;
            if (c.top > tol && k >= BX) l.dirty[k - BX] = 1;
            if (c.bottom > tol && k + BX < n) l.dirty[k + BX] = 1;
            if (c.left > tol && k % BX > 0) l.dirty[k - 1] = 1;
            if (c.right > tol && k % BX + 1 < BX) l.dirty[k + 1] = 1;
            any = true;
        }
        if (any) continue;
        // Nothing moves by more than the tolerance: check the exact residual of every block.
        worst = 0;
        for (int k = 0; k < n; ++k) {
            const float r = residual(l, block(l, k));
            worst = std::max(worst, r);
            if (r > tol) l.dirty[k] = 1, any = true;
        }
        if (!any) {
            converged = true;
            break;
        }
    }
    if (stats != nullptr) {
        if (!converged) {
            worst = 0;
            for (int k = 0; k < n; ++k) worst = std::max(worst, residual(l, block(l, k)));
        }
        stats->iterations = pass;
        stats->max_residual_px = worst;
        stats->converged = worst <= tol;
        stats->sweeps = static_cast<double>(updates) / (static_cast<double>(l.width) * l.height);
    }
}

DiffusionStats Diffusion::run(const cv::Mat& sparse, const cv::Mat& regions, cv::Mat& dense) {
    Level& top = levels_[0];
    const cv::Size size(top.width, top.height);
    if (sparse.size() != size || sparse.type() != CV_32FC1 || regions.size() != size || regions.type() != CV_16UC1 ||
        dense.size() != size || dense.type() != CV_32FC1)
        throw std::invalid_argument("diffusion: expected CV_32FC1 sparse and dense, CV_16UC1 regions, of the configured size");
    DiffusionStats stats;
    for (int y = 0; y < top.height; ++y) {
        std::copy_n(sparse.ptr<float>(y), top.width, top.known + top.at(0, y));
        std::copy_n(regions.ptr<std::uint16_t>(y), top.width, top.region + top.at(0, y));
    }
    for (int k = 1; k < level_count_; ++k) restrict_level(levels_[k - 1], levels_[k]);
    // Coarsest level from the mean known value of each component, then each finer one from the
    // coarser solution (cascadic multigrid).
    for (int k = level_count_ - 1; k >= 0; --k) {
        setup(levels_[k]);
        if (k < level_count_ - 1) prolong(levels_[k + 1], levels_[k]);
        // A coarse level only starts the next finer one, whose solution differs from it by far more
        // than the tolerance: it is solved to a tolerance coarse_tolerance_factor times looser per level.
        const float tol = static_cast<float>(cfg_.abs_err_tol_px * std::pow(cfg_.coarse_tolerance_factor, k));
        solve_level(levels_[k], tol, k == 0 ? &stats : nullptr);
    }
    for (int y = 0; y < top.height; ++y) {
        auto* out = dense.ptr<float>(y);
        for (int x = 0, p = top.at(0, y); x < top.width; ++x, ++p) {
            const bool estimated = (top.links[p] & kFree) || top.data[p] > 0;
            out[x] = estimated ? top.value[p] : 0.0f;
            stats.solved_pixels += estimated;
        }
    }
    return stats;
}

}  // namespace roomsense::algo
