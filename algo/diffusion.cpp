#include "algo/diffusion.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace roomsense::algo {
namespace {

// c_ij of the seed's piecewise isotropic form: 1 between active pixels of the same (non-zero) region.
inline float coupling(std::uint16_t ra, std::uint8_t aa, std::uint16_t rb, std::uint8_t ab) {
    return (ra != 0 && ra == rb && aa && ab) ? 1.0f : 0.0f;
}

constexpr std::uint8_t kLeft = 1, kRight = 2, kUp = 4, kDown = 8, kFixed = 16, kFree = 32;

}  // namespace

Diffusion::Diffusion(const DiffusionConfig& cfg, cv::Size size, Arena& arena) : cfg_(cfg) {
    if (cfg.levels < 1 || cfg.levels > 8) throw std::invalid_argument("diffusion.levels must be 1..8");
    if (cfg.max_iterations < 1) throw std::invalid_argument("diffusion.max_iterations must be >= 1");
    cv::Size s = size;
    for (int k = 0; k < cfg.levels; ++k) {
        Level& l = levels_[k];
        l.size = s;
        l.known = arena.mat(s, CV_32FC1, "diffusion known");
        l.region = arena.mat(s, CV_16UC1, "diffusion regions");
        l.value = arena.mat(s, CV_32FC1, "diffusion values");
        l.active = arena.mat(s, CV_8UC1, "diffusion active");
        l.links = arena.mat(s, CV_8UC1, "diffusion matrix");
        l.data = arena.mat(s, CV_32FC1, "diffusion matrix");
        l.g_row = arena.mat(s, CV_32FC1, "diffusion recurrences");
        l.q_row = arena.mat(s, CV_32FC1, "diffusion recurrences");
        l.g_col = arena.mat(s, CV_32FC1, "diffusion recurrences");
        l.q_col = arena.mat(s, CV_32FC1, "diffusion recurrences");
        level_count_ = k + 1;
        if (s.width < 8 || s.height < 8) break;
        s = cv::Size((s.width + 1) / 2, (s.height + 1) / 2);
    }
    const auto longest = static_cast<std::size_t>(std::max(size.width, size.height));
    line_m_ = arena.array<float>(longest, "diffusion line");
    column_m_ = arena.mat(size, CV_32FC1, "diffusion columns");
    queue_ = arena.array<std::int32_t>(static_cast<std::size_t>(size.area()), "diffusion queue");
}

void Diffusion::reachable(Level& l) {
    // Pixels that can get an estimate: joined to a known pixel through c_ij = 1 edges.
    const int W = l.size.width, H = l.size.height;
    int head = 0, tail = 0;
    for (int y = 0; y < H; ++y) {
        auto* a = l.active.ptr<std::uint8_t>(y);
        const auto* k = l.known.ptr<float>(y);
        const auto* r = l.region.ptr<std::uint16_t>(y);
        for (int x = 0; x < W; ++x) {
            a[x] = k[x] > 0 && r[x] != 0 ? 1 : 0;
            if (a[x]) queue_[tail++] = y * W + x;
        }
    }
    while (head < tail) {
        const int p = queue_[head++];
        const int y = p / W, x = p % W;
        const std::uint16_t reg = l.region.at<std::uint16_t>(y, x);
        const int nx[4] = {x - 1, x + 1, x, x}, ny[4] = {y, y, y - 1, y + 1};
        for (int n = 0; n < 4; ++n) {
            if (nx[n] < 0 || ny[n] < 0 || nx[n] >= W || ny[n] >= H) continue;
            std::uint8_t& a = l.active.at<std::uint8_t>(ny[n], nx[n]);
            if (a || l.region.at<std::uint16_t>(ny[n], nx[n]) != reg) continue;
            a = 1;
            queue_[tail++] = ny[n] * W + nx[n];
        }
    }
}

void Diffusion::prepare(Level& l) {
    // The matrix of the steady state (seed 000: lambda u_i - sum c_ij u_j = 0, lambda = 1/phi = 4 inside
    // a region; here the diagonal is the sum of the couplings, which equals 4 inside a region and keeps
    // the solution a weighted mean at region borders). Estimation mode: known pixels are fixed rows.
    const int W = l.size.width, H = l.size.height;
    const float w = static_cast<float>(cfg_.data_weight);
    for (int y = 0; y < H; ++y) {
        const auto* reg = l.region.ptr<std::uint16_t>(y);
        const auto* act = l.active.ptr<std::uint8_t>(y);
        const auto* known = l.known.ptr<float>(y);
        const auto* up_r = y > 0 ? l.region.ptr<std::uint16_t>(y - 1) : nullptr;
        const auto* up_a = y > 0 ? l.active.ptr<std::uint8_t>(y - 1) : nullptr;
        const auto* dn_r = y + 1 < H ? l.region.ptr<std::uint16_t>(y + 1) : nullptr;
        const auto* dn_a = y + 1 < H ? l.active.ptr<std::uint8_t>(y + 1) : nullptr;
        auto* links = l.links.ptr<std::uint8_t>(y);
        auto* data = l.data.ptr<float>(y);
        for (int x = 0; x < W; ++x) {
            std::uint8_t m = 0;
            data[x] = 0;
            if (act[x]) {
                if (known[x] > 0 && !cfg_.filtering) {
                    m = kFixed;
                    data[x] = known[x];
                } else {
                    m = kFree;
                    if (x > 0 && coupling(reg[x], 1, reg[x - 1], act[x - 1]) > 0) m |= kLeft;
                    if (x + 1 < W && coupling(reg[x], 1, reg[x + 1], act[x + 1]) > 0) m |= kRight;
                    if (up_r && coupling(reg[x], 1, up_r[x], up_a[x]) > 0) m |= kUp;
                    if (dn_r && coupling(reg[x], 1, dn_r[x], dn_a[x]) > 0) m |= kDown;
                    if (cfg_.filtering && known[x] > 0) data[x] = w * known[x];
                }
            }
            links[x] = m;
        }
    }
    // Line recurrences (they depend on the matrix only): G = 1 / (b - a Q_prev), Q = G c, with
    // a = -c_prev, c = -c_next along the line and b the diagonal.
    auto recurrences = [&](bool rows) {
        const int lines = rows ? H : W, length = rows ? W : H;
        const std::uint8_t prev_bit = rows ? kLeft : kUp, next_bit = rows ? kRight : kDown;
        cv::Mat& g_mat = rows ? l.g_row : l.g_col;
        cv::Mat& q_mat = rows ? l.q_row : l.q_col;
        if (!rows) return;  // columns: below, all at once
        for (int line = 0; line < lines; ++line) {
            float q_prev = 0;
            for (int i = 0; i < length; ++i) {
                const int x = rows ? i : line, y = rows ? line : i;
                const std::uint8_t m = l.links.at<std::uint8_t>(y, x);
                float b = 1, a = 0, c = 0;
                if (m & kFree) {
                    b = static_cast<float>(((m & kLeft) != 0) + ((m & kRight) != 0) + ((m & kUp) != 0) + ((m & kDown) != 0));
                    if (cfg_.filtering && l.known.at<float>(y, x) > 0) b += w;
                    a = (m & prev_bit) ? -1.0f : 0.0f;
                    c = (m & next_bit) ? -1.0f : 0.0f;
                }
                const float g = 1.0f / (b - a * q_prev);
                g_mat.at<float>(y, x) = g;
                q_mat.at<float>(y, x) = q_prev = g * c;
            }
        }
    };
    recurrences(true);
    // The column systems, all columns at once walking down the rows (contiguous memory).
    for (int y = 0; y < H; ++y) {
        const auto* links = l.links.ptr<std::uint8_t>(y);
        const auto* known = l.known.ptr<float>(y);
        const float* q_up = y > 0 ? l.q_col.ptr<float>(y - 1) : nullptr;
        auto* g = l.g_col.ptr<float>(y);
        auto* q = l.q_col.ptr<float>(y);
        for (int x = 0; x < W; ++x) {
            const std::uint8_t m = links[x];
            float b = 1, a = 0, c = 0;
            if (m & kFree) {
                b = static_cast<float>(((m & kLeft) != 0) + ((m & kRight) != 0) + ((m & kUp) != 0) + ((m & kDown) != 0));
                if (cfg_.filtering && known[x] > 0) b += w;
                a = (m & kUp) ? -1.0f : 0.0f;
                c = (m & kDown) ? -1.0f : 0.0f;
            }
            g[x] = 1.0f / (b - a * (q_up ? q_up[x] : 0.0f));
            q[x] = g[x] * c;
        }
    }
}

int Diffusion::sweep(Level& l, bool rows, double& max_change) {
    if (!rows) {
        // All columns at once, walking down the rows for M and up for X: contiguous memory. The left
        // and right fringes are the previous values of the neighbouring columns.
        const int W = l.size.width, H = l.size.height;
        float change = 0;
        for (int y = 0; y < H; ++y) {
            const auto* links = l.links.ptr<std::uint8_t>(y);
            const auto* data = l.data.ptr<float>(y);
            const auto* g = l.g_col.ptr<float>(y);
            const float* u = l.value.ptr<float>(y);
            const float* m_up = y > 0 ? column_m_.ptr<float>(y - 1) : nullptr;
            float* m = column_m_.ptr<float>(y);
            for (int x = 0; x < W; ++x) {
                const std::uint8_t b = links[x];
                float rhs = data[x];
                float a = 0;
                if (b & kFree) {
                    if (b & kLeft) rhs += u[x - 1];
                    if (b & kRight) rhs += u[x + 1];
                    if (b & kUp) a = -1.0f;
                }
                m[x] = g[x] * (rhs - a * (m_up ? m_up[x] : 0.0f));
            }
        }
        for (int y = H - 1; y >= 0; --y) {
            const auto* q = l.q_col.ptr<float>(y);
            const auto* m = column_m_.ptr<float>(y);
            const float* u_down = y + 1 < H ? l.value.ptr<float>(y + 1) : nullptr;
            float* u = l.value.ptr<float>(y);
            for (int x = 0; x < W; ++x) {
                const float v = m[x] - q[x] * (u_down ? u_down[x] : 0.0f);
                change = std::max(change, std::abs(v - u[x]));
                u[x] = v;
            }
        }
        max_change = change;
        return W;
    }
    // One IBS iteration over every line (the seed's ForwardSubstitution, BackwardSubstitution): with G
    // and Q set up once, M(x) = G(x) (B(x) - a(x) M(x-1)) and X(x) = M(x) - Q(x) X(x+1), the fringes
    // (the neighbouring lines, with their latest values) and the data in B. Sweeps alternate between
    // rows and columns, so values travel as fast across the image as along it.
    const int W = l.size.width, H = l.size.height;
    const int lines = rows ? H : W, length = rows ? W : H;
    const std::ptrdiff_t vstep = static_cast<std::ptrdiff_t>(l.value.step1());
    const std::ptrdiff_t bstep = static_cast<std::ptrdiff_t>(l.links.step1());
    const std::ptrdiff_t along = rows ? 1 : vstep, across = rows ? vstep : 1;
    const std::ptrdiff_t along8 = rows ? 1 : bstep, across8 = rows ? bstep : 1;
    const std::uint8_t prev_bit = rows ? kLeft : kUp;
    const std::uint8_t fringe_a = rows ? kUp : kLeft, fringe_b = rows ? kDown : kRight;
    float* value0 = l.value.ptr<float>(0);
    const float* data0 = l.data.ptr<float>(0);
    const float* g0 = (rows ? l.g_row : l.g_col).ptr<float>(0);
    const float* q0 = (rows ? l.q_row : l.q_col).ptr<float>(0);
    const std::uint8_t* links0 = l.links.ptr<std::uint8_t>(0);
    float change = 0;
    for (int i = 0; i < lines; ++i) {
        const int line = rows ? i : lines - 1 - i;  // rows top-down, columns right-to-left
        float* u = value0 + line * across;
        const float* data = data0 + line * across;
        const float* g = g0 + line * across;
        const float* q = q0 + line * across;
        const std::uint8_t* links = links0 + line * across8;
        float m_prev = 0;
        for (int x = 0; x < length; ++x) {
            const std::ptrdiff_t o = x * along;
            const std::uint8_t m = links[x * along8];
            float rhs = data[o];
            if (m & kFree) {
                if (m & fringe_a) rhs += u[o - across];
                if (m & fringe_b) rhs += u[o + across];
            }
            const float a = (m & kFree) && (m & prev_bit) ? -1.0f : 0.0f;
            m_prev = g[o] * (rhs - a * m_prev);
            line_m_[x] = m_prev;
        }
        float next = 0;
        for (int x = length - 1; x >= 0; --x) {
            const std::ptrdiff_t o = x * along;
            const float v = line_m_[x] - q[o] * next;
            change = std::max(change, std::abs(v - u[o]));
            u[o] = v;
            next = v;
        }
    }
    max_change = change;
    return lines;
}

double Diffusion::residual(const Level& l) const {
    const int W = l.size.width, H = l.size.height;
    double worst = 0;
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x) {
            if (!l.active.at<std::uint8_t>(y, x)) continue;
            const float k = l.known.at<float>(y, x);
            if (k > 0 && !cfg_.filtering) continue;
            const std::uint16_t r = l.region.at<std::uint16_t>(y, x);
            double diag = 0, sum = 0;
            const int nx[4] = {x - 1, x + 1, x, x}, ny[4] = {y, y, y - 1, y + 1};
            for (int n = 0; n < 4; ++n) {
                if (nx[n] < 0 || ny[n] < 0 || nx[n] >= W || ny[n] >= H) continue;
                const float c = coupling(r, 1, l.region.at<std::uint16_t>(ny[n], nx[n]), l.active.at<std::uint8_t>(ny[n], nx[n]));
                diag += c;
                sum += c * l.value.at<float>(ny[n], nx[n]);
            }
            if (cfg_.filtering && k > 0) diag += cfg_.data_weight, sum += cfg_.data_weight * k;
            if (diag > 0) worst = std::max(worst, std::abs(diag * l.value.at<float>(y, x) - sum) / diag);
        }
    return worst;
}

void Diffusion::restrict_level(const Level& fine, Level& coarse) {
    // A coarse pixel takes the region most of its 2x2 fine pixels have, and the mean known value of
    // those fine pixels in that region.
    for (int Y = 0; Y < coarse.size.height; ++Y)
        for (int X = 0; X < coarse.size.width; ++X) {
            std::uint16_t labels[4] = {0, 0, 0, 0};
            float values[4] = {0, 0, 0, 0};
            int n = 0;
            for (int dy = 0; dy < 2; ++dy)
                for (int dx = 0; dx < 2; ++dx) {
                    const int x = 2 * X + dx, y = 2 * Y + dy;
                    if (x >= fine.size.width || y >= fine.size.height) continue;
                    labels[n] = fine.region.at<std::uint16_t>(y, x);
                    values[n] = fine.known.at<float>(y, x);
                    ++n;
                }
            std::uint16_t best = 0;
            int best_count = 0;
            for (int i = 0; i < n; ++i) {
                if (labels[i] == 0) continue;
                int count = 0;
                for (int j = 0; j < n; ++j) count += labels[j] == labels[i];
                if (count > best_count) best_count = count, best = labels[i];
            }
            float sum = 0;
            int known = 0;
            for (int i = 0; i < n; ++i)
                if (labels[i] == best && values[i] > 0) sum += values[i], ++known;
            coarse.region.at<std::uint16_t>(Y, X) = best;
            coarse.known.at<float>(Y, X) = known > 0 ? sum / static_cast<float>(known) : 0.0f;
        }
}

void Diffusion::prolong(const Level& coarse, Level& fine) {
    // Each fine pixel starts from its coarse parent's value when the parent is of its region, else
    // from a coarse neighbour of its region; the sweeps do the rest.
    for (int y = 0; y < fine.size.height; ++y)
        for (int x = 0; x < fine.size.width; ++x) {
            float& v = fine.value.at<float>(y, x);
            v = 0;
            if (!fine.active.at<std::uint8_t>(y, x)) continue;
            const std::uint16_t r = fine.region.at<std::uint16_t>(y, x);
            const int X = std::min(x / 2, coarse.size.width - 1), Y = std::min(y / 2, coarse.size.height - 1);
            static constexpr int kOffsets[9][2] = {{0, 0}, {-1, 0}, {1, 0}, {0, -1}, {0, 1}, {-1, -1}, {1, -1}, {-1, 1}, {1, 1}};
            for (const auto& o : kOffsets) {
                const int cx = X + o[0], cy = Y + o[1];
                if (cx < 0 || cy < 0 || cx >= coarse.size.width || cy >= coarse.size.height) continue;
                if (coarse.active.at<std::uint8_t>(cy, cx) && coarse.region.at<std::uint16_t>(cy, cx) == r) {
                    v = coarse.value.at<float>(cy, cx);
                    break;
                }
            }
            const float k = fine.known.at<float>(y, x);
            if (k > 0 && !cfg_.filtering) v = k;
        }
}

void Diffusion::solve_level(Level& l, DiffusionStats* stats) {
    prepare(l);
    int it = 0;
    double change = 0, res = 0;
    for (it = 1; it <= cfg_.max_iterations; ++it) {
        sweep(l, it % 2 == 1, change);
        if (change <= cfg_.eps_tol_px) break;
        if (it % 4 == 0) {  // after every second row + column pair
            res = residual(l);
            if (res <= cfg_.abs_err_tol_px) break;
        }
    }
    if (stats != nullptr) {
        stats->iterations = std::min(it, cfg_.max_iterations);
        stats->max_change_px = change;
        stats->max_residual_px = residual(l);
    }
}

DiffusionStats Diffusion::run(const cv::Mat& sparse, const cv::Mat& regions, cv::Mat& dense) {
    DiffusionStats stats;
    Level& top = levels_[0];
    sparse.copyTo(top.known);
    regions.copyTo(top.region);
    for (int k = 1; k < level_count_; ++k) restrict_level(levels_[k - 1], levels_[k]);
    for (int k = 0; k < level_count_; ++k) reachable(levels_[k]);
    // Coarsest level from the known values alone, then each finer one from the coarser solution.
    Level& coarsest = levels_[level_count_ - 1];
    for (int y = 0; y < coarsest.size.height; ++y)
        for (int x = 0; x < coarsest.size.width; ++x)
            coarsest.value.at<float>(y, x) = std::max(0.0f, coarsest.known.at<float>(y, x));
    solve_level(coarsest, level_count_ == 1 ? &stats : nullptr);
    for (int k = level_count_ - 2; k >= 0; --k) {
        prolong(levels_[k + 1], levels_[k]);
        solve_level(levels_[k], k == 0 ? &stats : nullptr);
    }
    for (int y = 0; y < top.size.height; ++y) {
        const auto* a = top.active.ptr<std::uint8_t>(y);
        const auto* v = top.value.ptr<float>(y);
        auto* out = dense.ptr<float>(y);
        for (int x = 0; x < top.size.width; ++x) {
            out[x] = a[x] ? v[x] : 0.0f;
            stats.solved_pixels += a[x];
        }
    }
    return stats;
}

}  // namespace roomsense::algo
