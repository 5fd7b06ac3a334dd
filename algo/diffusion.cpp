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
        level_count_ = k + 1;
        if (s.width < 8 || s.height < 8) break;
        s = cv::Size((s.width + 1) / 2, (s.height + 1) / 2);
    }
    const auto longest = static_cast<std::size_t>(std::max(size.width, size.height));
    line_a_ = arena.array<float>(longest, "diffusion line");
    line_q_ = arena.array<float>(longest, "diffusion line");
    line_g_ = arena.array<float>(longest, "diffusion line");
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

int Diffusion::sweep(Level& l, bool forward, double& max_change) {
    // One IBS sweep: every line solved exactly as a tridiagonal system (the seed's G and Q recurrences,
    // forward then backward substitution), the neighbouring lines entering as the fringes with their
    // latest values. Sweeps alternate between rows and columns (and their direction), so values travel
    // as fast across the image as along it.
    const int W = l.size.width, H = l.size.height;
    const bool rows = forward;  // odd sweeps: rows top-down; even sweeps: columns right-to-left
    const int lines = rows ? H : W, length = rows ? W : H;
    const std::ptrdiff_t along = rows ? 1 : static_cast<std::ptrdiff_t>(l.value.step1());
    const std::ptrdiff_t across = rows ? static_cast<std::ptrdiff_t>(l.value.step1()) : 1;
    const std::ptrdiff_t along8 = rows ? 1 : static_cast<std::ptrdiff_t>(l.active.step1());
    const std::ptrdiff_t across8 = rows ? static_cast<std::ptrdiff_t>(l.active.step1()) : 1;
    const std::ptrdiff_t along16 = rows ? 1 : static_cast<std::ptrdiff_t>(l.region.step1());
    const std::ptrdiff_t across16 = rows ? static_cast<std::ptrdiff_t>(l.region.step1()) : 1;
    const bool filtering = cfg_.filtering;
    const float w = static_cast<float>(cfg_.data_weight);
    float* value0 = l.value.ptr<float>(0);
    const float* known0 = l.known.ptr<float>(0);
    const std::uint8_t* active0 = l.active.ptr<std::uint8_t>(0);
    const std::uint16_t* region0 = l.region.ptr<std::uint16_t>(0);
    max_change = 0;
    for (int i = 0; i < lines; ++i) {
        const int line = rows ? i : lines - 1 - i;
        float* u = value0 + line * across;
        const float* known = known0 + line * across;  // known and value share a layout (CV_32F)
        const std::uint8_t* act = active0 + line * across8;
        const std::uint16_t* reg = region0 + line * across16;
        const bool has_prev = line > 0, has_next = line + 1 < lines;
        // Forward: G(x) = 1 / (b(x) - a(x) Q(x-1)), Q(x) = G(x) c(x), M(x) = G(x) (B(x) - a(x) M(x-1)),
        // with a = -c_prev, c = -c_next along the line, b = the diagonal, B = the fringes and the data.
        float q_prev = 0, m_prev = 0;
        for (int x = 0; x < length; ++x) {
            const std::ptrdiff_t o = x * along, o8 = x * along8, o16 = x * along16;
            float b, rhs, a = 0, c = 0;
            if (!act[o8]) {
                b = 1, rhs = 0;  // no estimate: decoupled, stays 0
            } else if (known[o] > 0 && !filtering) {
                b = 1, rhs = known[o];  // estimation mode: the known depth is fixed
            } else {
                const float cl = x > 0 ? coupling(reg[o16], 1, reg[o16 - along16], act[o8 - along8]) : 0.0f;
                const float cr = x + 1 < length ? coupling(reg[o16], 1, reg[o16 + along16], act[o8 + along8]) : 0.0f;
                const float cu = has_prev ? coupling(reg[o16], 1, reg[o16 - across16], act[o8 - across8]) : 0.0f;
                const float cd = has_next ? coupling(reg[o16], 1, reg[o16 + across16], act[o8 + across8]) : 0.0f;
                // Diagonal: the sum of the couplings (the seed's lambda = 1/phi = 4 inside a region).
                b = cl + cr + cu + cd;
                rhs = (cu > 0 ? u[o - across] : 0.0f) + (cd > 0 ? u[o + across] : 0.0f);
                if (filtering && known[o] > 0) b += w, rhs += w * known[o];
                a = -cl;
                c = -cr;
            }
            const float g = 1.0f / (b - a * q_prev);
            line_g_[x] = g;
            line_q_[x] = g * c;
            line_a_[x] = g * (rhs - a * m_prev);
            q_prev = line_q_[x];
            m_prev = line_a_[x];
        }
        // Backward: X(x) = M(x) - Q(x) X(x+1).
        float next = 0;
        for (int x = length - 1; x >= 0; --x) {
            float& ux = u[x * along];
            const float v = line_a_[x] - line_q_[x] * next;
            max_change = std::max(max_change, static_cast<double>(std::abs(v - ux)));
            ux = v;
            next = v;
        }
    }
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
    int it = 0;
    double change = 0, res = 0;
    for (it = 1; it <= cfg_.max_iterations; ++it) {
        sweep(l, it % 2 == 1, change);
        if (change <= cfg_.eps_tol_px) break;
        if (it % 2 == 0) {  // after each row + column pair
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
