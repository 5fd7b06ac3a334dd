// The entry points: the constructor (every buffer, from the arena), run (the levels set up and solved,
// coarse to fine) and the confidence after a run. The set-up is in diffusion_setup.cpp, the block visits
// and the solve of a level in diffusion_visits.cpp.
#include "algo/dense/diffusion.hpp"
#include "algo/dense/diffusion_internal.hpp"

#include <opencv2/core/hal/intrin.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace roomsense::algo {
using namespace diffusion_detail;

#if ROOMSENSE_SIMD128
namespace {

// All-ones lanes where the 4 pixels have an estimate: free, or fixed to a known value (data > 0).
inline cv::v_float32x4 estimated4(const std::uint8_t* links, const float* data) {
    return lanes_with(load_links4(links), kFree) | cv::v_reinterpret_as_f32(cv::v_load(data) > cv::v_setzero_f32());
}

}  // namespace
#endif

Diffusion::Diffusion(const DiffusionConfig& cfg, cv::Size size, Arena& arena) : pass_limit_(cfg.max_iterations), cfg_(cfg) {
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
        // Scratch: written on every run, the frame around each level included (clear_frame).
        l.known = arena.scratch_array<float>(n, "diffusion known");
        l.region = arena.scratch_array<std::uint16_t>(n, "diffusion regions");
        l.value = arena.scratch_array<float>(n, "diffusion values");
        l.links = arena.scratch_array<std::uint8_t>(n, "diffusion matrix");
        l.data = arena.scratch_array<float>(n, "diffusion matrix");
        l.g_row = arena.scratch_array<float>(n, "diffusion recurrences");
        l.g_col = arena.scratch_array<float>(n, "diffusion recurrences");
        l.inv_diag = arena.scratch_array<float>(n, "diffusion matrix");
        l.blocks_x = (w + T - 1) / T;
        l.blocks_y = (h + T - 1) / T;
        const auto level_blocks = static_cast<std::size_t>(l.blocks_x * l.blocks_y);
        l.dirty = arena.scratch_array<std::uint8_t>(level_blocks, "diffusion blocks");
        l.has_free = arena.scratch_array<std::uint8_t>(level_blocks, "diffusion blocks");
        level_count_ = k + 1;
        if (w < 2 * T || h < 2 * T) break;  // the coarsest level is at least one block
        w = (w + 1) / 2;
        h = (h + 1) / 2;
    }
    const auto pixels = static_cast<std::size_t>(size.width) * static_cast<std::size_t>(size.height);
    row_start_ = arena.scratch_array<float>(static_cast<std::size_t>(size.width), "diffusion components");
    support_d_ = arena.scratch_array<float>(static_cast<std::size_t>(size.width), "diffusion confidence rows");
    support_v_ = arena.scratch_array<float>(static_cast<std::size_t>(size.width), "diffusion confidence rows");
    row_runs_ = arena.scratch_array<std::int32_t>(static_cast<std::size_t>(size.height) + 1, "diffusion components");
    run_x0_ = arena.scratch_array<std::int32_t>(pixels, "diffusion components");
    run_x1_ = arena.scratch_array<std::int32_t>(pixels, "diffusion components");
    run_region_ = arena.scratch_array<std::uint16_t>(pixels, "diffusion components");
    run_parent_ = arena.scratch_array<std::int32_t>(pixels, "diffusion components");
    run_known_ = arena.scratch_array<float>(pixels, "diffusion components");
    run_sum_ = arena.scratch_array<float>(pixels, "diffusion components");
    const auto blocks = static_cast<std::size_t>(levels_[0].blocks_x * levels_[0].blocks_y);
    stale_ = arena.scratch_array<std::uint8_t>(blocks, "diffusion blocks");
    visits_ = arena.scratch_array<std::uint8_t>(blocks, "diffusion blocks");
    block_residual_ = arena.scratch_array<float>(blocks, "diffusion blocks");
    const auto block_pixels = static_cast<std::size_t>(T * T);
    block_before_ = arena.scratch_array<float>(block_pixels, "diffusion block");
    block_a_ = arena.scratch_array<float>(block_pixels, "diffusion block");
    block_b_ = arena.scratch_array<float>(block_pixels, "diffusion block");
    block_c_ = arena.scratch_array<float>(block_pixels, "diffusion block");
    zero_line_ = arena.array<float>(static_cast<std::size_t>(T), "diffusion block");
    std::fill(zero_line_, zero_line_ + T, 0.0f);
}

void Diffusion::clear_frame(Level& l) {
    // The frame around a level is empty: no region, no couplings, value 0 (pivots and diagonal 1).
    const int stride = l.stride, rows = l.height + 2;
    auto clear = [&](int p) {
        l.known[p] = 0.0f, l.region[p] = 0, l.value[p] = 0.0f, l.links[p] = 0, l.data[p] = 0.0f;
        l.g_row[p] = 1.0f, l.g_col[p] = 1.0f, l.inv_diag[p] = 1.0f;
    };
    for (int x = 0; x < stride; ++x) clear(x), clear((rows - 1) * stride + x);
    for (int y = 1; y < rows - 1; ++y) clear(y * stride), clear(y * stride + stride - 1);
}

DiffusionStats Diffusion::run(const cv::Mat& sparse, const cv::Mat& regions, cv::Mat& dense, cv::Mat* confidence,
                              int max_iterations) {
    pass_limit_ = max_iterations > 0 ? std::min(max_iterations, cfg_.max_iterations) : cfg_.max_iterations;
    Level& top = levels_[0];
    const cv::Size size(top.width, top.height);
    if (sparse.size() != size || sparse.type() != CV_32FC1 || regions.size() != size || regions.type() != CV_16UC1 ||
        dense.size() != size || dense.type() != CV_32FC1 ||
        (confidence != nullptr && (confidence->size() != size || confidence->type() != CV_8UC1)))
        throw std::invalid_argument(
            "diffusion: expected CV_32FC1 sparse and dense, CV_16UC1 regions, CV_8UC1 confidence, of the configured "
            "size");
    DiffusionStats stats;
    // Samples under the search floor are unknown (so every estimate, a mean of samples, is at or above it).
    const float floor_px = std::max(static_cast<float>(cfg_.min_disparity_px), std::numeric_limits<float>::min());
    for (int k = 0; k < level_count_; ++k) clear_frame(levels_[k]);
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
#if ROOMSENSE_SIMD128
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
#if ROOMSENSE_SIMD128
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
    // Each pass takes, per pixel, the first of the nearest among: itself, the pixel before it on its row,
    // then the three of the row before (above, then the diagonals). The three depend only on the row
    // before, finished: they are taken for the whole row first (a loop without a carried dependency),
    // and only the pixel before is walked along the row.
    Level& l = levels_[0];
    const int W = l.width, H = l.height, S = l.stride;
    const std::uint16_t* region = l.region;
    const float* known = l.known;
    float* dist = l.g_row;
    float* nearest = l.g_col;  // the value of that sample
    float* row_d = support_d_;  // per pixel of the row: the nearest of the row before's three, and its value
    float* row_v = support_v_;
    constexpr float kFar = 1e30f, kDiagonal = 1.41421356f;
    auto estimated = [&](int p) { return (l.links[p] & kFree) || l.data[p] > 0; };
    // The nearest of the three neighbours on the row `side` away (-S: above, +S: below) of row y's
    // pixels, each in the region and, for a diagonal, reached through a 4-neighbour in it; kFar if none.
    // `first_diagonal` is the one on the side the row is walked from (it needs that side's neighbour).
    auto take_row = [&](int y, int side, int toward) {
        const int row = l.at(0, y);
        int x = 0;
#if ROOMSENSE_SIMD128
        // Four pixels at a time, the same comparisons in the same order (the first of equals wins).
        const cv::v_float32x4 far4 = cv::v_setall_f32(kFar), zero4 = cv::v_setzero_f32();
        const cv::v_float32x4 one4 = cv::v_setall_f32(1.0f), diagonal4 = cv::v_setall_f32(kDiagonal);
        auto same = [&](const std::uint16_t* at, const cv::v_uint32x4& r) {
            return cv::v_reinterpret_as_f32(cv::v_load_expand(at) == r);
        };
        for (; x + 4 <= W; x += 4) {
            const int p = row + x, q = p + side;
            const cv::v_uint32x4 r = cv::v_load_expand(region + p);
            const cv::v_float32x4 from = same(region + p - toward, r), straight = same(region + q, r),
                                  to = same(region + p + toward, r);
            const cv::v_float32x4 ds = cv::v_load(dist + q) + one4, dd1 = cv::v_load(dist + q - toward) + diagonal4,
                                  dd2 = cv::v_load(dist + q + toward) + diagonal4;
            cv::v_float32x4 d = far4, v = zero4;
            cv::v_float32x4 m = straight & (ds < d);
            d = cv::v_select(m, ds, d), v = cv::v_select(m, cv::v_load(nearest + q), v);
            m = same(region + q - toward, r) & (from | straight) & (dd1 < d);
            d = cv::v_select(m, dd1, d), v = cv::v_select(m, cv::v_load(nearest + q - toward), v);
            m = same(region + q + toward, r) & (to | straight) & (dd2 < d);
            d = cv::v_select(m, dd2, d), v = cv::v_select(m, cv::v_load(nearest + q + toward), v);
            cv::v_store(row_d + x, d);
            cv::v_store(row_v + x, v);
        }
#endif
        for (; x < W; ++x) {
            const int p = row + x, q = p + side;
            const std::uint16_t r = region[p];
            const bool from = region[p - toward] == r, straight = region[q] == r, to = region[p + toward] == r;
            float d = kFar, v = 0.0f;
            const float ds = dist[q] + 1.0f, dd1 = dist[q - toward] + kDiagonal, dd2 = dist[q + toward] + kDiagonal;
            if (straight && ds < d) d = ds, v = nearest[q];
            if (region[q - toward] == r && (from || straight) && dd1 < d) d = dd1, v = nearest[q - toward];
            if (region[q + toward] == r && (to || straight) && dd2 < d) d = dd2, v = nearest[q + toward];
            row_d[x] = d, row_v[x] = v;
        }
    };
    for (int y = 0; y < H; ++y) {
        take_row(y, -S, 1);
        const int row = l.at(0, y);
        for (int x = 0; x < W; ++x) {
            const int p = row + x;
            const std::uint16_t r = region[p];
            float d = estimated(p) && known[p] > 0 ? 0.0f : kFar, v = known[p];
            if (r != 0 && d > 0) {
                if (region[p - 1] == r && dist[p - 1] + 1.0f < d) d = dist[p - 1] + 1.0f, v = nearest[p - 1];
                if (row_d[x] < d) d = row_d[x], v = row_v[x];
            }
            dist[p] = d;
            nearest[p] = v;
        }
    }
    const float radius = static_cast<float>(cfg_.support_radius_px);
    const float max_change = static_cast<float>(cfg_.support_change_px);
    int supported = 0;
    for (int y = H - 1; y >= 0; --y) {
        take_row(y, S, -1);
        auto* out = confidence.ptr<std::uint8_t>(y);
        const int row = l.at(0, y);
        for (int x = W - 1; x >= 0; --x) {
            const int p = row + x;
            const std::uint16_t r = region[p];
            float d = dist[p], v = nearest[p];
            if (r != 0 && d > 0) {
                if (region[p + 1] == r && dist[p + 1] + 1.0f < d) d = dist[p + 1] + 1.0f, v = nearest[p + 1];
                if (row_d[x] < d) d = row_d[x], v = row_v[x];
                dist[p] = d;
                nearest[p] = v;
            }
            std::uint8_t c = 0;
            const float change = std::abs(l.value[p] - v);
            if (!estimated(p)) c = 0;
            else if (d == 0)
                c = 255;
            else if (d <= radius && change <= max_change)
                c = static_cast<std::uint8_t>(1.0f + 253.0f * (1.0f - d / radius) * (1.0f - change / max_change) +
                                              0.5f);
            out[x] = c;
            supported += c > 0;
        }
    }
    return supported;
}

}  // namespace roomsense::algo
