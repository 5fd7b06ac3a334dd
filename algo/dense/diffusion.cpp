#include "algo/dense/diffusion.hpp"

#include <opencv2/core/hal/intrin.hpp>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>

namespace roomsense::algo {
namespace {

constexpr std::uint8_t kLeft = 1, kRight = 2, kUp = 4, kDown = 8, kFree = 16;

inline float bit(std::uint8_t links, std::uint8_t b) { return (links & b) != 0 ? 1.0f : 0.0f; }

inline int link_count(std::uint8_t links) {
    return ((links & kLeft) != 0) + ((links & kRight) != 0) + ((links & kUp) != 0) + ((links & kDown) != 0);
}

#if CV_SIMD128
// The links bytes of 4 pixels as 32-bit lanes (through an aligned copy: OpenCV's v_load_expand_q reads
// the 4 bytes as one int, which need not be aligned here).
inline cv::v_uint32x4 load_links4(const std::uint8_t* links) {
    alignas(16) std::uint8_t four[16] = {};
    std::memcpy(four, links, 4);
    return cv::v_load_expand_q(four);
}

// All-ones lanes where the links have bit b (to AND a value with: the coupling is 0 or 1).
inline cv::v_float32x4 lanes_with(const cv::v_uint32x4& links, unsigned b) {
    const cv::v_uint32x4 bit4 = cv::v_setall_u32(b);
    return cv::v_reinterpret_as_f32((links & bit4) == bit4);  // b is one bit ("== b" needs no negation)
}

// All-ones lanes where the 4 pixels have an estimate: free, or fixed to a known value (data > 0).
inline cv::v_float32x4 estimated4(const std::uint8_t* links, const float* data) {
    return lanes_with(load_links4(links), kFree) | cv::v_reinterpret_as_f32(cv::v_load(data) > cv::v_setzero_f32());
}
#endif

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

// 1 / n for the weight sums of the prolongation and the restriction (0..16; of[0] = 0): a multiplication
// instead of a division per pixel.
struct InverseTable {
    float of[17];
    constexpr InverseTable() : of{} {
        for (int n = 1; n <= 16; ++n) of[n] = 1.0f / static_cast<float>(n);
    }
};
constexpr InverseTable kInverse;

}  // namespace

Diffusion::Diffusion(const DiffusionConfig& cfg, cv::Size size, Arena& arena) : cfg_(cfg) {
    check_keys(cfg, "diffusion");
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
        l.g_col = arena.array<float>(n, "diffusion recurrences");
        l.inv_diag = arena.array<float>(n, "diffusion matrix");
        // The frame stays empty for good: no region, no couplings, value 0.
        std::fill(l.known, l.known + n, 0.0f);
        std::fill(l.region, l.region + n, std::uint16_t{0});
        std::fill(l.value, l.value + n, 0.0f);
        std::fill(l.links, l.links + n, std::uint8_t{0});
        std::fill(l.data, l.data + n, 0.0f);
        std::fill(l.g_row, l.g_row + n, 1.0f);
        std::fill(l.g_col, l.g_col + n, 1.0f);
        std::fill(l.inv_diag, l.inv_diag + n, 1.0f);
        l.blocks_x = (w + T - 1) / T;
        l.blocks_y = (h + T - 1) / T;
        l.dirty = arena.array<std::uint8_t>(static_cast<std::size_t>(l.blocks_x * l.blocks_y), "diffusion blocks");
        l.has_free = arena.array<std::uint8_t>(static_cast<std::size_t>(l.blocks_x * l.blocks_y), "diffusion blocks");
        level_count_ = k + 1;
        if (w < 2 * T || h < 2 * T) break;  // the coarsest level is at least one block
        w = (w + 1) / 2;
        h = (h + 1) / 2;
    }
    const auto pixels = static_cast<std::size_t>(size.width) * static_cast<std::size_t>(size.height);
    row_start_ = arena.array<float>(static_cast<std::size_t>(size.width), "diffusion components");
    row_runs_ = arena.array<std::int32_t>(static_cast<std::size_t>(size.height) + 1, "diffusion components");
    run_x0_ = arena.array<std::int32_t>(pixels, "diffusion components");
    run_x1_ = arena.array<std::int32_t>(pixels, "diffusion components");
    run_region_ = arena.array<std::uint16_t>(pixels, "diffusion components");
    run_parent_ = arena.array<std::int32_t>(pixels, "diffusion components");
    run_known_ = arena.array<float>(pixels, "diffusion components");
    run_sum_ = arena.array<float>(pixels, "diffusion components");
    const auto blocks = static_cast<std::size_t>(levels_[0].blocks_x * levels_[0].blocks_y);
    stale_ = arena.array<std::uint8_t>(blocks, "diffusion blocks");
    visits_ = arena.array<std::uint8_t>(blocks, "diffusion blocks");
    block_residual_ = arena.array<float>(blocks, "diffusion blocks");
    const auto block_pixels = static_cast<std::size_t>(T * T);
    block_before_ = arena.array<float>(block_pixels, "diffusion block");
    block_a_ = arena.array<float>(block_pixels, "diffusion block");
    block_b_ = arena.array<float>(block_pixels, "diffusion block");
    block_c_ = arena.array<float>(block_pixels, "diffusion block");
    zero_line_ = arena.array<float>(static_cast<std::size_t>(T), "diffusion block");
    std::fill(zero_line_, zero_line_ + T, 0.0f);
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
    // Couplings: a bit per 4-neighbour of the same region (the frame has region 0: no coupling).
    for (int y = 0; y < H; ++y) {
        const int row = l.at(0, y);
        int x = 0;
#if CV_SIMD128
        const cv::v_uint16x8 zero16 = cv::v_setzero_u16();
        const cv::v_uint16x8 left16 = cv::v_setall_u16(kLeft), right16 = cv::v_setall_u16(kRight);
        const cv::v_uint16x8 up16 = cv::v_setall_u16(kUp), down16 = cv::v_setall_u16(kDown);
        for (; x + 8 <= W; x += 8) {
            const int p = row + x;
            const cv::v_uint16x8 r = cv::v_load(region + p);
            const cv::v_uint16x8 m = ((cv::v_load(region + p - 1) == r) & left16) | ((cv::v_load(region + p + 1) == r) & right16) |
                                     ((cv::v_load(region + p - S) == r) & up16) | ((cv::v_load(region + p + S) == r) & down16);
            cv::v_pack_store(links + p, cv::v_select(r == zero16, zero16, m));
        }
#endif
        for (int p = row + x; p < row + W; ++p) {
            const std::uint16_t r = region[p];
            links[p] = r == 0 ? std::uint8_t{0}
                              : static_cast<std::uint8_t>((region[p - 1] == r ? kLeft : 0) | (region[p + 1] == r ? kRight : 0) |
                                                          (region[p - S] == r ? kUp : 0) | (region[p + S] == r ? kDown : 0));
        }
    }
    // The components of the region map (4-connected, one label): runs of one region along each row,
    // joined to the runs of the row above that they touch and share the region with. Per run the
    // number and sum of its known pixels, gathered at the component's root.
    int runs = 0;
    for (int y = 0; y < H; ++y) {
        row_runs_[y] = runs;
        const int row = l.at(0, y);
        for (int x = 0; x < W;) {
            const std::uint16_t r = region[row + x];
            int end = x;
            if (r == 0) {
                while (end < W && region[row + end] == 0) ++end;
            } else {
                // The run ends at its first pixel without a right coupling (the frame has none), 16 at a
                // time: the couplings are set, not yet the free bits.
#if CV_SIMD128
                const cv::v_uint8x16 right16 = cv::v_setall_u8(kRight), zero8 = cv::v_setzero_u8();
                while (end + 16 <= W) {
                    const int ends = cv::v_signmask((cv::v_load(links + row + end) & right16) == zero8);
                    if (ends != 0) {
                        end += std::countr_zero(static_cast<unsigned>(ends));
                        break;
                    }
                    end += 16;
                }
#endif
                while (end < W && (links[row + end] & kRight)) ++end;
                ++end;  // the last pixel of the run
            }
            if (r != 0) {
                // Summed in 4 lanes (a single float sum would wait on itself every pixel).
                float count = 0, sum = 0;
                int p = row + x;
#if CV_SIMD128
                cv::v_float32x4 count4 = cv::v_setzero_f32(), sum4 = cv::v_setzero_f32();
                const cv::v_float32x4 one = cv::v_setall_f32(1.0f), zero = cv::v_setzero_f32();
                for (; p + 4 <= row + end; p += 4) {
                    const cv::v_float32x4 k = cv::v_load(known + p), has = cv::v_reinterpret_as_f32(k > zero);
                    count4 += one & has;
                    sum4 += k & has;
                }
                count = cv::v_reduce_sum(count4);
                sum = cv::v_reduce_sum(sum4);
#endif
                for (; p < row + end; ++p) {
                    const bool has = known[p] > 0;
                    count += has ? 1.0f : 0.0f;
                    sum += has ? known[p] : 0.0f;
                }
                run_x0_[runs] = x;
                run_x1_[runs] = end;
                run_region_[runs] = r;
                run_parent_[runs] = runs;
                run_known_[runs] = count;
                run_sum_[runs] = sum;
                ++runs;
            }
            x = end;
        }
    }
    row_runs_[H] = runs;
    for (int y = 1; y < H; ++y) {
        int above = row_runs_[y - 1];
        const int above_end = row_runs_[y];
        for (int run = row_runs_[y]; run < row_runs_[y + 1]; ++run) {
            while (above < above_end && run_x1_[above] <= run_x0_[run]) ++above;
            for (int a = above; a < above_end && run_x0_[a] < run_x1_[run]; ++a)
                if (run_region_[a] == run_region_[run]) unite(run_parent_, a, run);
        }
    }
    for (int run = 0; run < runs; ++run) {
        run_parent_[run] = run_parent_[run_parent_[run]];  // flattened: the root
        const std::int32_t root = run_parent_[run];
        if (root != run) run_known_[root] += run_known_[run], run_sum_[root] += run_sum_[run];
    }
    // Per pixel: free or fixed, the data term and the start value (the component's mean known value,
    // where no coarser level reaches).
    const float w = static_cast<float>(cfg_.data_weight);
    const float known_weight = cfg_.filtering ? w : 0.0f;
    const float data_scale = cfg_.filtering ? w : 1.0f;
    for (int y = 0; y < H; ++y) {
        const int row = l.at(0, y);
        // The start value of each pixel's component along the row, 0 where it has no estimate (no
        // region, or a component without a known pixel; known values are > 0, so is their mean).
        std::fill(row_start_, row_start_ + W, 0.0f);
        for (int run = row_runs_[y]; run < row_runs_[y + 1]; ++run) {
            const std::int32_t root = run_parent_[run];
            if (run_known_[root] > 0) std::fill(row_start_ + run_x0_[run], row_start_ + run_x1_[run], run_sum_[root] / run_known_[root]);
        }
        // Estimation: a known pixel is a fixed row (u = known, no couplings); filtering: every pixel is
        // free, a known one with the data term w * known. No branches: known pixels are scattered.
        // With them the pivots of the line recurrences (they depend on the matrix only): G = 1 / (b - a
        // c' G_prev), with b the diagonal, a the coupling to the previous pixel of the line and c' the
        // previous pixel's coupling to this one; a line restarts at every block border (the coupling
        // across it is a fringe term of B). The columns' here, from the row above; the diagonal goes to
        // g_row for the rows' pivots, which follow, and its reciprocal to inv_diag for the residual.
        const bool line_start = y % T == 0;
        int x = 0;
#if CV_SIMD128
        const cv::v_float32x4 zero = cv::v_setzero_f32(), one = cv::v_setall_f32(1.0f), scale4 = cv::v_setall_f32(data_scale);
        const cv::v_float32x4 kw = cv::v_setall_f32(known_weight);
        const cv::v_float32x4 fixes = cv::v_reinterpret_as_f32(cv::v_setall_u32(cfg_.filtering ? 0u : ~0u));
        const cv::v_uint32x4 free_bit = cv::v_setall_u32(kFree);
        for (; x + 8 <= W; x += 8) {
            cv::v_uint32x4 new_links[2];
            for (int half = 0; half < 2; ++half) {
                const int p = row + x + 4 * half;
                const cv::v_float32x4 k = cv::v_load(known + p), start = cv::v_load(row_start_ + x + 4 * half);
                const cv::v_float32x4 has = cv::v_reinterpret_as_f32(k > zero), estimated = cv::v_reinterpret_as_f32(start > zero);
                const cv::v_float32x4 fixed = has & fixes & estimated, free = estimated & ~fixed;
                cv::v_store(l.data + p, (scale4 * k) & has & estimated);
                cv::v_store(l.value + p, cv::v_select(fixed, k, start));
                const cv::v_uint32x4 m = (load_links4(links + p) | free_bit) & cv::v_reinterpret_as_u32(free);
                new_links[half] = m;
                const cv::v_float32x4 links_n = (one & lanes_with(m, kLeft)) + (one & lanes_with(m, kRight)) +
                                                (one & lanes_with(m, kUp)) + (one & lanes_with(m, kDown));
                const cv::v_float32x4 b = cv::v_select(free, links_n + (kw & has), one);
                cv::v_store(l.g_row + p, b);
                cv::v_store(l.inv_diag + p, one / b);
                cv::v_float32x4 pivot = b;
                if (!line_start) {
                    const cv::v_float32x4 joined = lanes_with(m, kUp) & lanes_with(load_links4(links + p - S), kDown);
                    pivot = b - (cv::v_load(l.g_col + p - S) & joined);
                }
                cv::v_store(l.g_col + p, one / pivot);
            }
            cv::v_pack_store(links + row + x, cv::v_pack(new_links[0], new_links[1]));
        }
#endif
        for (; x < W; ++x) {
            const int p = row + x;
            const bool estimated = row_start_[x] > 0, has = known[p] > 0, fixed = estimated && has && !cfg_.filtering;
            const bool free = estimated && !fixed;
            const std::uint8_t m = free ? static_cast<std::uint8_t>(links[p] | kFree) : std::uint8_t{0};
            links[p] = m;
            l.data[p] = estimated && has ? data_scale * known[p] : 0.0f;
            l.value[p] = fixed ? known[p] : row_start_[x];
            const float b = free ? static_cast<float>(link_count(m)) + (has ? known_weight : 0.0f) : 1.0f;
            l.g_row[p] = b;
            l.inv_diag[p] = 1.0f / b;
            const bool joined = !line_start && (m & kUp) && (links[p - S] & kDown);
            l.g_col[p] = 1.0f / (joined ? b - l.g_col[p - S] : b);
        }
    }
    // The row pivots in place of the diagonal, a band of block_px rows at a time, column by column inside
    // the band: the divisions of different rows do not wait on each other as they would along one row,
    // and the band stays in the cache. 4 rows by 4 columns at a time, transposed so that each step along
    // the rows is one vector division for 4 rows.
    for (int y0 = 0; y0 < H; y0 += T) {
        const int y1 = std::min(H, y0 + T);
        int y = y0;
#if CV_SIMD128
        const cv::v_float32x4 one = cv::v_setall_f32(1.0f);
        // The band's groups of 4 rows interleaved: their division chains are independent.
        const int groups = (y1 - y) / 4;
        cv::v_float32x4 previous[kMaxBlock / 4];  // the pivots of the column before x, per group
        int x4 = 0;
        for (; x4 + 4 <= W; x4 += 4)
            for (int group = 0; group < groups; ++group) {
                const int row = l.at(x4, y + 4 * group);
                cv::v_float32x4 diag[4], joined[4];
                for (int k = 0; k < 4; ++k) {
                    const int p = row + k * S;
                    diag[k] = cv::v_load(l.g_row + p);
                    joined[k] = lanes_with(load_links4(links + p), kLeft) & lanes_with(load_links4(links + p - 1), kRight);
                }
                cv::v_float32x4 b0, b1, b2, b3, j0, j1, j2, j3;
                cv::v_transpose4x4(diag[0], diag[1], diag[2], diag[3], b0, b1, b2, b3);
                cv::v_transpose4x4(joined[0], joined[1], joined[2], joined[3], j0, j1, j2, j3);
                const cv::v_float32x4 b[4] = {b0, b1, b2, b3}, j[4] = {j0, j1, j2, j3};
                cv::v_float32x4 g[4];
                for (int c = 0; c < 4; ++c) {
                    const bool line_start = (x4 + c) % T == 0;
                    previous[group] = one / (line_start ? b[c] : b[c] - (previous[group] & j[c]));
                    g[c] = previous[group];
                }
                cv::v_float32x4 r0, r1, r2, r3;
                cv::v_transpose4x4(g[0], g[1], g[2], g[3], r0, r1, r2, r3);
                cv::v_store(l.g_row + row, r0), cv::v_store(l.g_row + row + S, r1);
                cv::v_store(l.g_row + row + 2 * S, r2), cv::v_store(l.g_row + row + 3 * S, r3);
            }
        for (int yt = y; yt < y + 4 * groups; ++yt)
            for (int xt = x4; xt < W; ++xt) {
                const int p = l.at(xt, yt);
                const bool joined = xt % T != 0 && (links[p] & kLeft) && (links[p - 1] & kRight);
                l.g_row[p] = 1.0f / (joined ? l.g_row[p] - l.g_row[p - 1] : l.g_row[p]);
            }
        y += 4 * groups;
#endif
        for (int x = 0; x < W; ++x) {
            const bool line_start = x % T == 0;
            for (int yt = y; yt < y1; ++yt) {
                const int p = l.at(x, yt);
                const bool joined = !line_start && (links[p] & kLeft) && (links[p - 1] & kRight);
                l.g_row[p] = 1.0f / (joined ? l.g_row[p] - l.g_row[p - 1] : l.g_row[p]);
            }
        }
    }
    // The blocks with a free pixel: the others (no estimate, or every pixel known) are never visited,
    // their residual is 0.
    std::fill(l.has_free, l.has_free + l.blocks_x * l.blocks_y, std::uint8_t{0});
    for (int y = 0; y < H; ++y) {
        const std::uint8_t* row = links + l.at(0, y);
        std::uint8_t* flags = l.has_free + (y / T) * l.blocks_x;
        for (int bx = 0; bx < l.blocks_x; ++bx) {
            if (flags[bx]) continue;
            const int x0 = bx * T, x1 = std::min(W, x0 + T);
            int x = x0;
            std::uint8_t any = 0;
#if CV_SIMD128
            cv::v_uint8x16 any16 = cv::v_setzero_u8();
            for (; x + 16 <= x1; x += 16) any16 = any16 | cv::v_load(row + x);
            any = static_cast<std::uint8_t>(cv::v_reduce_max(any16 & cv::v_setall_u8(kFree)));
#endif
            for (; x < x1; ++x) any |= row[x];
            flags[bx] = (any & kFree) != 0;
        }
    }
}

#if CV_SIMD128
namespace {

// The row recurrences of one colour of a block, G groups of 4 rows (the lanes; kGroups 0: G given at
// run time). Forward, in one pass with the factors: per 4 columns of each group of 4 rows the factors
// A = G B, B' = G a and C = G c along the rows, transposed so that each step along the rows is one
// vector multiply-add for 4 rows, M = A + B' M_prev at once (B' is used only here and never stored), M
// and C stored transposed (column i of the colour's rows at i * 4G). Backward X = M + C X_next, X
// transposed back into the rows. The couplings across the block's left and right borders (fringe terms
// of B: the lines restart there) are the carries' start values: the neighbours' values in the column
// before and after the block, where the coupling B' or C is G or 0.
// top: the block's first pixel; the colour's rows are parity + 2 r, r = 4 g + k.
template <int kGroups>
void row_recurrences(const float* g_row, const std::uint8_t* links, const float* data, float* value, int top, int S, int bw,
                     int parity, int runtime_groups, float* ta, float* tc) {
    constexpr int kCap = kGroups > 0 ? kGroups : Diffusion::kMaxBlock / 8;
    const int G = kGroups > 0 ? kGroups : runtime_groups, rows = 4 * G;
    cv::v_float32x4 carry[kCap];
    auto fringe = [&](int g, int dx) {
        alignas(16) float four[4];
        for (int k = 0; k < 4; ++k) four[k] = value[top + (parity + 2 * (4 * g + k)) * S + dx];
        return cv::v_load(four);
    };
    for (int g = 0; g < G; ++g) carry[g] = fringe(g, -1);
    for (int i = 0; i < bw; i += 4)
        for (int g = 0; g < G; ++g) {
            cv::v_float32x4 fa[4], fb[4], fc[4];
            for (int k = 0; k < 4; ++k) {
                const int p = top + (parity + 2 * (4 * g + k)) * S + i;
                const cv::v_uint32x4 m = load_links4(links + p);
                const cv::v_float32x4 gv = cv::v_load(g_row + p);
                const cv::v_float32x4 rhs = cv::v_load(data + p) + (cv::v_load(value + p - S) & lanes_with(m, kUp)) +
                                            (cv::v_load(value + p + S) & lanes_with(m, kDown));
                fa[k] = gv * rhs;
                fb[k] = gv & lanes_with(m, kLeft);
                fc[k] = gv & lanes_with(m, kRight);
            }
            cv::v_float32x4 a[4], bp[4], c[4];
            cv::v_transpose4x4(fa[0], fa[1], fa[2], fa[3], a[0], a[1], a[2], a[3]);
            cv::v_transpose4x4(fb[0], fb[1], fb[2], fb[3], bp[0], bp[1], bp[2], bp[3]);
            cv::v_transpose4x4(fc[0], fc[1], fc[2], fc[3], c[0], c[1], c[2], c[3]);
            for (int col = 0; col < 4; ++col) {
                const int k = (i + col) * rows + 4 * g;
                carry[g] = a[col] + bp[col] * carry[g];
                cv::v_store(ta + k, carry[g]);
                cv::v_store(tc + k, c[col]);
            }
        }
    for (int g = 0; g < G; ++g) carry[g] = fringe(g, bw);
    for (int i = bw - 4; i >= 0; i -= 4) {
        for (int g = 0; g < G; ++g) {
            cv::v_float32x4 column[4];
            for (int col = 3; col >= 0; --col) {
                const int k = (i + col) * rows + 4 * g;
                carry[g] = cv::v_load(ta + k) + cv::v_load(tc + k) * carry[g];
                column[col] = carry[g];
            }
            cv::v_float32x4 r0, r1, r2, r3;
            cv::v_transpose4x4(column[0], column[1], column[2], column[3], r0, r1, r2, r3);
            float* out = value + top + (parity + 8 * g) * S + i;
            cv::v_store(out, r0), cv::v_store(out + 2 * S, r1), cv::v_store(out + 4 * S, r2), cv::v_store(out + 6 * S, r3);
        }
    }
}

}  // namespace
#endif

void Diffusion::rows_scalar(Level& l, const Block& b) {
    // The rows of one colour run interleaved, x outer and rows inner: the chains of different rows
    // overlap instead of waiting on each other.
    const int S = l.stride, bw = b.x1 - b.x0, bh = b.y1 - b.y0;
    float* value = l.value;
    const float* data = l.data;
    const std::uint8_t* links = l.links;
    const int top = l.at(b.x0, b.y0);
    float* const fa = block_a_;
    float* const fb = block_b_;
    float* const fc = block_c_;
    float carry[kMaxBlock / 2 + 1];
    for (int parity = 0; parity < 2; ++parity) {
        const int rows = (bh - parity + 1) / 2;
        for (int r = 0; r < rows; ++r) {
            const int j = parity + 2 * r, row = top + j * S;
            float* a_row = fa + j * bw;
            float* b_row = fb + j * bw;
            float* c_row = fc + j * bw;
            int i = 0;
#if CV_SIMD128
            for (; i + 4 <= bw; i += 4) {
                const int p = row + i;
                const cv::v_uint32x4 m = load_links4(links + p);
                const cv::v_float32x4 g = cv::v_load(l.g_row + p);
                const cv::v_float32x4 rhs = cv::v_load(data + p) + (cv::v_load(value + p - S) & lanes_with(m, kUp)) +
                                            (cv::v_load(value + p + S) & lanes_with(m, kDown));
                cv::v_store(a_row + i, g * rhs);
                cv::v_store(b_row + i, g & lanes_with(m, kLeft));
                cv::v_store(c_row + i, g & lanes_with(m, kRight));
            }
#endif
            for (; i < bw; ++i) {
                const int p = row + i;
                const std::uint8_t m = links[p];
                const float g = l.g_row[p];
                a_row[i] = g * (data[p] + bit(m, kUp) * value[p - S] + bit(m, kDown) * value[p + S]);
                b_row[i] = g * bit(m, kLeft);
                c_row[i] = g * bit(m, kRight);
            }
            // Across the block's left and right borders: fringe terms of B (the recurrences restart).
            a_row[0] += b_row[0] * value[row - 1];
            a_row[bw - 1] += c_row[bw - 1] * value[row + bw];
            b_row[0] = 0;
            c_row[bw - 1] = 0;
        }
        for (int r = 0; r < rows; ++r) carry[r] = 0;
        for (int i = 0; i < bw; ++i)
            for (int r = 0; r < rows; ++r) {
                const int k = (parity + 2 * r) * bw + i;
                carry[r] = fa[k] + fb[k] * carry[r];
                fa[k] = carry[r];
            }
        for (int r = 0; r < rows; ++r) carry[r] = 0;
        for (int i = bw - 1; i >= 0; --i)
            for (int r = 0; r < rows; ++r) {
                const int j = parity + 2 * r, k = j * bw + i;
                carry[r] = fa[k] + fc[k] * carry[r];
                value[top + j * S + i] = carry[r];
            }
    }
}

#if CV_SIMD128
void Diffusion::rows_simd(Level& l, const Block& b) {
    // The rows of one colour as the 4 lanes of a vector (row_recurrences).
    const int S = l.stride, bw = b.x1 - b.x0, bh = b.y1 - b.y0, groups = bh / 8;
    const int top = l.at(b.x0, b.y0);
    for (int parity = 0; parity < 2; ++parity) {
        switch (groups) {
            case 1: row_recurrences<1>(l.g_row, l.links, l.data, l.value, top, S, bw, parity, groups, block_a_, block_c_); break;
            case 2: row_recurrences<2>(l.g_row, l.links, l.data, l.value, top, S, bw, parity, groups, block_a_, block_c_); break;
            case 4: row_recurrences<4>(l.g_row, l.links, l.data, l.value, top, S, bw, parity, groups, block_a_, block_c_); break;
            case 8: row_recurrences<8>(l.g_row, l.links, l.data, l.value, top, S, bw, parity, groups, block_a_, block_c_); break;
            default: row_recurrences<0>(l.g_row, l.links, l.data, l.value, top, S, bw, parity, groups, block_a_, block_c_);
        }
    }
}
#endif

Diffusion::Change Diffusion::visit(Level& l, const Block& b, bool rows) {
    // One IBS iteration on a block (the seed's ForwardSubstitution, BackwardSubstitution), first along
    // its rows (unless `rows` is false: a columns-only visit), then along its columns. With the pivots G set up once, M = G (B + a M_prev) and
    // X = M + G c X_next (a, c: the couplings to the previous and next pixel of the line, 0 or 1); B
    // holds the data term and the couplings to the fringes (the neighbouring lines, and across the block
    // border the neighbouring blocks, with their latest values). The parts that do not wait on the
    // previous pixel are computed first for the whole block, 4 pixels at a time, into A = G B (B' = G a
    // folded into the forward pass for the rows) and C = G c, so the recurrences themselves are one multiply-add per pixel. Pixels that are not free
    // have G = 1, no couplings and B = their value, so they come out unchanged.
    const int S = l.stride, bw = b.x1 - b.x0, bh = b.y1 - b.y0;
    float* value = l.value;
    const float* data = l.data;
    const std::uint8_t* links = l.links;
    const int top = l.at(b.x0, b.y0);
    // The values before the visit, for a full one (a loop, not a library copy: a call per 16-pixel row
    // cost as much).
    for (int j = 0; rows && j < bh; ++j) {
        const float* from = value + top + j * S;
        float* to = block_before_ + j * bw;
        int i = 0;
#if CV_SIMD128
        for (; i + 4 <= bw; i += 4) cv::v_store(to + i, cv::v_load(from + i));
#endif
        for (; i < bw; ++i) to[i] = from[i];
    }
    float* const fa = block_a_;
    float* const fc = block_c_;
#if CV_SIMD128
    const cv::v_float32x4 zero4 = cv::v_setzero_f32();
#endif

    // Rows in two colours (even rows of the block, then odd: zebra line Gauss-Seidel): the rows of one
    // colour do not depend on each other.
    if (rows) {
#if CV_SIMD128
        if (bw % 4 == 0 && bh % 8 == 0) rows_simd(l, b);
        else
#endif
            rows_scalar(l, b);
    }
    // Columns, all of the block's at once walking down for M and up for X (contiguous memory, 4 lanes at
    // a time; the left and right fringes are the values the rows just left). The line above the block's
    // first row is a fringe term of B, inside the block it is M_prev: the same form, a different source.
    for (int j = 0; j < bh; ++j) {
        const int row = top + j * S;
        const float* above = j > 0 ? fa + (j - 1) * bw : value + row - S;
        const bool last = j == bh - 1;
        float* m_row = fa + j * bw;
        float* c_row = fc + j * bw;
        int i = 0;
#if CV_SIMD128
        for (; i + 4 <= bw; i += 4) {
            const int p = row + i;
            const cv::v_uint32x4 m = load_links4(links + p);
            const cv::v_float32x4 g = cv::v_load(l.g_col + p);
            const cv::v_float32x4 down = lanes_with(m, kDown);
            const cv::v_float32x4 below = last ? cv::v_load(value + p + S) & down : zero4;
            const cv::v_float32x4 rhs = cv::v_load(data + p) + (cv::v_load(value + p - 1) & lanes_with(m, kLeft)) +
                                        (cv::v_load(value + p + 1) & lanes_with(m, kRight)) +
                                        (cv::v_load(above + i) & lanes_with(m, kUp)) + below;
            cv::v_store(m_row + i, g * rhs);
            cv::v_store(c_row + i, g & down);
        }
#endif
        for (; i < bw; ++i) {
            const int p = row + i;
            const std::uint8_t m = links[p];
            const float g = l.g_col[p];
            const float rhs = data[p] + bit(m, kLeft) * value[p - 1] + bit(m, kRight) * value[p + 1] + bit(m, kUp) * above[i] +
                              (last ? bit(m, kDown) * value[p + S] : 0.0f);
            m_row[i] = g * rhs;
            c_row[i] = g * bit(m, kDown);
        }
    }
    // Backward, and how far the visit moved the block and each of its border lines (which decide the
    // neighbours' visits), against the values before it. The largest changes are kept as vectors and
    // reduced once: the block's, its top and bottom rows', and the lanes of its left and right columns
    // (the scalar tail adds the pixels the vectors do not reach).
    Change ch;
#if CV_SIMD128
    cv::v_float32x4 all4 = zero4, top4 = zero4, bottom4 = zero4, left4 = zero4, right4 = zero4;
    const bool whole_vectors = bw % 4 == 0;
#endif
    for (int j = bh - 1; j >= 0; --j) {
        const int row = top + j * S;
        const float* m_row = fa + j * bw;
        const float* c_row = fc + j * bw;
        const float* below = j + 1 < bh ? value + row + S : zero_line_;
        // The values before the visit: saved before the rows moved them, or (columns only) still in place,
        // each read before it is overwritten.
        const float* before = rows ? block_before_ + j * bw : value + row;
        float row_change = 0;
        int i = 0;
#if CV_SIMD128
        cv::v_float32x4 row4 = zero4, first4 = zero4, last4 = zero4;
        for (; i + 4 <= bw; i += 4) {
            const cv::v_float32x4 v = cv::v_load(m_row + i) + cv::v_load(c_row + i) * cv::v_load(below + i);
            last4 = cv::v_abs(v - cv::v_load(before + i));
            if (i == 0) first4 = last4;
            row4 = cv::v_max(row4, last4);
            cv::v_store(value + row + i, v);
        }
        all4 = cv::v_max(all4, row4);
        left4 = cv::v_max(left4, first4);
        if (whole_vectors) right4 = cv::v_max(right4, last4);
        if (j == 0) top4 = row4;
        if (j == bh - 1) bottom4 = row4;
#endif
        for (; i < bw; ++i) {
            // The change before the store: in a columns-only visit `before` is the value itself.
            const float v = m_row[i] + c_row[i] * below[i], change = std::abs(v - before[i]);
            value[row + i] = v;
            row_change = std::max(row_change, change);
            if (i == 0) ch.left = std::max(ch.left, change);  // not reached by the vectors (bw < 4)
            if (i == bw - 1) ch.right = std::max(ch.right, change);
        }
        ch.all = std::max(ch.all, row_change);
        if (j == 0) ch.top = std::max(ch.top, row_change);
        if (j == bh - 1) ch.bottom = std::max(ch.bottom, row_change);
    }
#if CV_SIMD128
    ch.all = std::max(ch.all, cv::v_reduce_max(all4));
    ch.top = std::max(ch.top, cv::v_reduce_max(top4));
    ch.bottom = std::max(ch.bottom, cv::v_reduce_max(bottom4));
    ch.left = std::max(ch.left, cv::v_extract_n<0>(left4));
    if (whole_vectors) ch.right = std::max(ch.right, cv::v_extract_n<3>(right4));
#endif
    return ch;
}

float Diffusion::residual(const Level& l, const Block& b) const {
    // |A u - B| / diag of each free pixel (the seed's ComputeMaximumResidual), exact, as |u - sum / diag|
    // with sum the data term and the coupled neighbours. A pixel that is not free has no couplings, its
    // value as the data term and 1 / diag = 1: its residual is exactly 0 without a test.
    const int S = l.stride;
    const float* u = l.value;
    float worst = 0;
    for (int y = b.y0; y < b.y1; ++y) {
        const int row = l.at(0, y);
        int p = row + b.x0;
#if CV_SIMD128
        cv::v_float32x4 worst4 = cv::v_setzero_f32();
        for (; p + 4 <= row + b.x1; p += 4) {
            const cv::v_uint32x4 m = load_links4(l.links + p);
            const cv::v_float32x4 sum = cv::v_load(l.data + p) + (cv::v_load(u + p - 1) & lanes_with(m, kLeft)) +
                                        (cv::v_load(u + p + 1) & lanes_with(m, kRight)) + (cv::v_load(u + p - S) & lanes_with(m, kUp)) +
                                        (cv::v_load(u + p + S) & lanes_with(m, kDown));
            worst4 = cv::v_max(worst4, cv::v_abs(cv::v_load(u + p) - sum * cv::v_load(l.inv_diag + p)));
        }
        worst = std::max(worst, cv::v_reduce_max(worst4));
#endif
        for (; p < row + b.x1; ++p) {
            const std::uint8_t m = l.links[p];
            const float sum = l.data[p] + bit(m, kLeft) * u[p - 1] + bit(m, kRight) * u[p + 1] + bit(m, kUp) * u[p - S] +
                              bit(m, kDown) * u[p + S];
            worst = std::max(worst, std::abs(u[p] - sum * l.inv_diag[p]));
        }
    }
    return worst;
}

void Diffusion::restrict_level(const Level& fine, Level& coarse) {
    // A coarse pixel takes the region most of its 2x2 fine pixels have, and the mean known value of
    // those fine pixels in that region. (Fine pixels past an odd edge are the empty frame.)
    const int S = fine.stride;
    auto one_pixel = [&](int X, int Y) {
        const int f = fine.at(2 * X, 2 * Y);
        const int kids[4] = {f, f + 1, f + S, f + S + 1};
        std::uint16_t best = fine.region[f];
        if (best != fine.region[f + 1] || best != fine.region[f + S] || best != fine.region[f + S + 1]) {
            // A region border: the majority (inside a region, the common case, all four agree).
            best = 0;
            int best_count = 0;
            for (int i = 0; i < 4; ++i) {
                const std::uint16_t label = fine.region[kids[i]];
                if (label == 0) continue;
                int count = 0;
                for (int j = 0; j < 4; ++j) count += fine.region[kids[j]] == label;
                if (count > best_count) best_count = count, best = label;
            }
        }
        float sum = 0;
        int known = 0;
        for (int i = 0; i < 4; ++i) {
            const bool use = best != 0 && fine.region[kids[i]] == best && fine.known[kids[i]] > 0;
            sum += use ? fine.known[kids[i]] : 0.0f;
            known += use;
        }
        const int c = coarse.at(X, Y);
        coarse.region[c] = best;
        coarse.known[c] = sum * kInverse.of[known];  // of[0] is 0: no known value
    };
    for (int Y = 0; Y < coarse.height; ++Y) {
        int X = 0;
#if CV_SIMD128
        // 8 coarse pixels at once as if all their 2x2 fine pixels agreed on the region (even and odd
        // fine columns split by a deinterleaving load); those on a region border again one at a time.
        const cv::v_uint16x8 zero16 = cv::v_setzero_u16();
        const cv::v_float32x4 zero = cv::v_setzero_f32(), one = cv::v_setall_f32(1.0f);
        for (; X + 8 <= coarse.width; X += 8) {
            const int f = fine.at(2 * X, 2 * Y);
            cv::v_uint16x8 top_even, top_odd, bottom_even, bottom_odd;
            cv::v_load_deinterleave(fine.region + f, top_even, top_odd);
            cv::v_load_deinterleave(fine.region + f + S, bottom_even, bottom_odd);
            const int agree = cv::v_signmask((top_even == top_odd) & (top_even == bottom_even) & (top_even == bottom_odd));
            const int c = coarse.at(X, Y);
            cv::v_store(coarse.region + c, top_even);
            cv::v_int32x4 in_region[2];
            cv::v_expand(cv::v_reinterpret_as_s16(top_even != zero16), in_region[0], in_region[1]);
            for (int h = 0; h < 2; ++h) {
                cv::v_float32x4 k0, k1, k2, k3;
                cv::v_load_deinterleave(fine.known + f + 8 * h, k0, k1);
                cv::v_load_deinterleave(fine.known + f + S + 8 * h, k2, k3);
                const cv::v_float32x4 region_mask = cv::v_reinterpret_as_f32(in_region[h]);
                const cv::v_float32x4 m0 = cv::v_reinterpret_as_f32(k0 > zero), m1 = cv::v_reinterpret_as_f32(k1 > zero);
                const cv::v_float32x4 m2 = cv::v_reinterpret_as_f32(k2 > zero), m3 = cv::v_reinterpret_as_f32(k3 > zero);
                const cv::v_float32x4 count = ((one & m0) + (one & m1) + (one & m2) + (one & m3)) & region_mask;
                const cv::v_float32x4 sum = (k0 & m0) + (k1 & m1) + (k2 & m2) + (k3 & m3);
                const cv::v_float32x4 has = cv::v_reinterpret_as_f32(count > zero);
                cv::v_store(coarse.known + c + 4 * h, (sum / cv::v_select(has, count, one)) & has);
            }
            if (agree != 0xFF)
                for (int k = 0; k < 8; ++k)
                    if (!((agree >> k) & 1)) one_pixel(X + k, Y);  // a region border: the majority
        }
#endif
        for (; X < coarse.width; ++X) one_pixel(X, Y);
    }
}

void Diffusion::prolong(const Level& coarse, Level& fine) {
    // Bilinear prolongation inside a region: a free fine pixel starts from the 4 coarse pixels around
    // it (weights 9, 3, 3, 1 / 16 by distance) that have an estimate and are of its region, renormalised;
    // with none of them, from any coarse neighbour of its region; with none at all it keeps its
    // component's mean (setup). The block sweeps do the rest. The coarse level's region map holds 0
    // where it has no estimate (run, after its solve), so one comparison tells both.
    static constexpr int kOffsets[9][2] = {{0, 0}, {-1, 0}, {1, 0}, {0, -1}, {0, 1}, {-1, -1}, {1, -1}, {-1, 1}, {1, 1}};
    const int CS = coarse.stride, CW = coarse.width;
    const std::uint16_t* coarse_region = coarse.region;
    const float* coarse_value = coarse.value;
    const std::uint16_t* fine_region = fine.region;
    const std::uint8_t* fine_links = fine.links;
    float* fine_value = fine.value;
    for (int y = 0; y < fine.height; ++y) {
        const int Y = std::min(y / 2, coarse.height - 1), dy = (y % 2 == 0) ? -CS : CS;
        const int row = fine.at(0, y), coarse_row = coarse.at(0, Y);
        // None of the four: any coarse neighbour of its region, else the component's mean stays.
        auto fallback = [&](int x) {
            const int base = coarse_row + std::min(x / 2, CW - 1);
            for (const auto& o : kOffsets) {
                const int c = base + o[0] + o[1] * CS;  // the frame has no region
                if (coarse_region[c] == fine_region[row + x]) {
                    fine_value[row + x] = coarse_value[c];
                    break;
                }
            }
        };
        int x = 0;
#if CV_SIMD128
        // 8 fine pixels from 4 coarse columns: the nearer coarse column of fine pixels 2k and 2k + 1 is k
        // (a zip of the coarse row with itself), the farther k - 1 and k + 1 (a zip of the row shifted
        // left and right).
        const cv::v_float32x4 one = cv::v_setall_f32(1.0f), three = cv::v_setall_f32(3.0f), nine = cv::v_setall_f32(9.0f);
        const cv::v_float32x4 zero = cv::v_setzero_f32();
        for (; x + 8 <= fine.width; x += 8) {
            const int p = row + x, near = coarse_row + x / 2, far = near + dy;
            const cv::v_uint16x8 r = cv::v_load(fine_region + p);
            auto same = [&](const std::uint16_t* c, bool far_x, cv::v_float32x4& lo, cv::v_float32x4& hi) {
                cv::v_uint16x8 z0, z1;
                if (far_x) cv::v_zip(cv::v_load_low(c - 1), cv::v_load_low(c + 1), z0, z1);
                else cv::v_zip(cv::v_load_low(c), cv::v_load_low(c), z0, z1);
                cv::v_int32x4 m0, m1;
                cv::v_expand(cv::v_reinterpret_as_s16(z0 == r), m0, m1);
                lo = cv::v_reinterpret_as_f32(m0);
                hi = cv::v_reinterpret_as_f32(m1);
            };
            auto values = [&](const float* c, bool far_x, cv::v_float32x4& lo, cv::v_float32x4& hi) {
                if (far_x) cv::v_zip(cv::v_load(c - 1), cv::v_load(c + 1), lo, hi);
                else cv::v_zip(cv::v_load(c), cv::v_load(c), lo, hi);
            };
            cv::v_float32x4 m[4][2], v[4][2];  // near-near (9), near row far column (3), far row near column (3), far-far (1)
            same(coarse_region + near, false, m[0][0], m[0][1]);
            same(coarse_region + near, true, m[1][0], m[1][1]);
            same(coarse_region + far, false, m[2][0], m[2][1]);
            same(coarse_region + far, true, m[3][0], m[3][1]);
            values(coarse_value + near, false, v[0][0], v[0][1]);
            values(coarse_value + near, true, v[1][0], v[1][1]);
            values(coarse_value + far, false, v[2][0], v[2][1]);
            values(coarse_value + far, true, v[3][0], v[3][1]);
            bool any_fallback = false;
            for (int h = 0; h < 2; ++h) {
                const cv::v_float32x4 weight = (nine & m[0][h]) + (three & m[1][h]) + (three & m[2][h]) + (one & m[3][h]);
                const cv::v_float32x4 sum = ((nine * v[0][h]) & m[0][h]) + ((three * v[1][h]) & m[1][h]) +
                                            ((three * v[2][h]) & m[2][h]) + (v[3][h] & m[3][h]);
                const cv::v_float32x4 has = cv::v_reinterpret_as_f32(weight > zero);
                const cv::v_float32x4 free = lanes_with(load_links4(fine_links + p + 4 * h), kFree);
                float* out = fine_value + p + 4 * h;
                cv::v_store(out, cv::v_select(free & has, sum / cv::v_select(has, weight, one), cv::v_load(out)));
                any_fallback = any_fallback || cv::v_check_any(free & ~has);
            }
            if (any_fallback)
                for (int k = 0; k < 8; ++k) {
                    const int q = p + k;
                    const int base = coarse_row + (x + k) / 2, dx = (x + k) % 2 == 0 ? -1 : 1;
                    const std::uint16_t rk = fine_region[q];
                    const bool none = coarse_region[base] != rk && coarse_region[base + dx] != rk && coarse_region[base + dy] != rk &&
                                      coarse_region[base + dx + dy] != rk;
                    if ((fine_links[q] & kFree) && none) fallback(x + k);
                }
        }
#endif
        for (; x < fine.width; ++x) {
            const int p = row + x;
            // The coarse pixel centres nearest to this fine pixel's centre: (x + 0.5) / 2 - 0.5 in coarse units.
            const int base = coarse_row + std::min(x / 2, CW - 1), dx = (x % 2 == 0) ? -1 : 1;
            const std::uint16_t r = fine_region[p];
            const int w0 = coarse_region[base] == r ? 9 : 0, w1 = coarse_region[base + dx] == r ? 3 : 0;
            const int w2 = coarse_region[base + dy] == r ? 3 : 0, w3 = coarse_region[base + dx + dy] == r ? 1 : 0;
            const int weight = w0 + w1 + w2 + w3;
            if (!(fine_links[p] & kFree)) continue;
            if (weight == 0) {
                fallback(x);
                continue;
            }
            fine_value[p] = (static_cast<float>(w0) * coarse_value[base] + static_cast<float>(w1) * coarse_value[base + dx] +
                             static_cast<float>(w2) * coarse_value[base + dy] + static_cast<float>(w3) * coarse_value[base + dx + dy]) *
                            kInverse.of[weight];
        }
    }
}

void Diffusion::solve_level(Level& l, float tol, DiffusionStats* stats) {
    const int n = l.blocks_x * l.blocks_y, BX = l.blocks_x;
    const std::uint8_t* has_free = l.has_free;
    std::copy_n(has_free, n, l.dirty);
    std::copy_n(has_free, n, stale_);
    std::fill(block_residual_, block_residual_ + n, 0.0f);
    std::fill(visits_, visits_ + n, std::uint8_t{0});
    const int cycle = 1 + cfg_.column_visits;
    long long updates = 0;
    int pass = 0;
    bool converged = false;
    // Visits are scheduled by how far they move values (a cheap by-product of a visit): a block is
    // due while it moves by more than visit_tol. That only orders the work; the exact residuals decide.
    const float visit_tol = tol * static_cast<float>(cfg_.visit_change_factor);
    auto check_stale = [&] {
        // The exact residual of each block that moved, or has a neighbour that moved, since its last check.
        bool any = false;
        for (int k = 0; k < n; ++k) {
            if (stale_[k]) {
                block_residual_[k] = residual(l, block(l, k));
                stale_[k] = 0;
            }
            if (block_residual_[k] > tol) l.dirty[k] = 1, any = true;
        }
        return any;
    };
    while (pass < cfg_.max_iterations) {
        ++pass;
        bool any = false;
        // Raster order, reversed every other pass, so that values travel both ways equally fast.
        for (int i = 0; i < n; ++i) {
            const int k = pass % 2 == 1 ? i : n - 1 - i;
            if (!l.dirty[k]) continue;
            const Block b = block(l, k);
            // Each block's first visit is full, then column_visits of its columns only, and so on.
            const Change c = visit(l, b, visits_[k] == 0);
            visits_[k] = static_cast<std::uint8_t>((visits_[k] + 1) % cycle);
            updates += (b.x1 - b.x0) * (b.y1 - b.y0);
            l.dirty[k] = c.all > visit_tol;
            stale_[k] = 1;
            const bool has_up = k >= BX, has_down = k + BX < n, has_left = k % BX > 0, has_right = k % BX + 1 < BX;
            // A neighbour without a free pixel keeps residual 0 whatever its fringe does.
            if (has_up && c.top > 0 && has_free[k - BX]) stale_[k - BX] = 1, l.dirty[k - BX] |= c.top > visit_tol;
            if (has_down && c.bottom > 0 && has_free[k + BX]) stale_[k + BX] = 1, l.dirty[k + BX] |= c.bottom > visit_tol;
            if (has_left && c.left > 0 && has_free[k - 1]) stale_[k - 1] = 1, l.dirty[k - 1] |= c.left > visit_tol;
            if (has_right && c.right > 0 && has_free[k + 1]) stale_[k + 1] = 1, l.dirty[k + 1] |= c.right > visit_tol;
            any = true;
        }
        if (any) continue;
        // Nothing moves by more than the tolerance: check the exact residuals.
        if (!check_stale()) {
            converged = true;
            break;
        }
    }
    if (stats != nullptr) {
        if (!converged) check_stale();
        float worst = 0;
        for (int k = 0; k < n; ++k) worst = std::max(worst, block_residual_[k]);
        stats->iterations = pass;
        stats->max_residual_px = worst;
        stats->converged = worst <= tol;
        stats->sweeps = static_cast<double>(updates) / (static_cast<double>(l.width) * l.height);
    }
}

DiffusionStats Diffusion::run(const cv::Mat& sparse, const cv::Mat& regions, cv::Mat& dense, cv::Mat* confidence) {
    Level& top = levels_[0];
    const cv::Size size(top.width, top.height);
    if (sparse.size() != size || sparse.type() != CV_32FC1 || regions.size() != size || regions.type() != CV_16UC1 ||
        dense.size() != size || dense.type() != CV_32FC1 ||
        (confidence != nullptr && (confidence->size() != size || confidence->type() != CV_8UC1)))
        throw std::invalid_argument("diffusion: expected CV_32FC1 sparse and dense, CV_16UC1 regions, CV_8UC1 confidence, of the configured size");
    DiffusionStats stats;
    // Samples under the search floor are unknown (so every estimate, a mean of samples, is at or above it).
    const float floor_px = std::max(static_cast<float>(cfg_.min_disparity_px), std::numeric_limits<float>::min());
    for (int y = 0; y < top.height; ++y) {
        const float* in = sparse.ptr<float>(y);
        float* known = top.known + top.at(0, y);
        for (int x = 0; x < top.width; ++x) known[x] = in[x] >= floor_px ? in[x] : 0.0f;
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
        if (k > 0) {
            // For the prolongation: the region map of this level, 0 where it has no estimate.
            Level& l = levels_[k];
            for (int y = 0; y < l.height; ++y) {
                const int row = l.at(0, y);
                int x = 0;
#if CV_SIMD128
                for (; x + 8 <= l.width; x += 8) {
                    const int p = row + x;
                    const cv::v_int32x4 lo = cv::v_reinterpret_as_s32(estimated4(l.links + p, l.data + p));
                    const cv::v_int32x4 hi = cv::v_reinterpret_as_s32(estimated4(l.links + p + 4, l.data + p + 4));
                    cv::v_store(l.region + p, cv::v_load(l.region + p) & cv::v_reinterpret_as_u16(cv::v_pack(lo, hi)));
                }
#endif
                for (int p = row + x; p < row + l.width; ++p)
                    if (!((l.links[p] & kFree) || l.data[p] > 0)) l.region[p] = 0;
            }
        }
    }
    for (int y = 0; y < top.height; ++y) {
        auto* out = dense.ptr<float>(y);
        const int row = top.at(0, y);
        int x = 0;
#if CV_SIMD128
        cv::v_int32x4 solved = cv::v_setzero_s32();  // minus the count (a true mask is -1)
        for (; x + 4 <= top.width; x += 4) {
            const cv::v_float32x4 estimated = estimated4(top.links + row + x, top.data + row + x);
            cv::v_store(out + x, cv::v_load(top.value + row + x) & estimated);
            solved += cv::v_reinterpret_as_s32(estimated);
        }
        stats.solved_pixels -= cv::v_reduce_sum(solved);
#endif
        for (; x < top.width; ++x) {
            const int p = row + x;
            const bool estimated = (top.links[p] & kFree) || top.data[p] > 0;
            out[x] = estimated ? top.value[p] : 0.0f;
            stats.solved_pixels += estimated;
        }
    }
    if (confidence != nullptr) stats.confident_pixels = support(*confidence);
    return stats;
}

int Diffusion::support(cv::Mat& confidence) {
    // The distance along its region from each estimated pixel to the nearest sample: a chamfer distance
    // (steps 1 and sqrt 2, a diagonal step only where one of the two 4-neighbour paths stays in the
    // region), a forward and a backward raster pass. The finest level's pivots are free after the solve
    // (setup computes them again every run): they hold the distances.
    Level& l = levels_[0];
    const int W = l.width, H = l.height, S = l.stride;
    const std::uint16_t* region = l.region;
    const float* known = l.known;
    float* dist = l.g_row;
    float* nearest = l.g_col;  // the value of that sample
    constexpr float kFar = 1e30f, kDiagonal = 1.41421356f;
    auto estimated = [&](int p) { return (l.links[p] & kFree) || l.data[p] > 0; };
    for (int y = 0; y < H; ++y)
        for (int p = l.at(0, y); p < l.at(W, y); ++p) {
            const std::uint16_t r = region[p];
            float d = estimated(p) && known[p] > 0 ? 0.0f : kFar, v = known[p];
            auto take = [&](int q, float step) {
                if (dist[q] + step < d) d = dist[q] + step, v = nearest[q];
            };
            if (r != 0 && d > 0) {
                const bool left = region[p - 1] == r, up = region[p - S] == r, right = region[p + 1] == r;
                if (left) take(p - 1, 1.0f);
                if (up) take(p - S, 1.0f);
                if (region[p - S - 1] == r && (left || up)) take(p - S - 1, kDiagonal);
                if (region[p - S + 1] == r && (right || up)) take(p - S + 1, kDiagonal);
            }
            dist[p] = d;
            nearest[p] = v;
        }
    const float radius = static_cast<float>(cfg_.support_radius_px);
    const float max_change = static_cast<float>(cfg_.support_change_px);
    int supported = 0;
    for (int y = H - 1; y >= 0; --y) {
        auto* out = confidence.ptr<std::uint8_t>(y);
        for (int x = W - 1; x >= 0; --x) {
            const int p = l.at(x, y);
            const std::uint16_t r = region[p];
            float d = dist[p], v = nearest[p];
            auto take = [&](int q, float step) {
                if (dist[q] + step < d) d = dist[q] + step, v = nearest[q];
            };
            if (r != 0 && d > 0) {
                const bool right = region[p + 1] == r, down = region[p + S] == r, left = region[p - 1] == r;
                if (right) take(p + 1, 1.0f);
                if (down) take(p + S, 1.0f);
                if (region[p + S + 1] == r && (right || down)) take(p + S + 1, kDiagonal);
                if (region[p + S - 1] == r && (left || down)) take(p + S - 1, kDiagonal);
                dist[p] = d;
                nearest[p] = v;
            }
            std::uint8_t c = 0;
            const float change = std::abs(l.value[p] - v);
            if (!estimated(p)) c = 0;
            else if (d == 0) c = 255;
            else if (d <= radius && change <= max_change)
                c = static_cast<std::uint8_t>(1.0f + 253.0f * (1.0f - d / radius) * (1.0f - change / max_change) + 0.5f);
            out[x] = c;
            supported += c > 0;
        }
    }
    return supported;
}

}  // namespace roomsense::algo
