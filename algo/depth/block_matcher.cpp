#include "algo/depth/block_matcher.hpp"

#include <opencv2/core/hal/intrin.hpp>

#include <algorithm>
#include <climits>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <stdexcept>

namespace roomsense::algo {

BlockMatcher::BlockMatcher(const BlockMatcherConfig& cfg, cv::Size size, Arena& arena) : cfg_(cfg), size_(size) {
    if (cfg.num_disparities <= 0 || cfg.num_disparities % 16 != 0)
        throw std::invalid_argument("stereo.num_disparities must be a positive multiple of 16");
    if (cfg.block_size < 3 || cfg.block_size > 21 || cfg.block_size % 2 == 0)
        throw std::invalid_argument("stereo.block_size must be odd, 3..21, got " + std::to_string(cfg.block_size));
    if (cfg.num_disparities + cfg.block_size >= size.width)
        throw std::invalid_argument("stereo.num_disparities is too large for images " + std::to_string(size.width) +
                                    " px wide");
    pre_left_ = arena.scratch_mat(size, CV_8UC1, "block matcher prefiltered left");
    pre_right_ = arena.scratch_mat(size, CV_8UC1, "block matcher prefiltered right");
    const auto D = static_cast<std::size_t>(cfg.num_disparities), W = static_cast<std::size_t>(size.width);
    column_sum_ = arena.scratch_array<std::int16_t>(D * W, "block matcher column sums");
    if (!cfg.vectorised || !CV_SIMD128) cost_ = arena.scratch_array<std::int16_t>(D * W, "block matcher costs");
    row_cost_ = arena.scratch_array<std::int16_t>(D, "block matcher window costs");
    texture_column_ = arena.scratch_array<std::int32_t>(W, "block matcher texture");
    // Two mirrored rows, each followed by D cells that the loops over disparities may read past the
    // image's left edge (their costs are never used; a fixed value keeps the run deterministic).
    reversed_row_ = arena.array<std::uint8_t>(2 * (W + D), "block matcher mirrored rows");
    std::fill(reversed_row_, reversed_row_ + 2 * (W + D), static_cast<std::uint8_t>(cfg.prefilter_cap));
    right_cost_ = arena.scratch_array<std::int16_t>(W, "block matcher right costs");
    right_best_ = arena.scratch_array<std::int16_t>(W, "block matcher right winners");
}

void BlockMatcher::prefilter(const cv::Mat& in, cv::Mat& out) const {
    // StereoBM's XSOBEL prefilter: the 3x3 horizontal Sobel response, clipped to +-cap, offset by cap.
    // Matching gradients instead of intensities makes the cost blind to brightness offsets between views.
    const int cap = cfg_.prefilter_cap, W = in.cols, H = in.rows;
    for (int y = 0; y < H; ++y) {
        const std::uint8_t* r0 = in.ptr<std::uint8_t>(std::max(y - 1, 0));
        const std::uint8_t* r1 = in.ptr<std::uint8_t>(y);
        const std::uint8_t* r2 = in.ptr<std::uint8_t>(std::min(y + 1, H - 1));
        std::uint8_t* o = out.ptr<std::uint8_t>(y);
        o[0] = o[W - 1] = static_cast<std::uint8_t>(cap);
        for (int x = 1; x < W - 1; ++x) {
            const int gx = (r0[x + 1] - r0[x - 1]) + 2 * (r1[x + 1] - r1[x - 1]) + (r2[x + 1] - r2[x - 1]);
            o[x] = static_cast<std::uint8_t>(std::clamp(gx, -cap, cap) + cap);
        }
    }
}

void BlockMatcher::compute(const cv::Mat& left, const cv::Mat& right, cv::Mat& disparity, cv::Mat& right_disparity,
                           cv::Mat& texture) {
    prefilter(left, pre_left_);
    prefilter(right, pre_right_);
    clear_outputs(disparity, right_disparity, texture);
#if CV_SIMD128
    if (cfg_.vectorised) {
        compute_vectorised(disparity, right_disparity, texture);
        return;
    }
#endif
    compute_scalar(disparity, right_disparity, texture);
}

// The winner at one pixel from its costs `c` over all disparities (StereoBM's rules), its search for
// the winner's disparity starting at `from`; -1: no match. Uniqueness: every disparity beyond the
// winner's neighbours must cost at least (100 + ratio) % of the winner; `under` (at most three) of them
// are under that bar, and all must be the winner or its two neighbours.
int BlockMatcher::winner_x16(const std::int16_t* c, int from, int best, int under, int bar) const {
    const int D = cfg_.num_disparities;
    int best_d = from;
    while (c[best_d] != best) ++best_d;
    int near = 0;
    for (int d = std::max(best_d - 1, 0); d <= std::min(best_d + 1, D - 1); ++d) near += c[d] < bar;
    if (near != under || best_d == 0) return -1;
    float sub = static_cast<float>(best_d);
    if (best_d < D - 1) {
        // Parabola through the winner and its neighbours.
        const float p = c[best_d - 1], n = c[best_d + 1];
        const float denom = p + n - 2.0f * static_cast<float>(best);
        if (denom > 0) sub += (p - n) / (2.0f * denom);
    }
    return static_cast<int>(std::max(sub, 0.0f) * 16.0f + 0.5f);
}

void BlockMatcher::clear_outputs(cv::Mat& disparity, cv::Mat& right_disparity, cv::Mat& texture) const {
    const int W = size_.width;
    for (int y = 0; y < size_.height; ++y) {  // (cv::Mat::setTo takes heap memory)
        std::fill(disparity.ptr<std::int16_t>(y), disparity.ptr<std::int16_t>(y) + W, std::int16_t{0});
        std::fill(right_disparity.ptr<std::int16_t>(y), right_disparity.ptr<std::int16_t>(y) + W, std::int16_t{0});
        std::fill(texture.ptr<std::uint16_t>(y), texture.ptr<std::uint16_t>(y) + W, std::uint16_t{0});
    }
    std::fill(texture_column_, texture_column_ + W, 0);
    std::fill(column_sum_, column_sum_ + static_cast<std::ptrdiff_t>(cfg_.num_disparities) * W, std::int16_t{0});
}

// The rows `add` (and `drop`, -1: none) of both views mirrored into the row buffers and the texture
// column sums moved. The right rows are read mirrored (rev[W - 1 - x + d] = b[x - d]) so that the loops
// over disparities walk memory forwards.
void BlockMatcher::mirror_rows(int add, int drop) {
    const int W = size_.width, D = cfg_.num_disparities, cap = cfg_.prefilter_cap;
    std::uint8_t* rev_add = reversed_row_;
    std::uint8_t* rev_drop = reversed_row_ + W + D;
    const std::uint8_t* a1 = pre_left_.ptr<std::uint8_t>(add);
    const std::uint8_t* b1 = pre_right_.ptr<std::uint8_t>(add);
    for (int x = 0; x < W; ++x) rev_add[W - 1 - x] = b1[x];
    for (int x = 0; x < W; ++x) texture_column_[x] += std::abs(a1[x] - cap);
    if (drop < 0) return;
    const std::uint8_t* a0 = pre_left_.ptr<std::uint8_t>(drop);
    const std::uint8_t* b0 = pre_right_.ptr<std::uint8_t>(drop);
    for (int x = 0; x < W; ++x) rev_drop[W - 1 - x] = b0[x];
    for (int x = 0; x < W; ++x) texture_column_[x] -= std::abs(a0[x] - cap);
}

// The reference: every loop plain C++, the costs of a row kept for all x.
void BlockMatcher::compute_scalar(cv::Mat& disparity, cv::Mat& right_disparity, cv::Mat& texture) {
    const int D = cfg_.num_disparities, r = cfg_.block_size / 2, W = size_.width, H = size_.height;
    const int cap = cfg_.prefilter_cap;
    const auto outside = static_cast<std::int16_t>(2 * cap);  // a right pixel left of the image: worst difference
    const float texture_scale = 16.0f / static_cast<float>(cfg_.block_size * cfg_.block_size);  // mean, x16
    const std::uint8_t* rev_add = reversed_row_;
    const std::uint8_t* rev_drop = reversed_row_ + W + D;
    // Column sums move down one row at a time: row `add` comes in, row `drop` goes out (-1: none).
    auto move_rows = [&](int add, int drop) {
        mirror_rows(add, drop);
        const std::uint8_t* a1 = pre_left_.ptr<std::uint8_t>(add);
        const std::uint8_t* a0 = drop >= 0 ? pre_left_.ptr<std::uint8_t>(drop) : nullptr;
        for (int x = 0; x < W; ++x) {
            std::int16_t* col = column_sum_ + static_cast<std::ptrdiff_t>(x) * D;
            const std::uint8_t* r1 = rev_add + (W - 1 - x);
            const int l1 = a1[x];
            const int inside = std::min(D, x + 1);  // disparities whose right pixel is in the image
            if (a0 != nullptr) {
                // The out-of-image constant of the two rows cancels beyond `inside`.
                const std::uint8_t* r0 = rev_drop + (W - 1 - x);
                const int l0 = a0[x];
                for (int d = 0; d < inside; ++d)
                    col[d] = static_cast<std::int16_t>(col[d] + std::abs(l1 - r1[d]) - std::abs(l0 - r0[d]));
            } else {
                for (int d = 0; d < inside; ++d) col[d] = static_cast<std::int16_t>(col[d] + std::abs(l1 - r1[d]));
                for (int d = inside; d < D; ++d) col[d] = static_cast<std::int16_t>(col[d] + outside);
            }
        }
    };
    for (int y = 0; y < std::min(2 * r + 1, H); ++y) move_rows(y, -1);

    for (int y = r; y < H - r; ++y) {
        if (y > r) move_rows(y + r, y - r - 1);  // the out-of-image constant cancels between the two rows
        // Window sums along the row: cost(x) = cost(x - 1) + col(x + r) - col(x - r - 1), all disparities at once.
        {
            std::int16_t* first = cost_ + static_cast<std::ptrdiff_t>(r) * D;
            std::fill(first, first + D, std::int16_t{0});
            for (int x = 0; x < 2 * r + 1; ++x) {
                const std::int16_t* col = column_sum_ + static_cast<std::ptrdiff_t>(x) * D;
                for (int d = 0; d < D; ++d) first[d] = static_cast<std::int16_t>(first[d] + col[d]);
            }
            for (int x = r + 1; x < W - r; ++x) {
                std::int16_t* c = cost_ + static_cast<std::ptrdiff_t>(x) * D;
                const std::int16_t* prev = c - D;
                const std::int16_t* in = column_sum_ + static_cast<std::ptrdiff_t>(x + r) * D;
                const std::int16_t* out = column_sum_ + static_cast<std::ptrdiff_t>(x - r - 1) * D;
                for (int d = 0; d < D; ++d) c[d] = static_cast<std::int16_t>(prev[d] + in[d] - out[d]);
            }
        }
        // The right view's winners from the same costs: right pixel xr meets left pixel x = xr + d. Kept
        // mirrored (k = W - 1 - xr) so that for one x the loop over d walks both arrays forwards.
        std::fill(right_cost_, right_cost_ + W, std::int16_t{INT16_MAX});
        std::fill(right_best_, right_best_ + W, std::int16_t{-1});
        for (int x = r; x < W - r; ++x) {
            const std::int16_t* c = cost_ + static_cast<std::ptrdiff_t>(x) * D;
            std::int16_t* rc = right_cost_ + (W - 1 - x);
            std::int16_t* rb = right_best_ + (W - 1 - x);
            const int dmax = std::min(D, x - r + 1);  // xr = x - d stays inside the window range
            for (int d = 0; d < dmax; ++d) {
                const bool better = c[d] < rc[d];
                rc[d] = better ? c[d] : rc[d];
                rb[d] = better ? static_cast<std::int16_t>(d) : rb[d];
            }
        }
        auto* rout = right_disparity.ptr<std::int16_t>(y);
        for (int xr = r; xr < W - r; ++xr) {
            const int d = right_best_[W - 1 - xr];
            if (d > 0) rout[xr] = static_cast<std::int16_t>(d * 16);
        }

        auto* out = disparity.ptr<std::int16_t>(y);
        auto* tex_out = texture.ptr<std::uint16_t>(y);
        std::int32_t tex = 0;
        for (int x = 0; x < 2 * r + 1; ++x) tex += texture_column_[x];
        for (int x = r; x < W - r; ++x) {
            if (x > r) tex += texture_column_[x + r] - texture_column_[x - r - 1];
            tex_out[x] = static_cast<std::uint16_t>(std::min(65535.0f, static_cast<float>(tex) * texture_scale));
            // Only where the whole search range lies inside the right image (as StereoBM does).
            if (x < D - 1 + r || tex < cfg_.texture_threshold) continue;
            const std::int16_t* c = cost_ + static_cast<std::ptrdiff_t>(x) * D;
            std::int16_t best = INT16_MAX;
            for (int d = 0; d < D; ++d) best = std::min(best, c[d]);
            const int bar = (static_cast<int>(best) * (100 + cfg_.uniqueness_ratio) + 99) / 100;
            int under = 0;
            for (int d = 0; d < D; ++d) under += c[d] < bar;
            if (under > 3) continue;
            const int w = winner_x16(c, 0, best, under, bar);
            if (w >= 0) out[x] = static_cast<std::int16_t>(w);
        }
    }
}

#if CV_SIMD128
// The same results as compute_scalar, in 16-bit lanes. Costs of disparities whose right pixel lies left
// of the image are never used (a left winner needs the whole range inside, a right winner only looks
// at the ones inside), so every row is updated over all disparities in wrapping arithmetic, in which the
// unused cells cancel like the used ones and the used ones stay exact (they fit in 15 bits).
void BlockMatcher::compute_vectorised(cv::Mat& disparity, cv::Mat& right_disparity, cv::Mat& texture) {
    using cv::v_int16x8;
    using cv::v_uint16x8;
    using cv::v_uint8x16;
    const int D = cfg_.num_disparities, r = cfg_.block_size / 2, W = size_.width, H = size_.height;
    const float texture_scale = 16.0f / static_cast<float>(cfg_.block_size * cfg_.block_size);  // mean, x16
    const std::uint8_t* rev_add = reversed_row_;
    const std::uint8_t* rev_drop = reversed_row_ + W + D;

    auto move_rows = [&](int add, int drop) {
        mirror_rows(add, drop);
        const std::uint8_t* a1 = pre_left_.ptr<std::uint8_t>(add);
        const std::uint8_t* a0 = drop >= 0 ? pre_left_.ptr<std::uint8_t>(drop) : nullptr;
        for (int x = 0; x < W; ++x) {
            auto* col = reinterpret_cast<std::uint16_t*>(column_sum_ + static_cast<std::ptrdiff_t>(x) * D);
            const std::uint8_t* r1 = rev_add + (W - 1 - x);
            const v_uint8x16 l1 = cv::v_setall_u8(a1[x]);
            if (a0 != nullptr) {
                const std::uint8_t* r0 = rev_drop + (W - 1 - x);
                const v_uint8x16 l0 = cv::v_setall_u8(a0[x]);
                for (int d = 0; d < D; d += 16) {
                    v_uint16x8 in_lo, in_hi, out_lo, out_hi;
                    cv::v_expand(cv::v_absdiff(l1, cv::v_load(r1 + d)), in_lo, in_hi);
                    cv::v_expand(cv::v_absdiff(l0, cv::v_load(r0 + d)), out_lo, out_hi);
                    cv::v_store(col + d, cv::v_sub_wrap(cv::v_add_wrap(cv::v_load(col + d), in_lo), out_lo));
                    cv::v_store(col + d + 8, cv::v_sub_wrap(cv::v_add_wrap(cv::v_load(col + d + 8), in_hi), out_hi));
                }
            } else {
                for (int d = 0; d < D; d += 16) {
                    v_uint16x8 in_lo, in_hi;
                    cv::v_expand(cv::v_absdiff(l1, cv::v_load(r1 + d)), in_lo, in_hi);
                    cv::v_store(col + d, cv::v_add_wrap(cv::v_load(col + d), in_lo));
                    cv::v_store(col + d + 8, cv::v_add_wrap(cv::v_load(col + d + 8), in_hi));
                }
            }
        }
    };
    for (int y = 0; y < std::min(2 * r + 1, H); ++y) move_rows(y, -1);

    const int first_left = D - 1 + r;  // the first x whose whole search range lies inside the right image
    auto* c = reinterpret_cast<std::uint16_t*>(row_cost_);
    for (int y = r; y < H - r; ++y) {
        if (y > r) move_rows(y + r, y - r - 1);
        std::fill(right_cost_, right_cost_ + W, std::int16_t{INT16_MAX});
        std::fill(right_best_, right_best_ + W, std::int16_t{-1});
        // The window at x = r, then slid along the row: cost(x) = cost(x - 1) + col(x + r) - col(x - r - 1).
        std::fill(c, c + D, std::uint16_t{0});
        for (int x = 0; x < 2 * r + 1; ++x) {
            const auto* col = reinterpret_cast<const std::uint16_t*>(column_sum_ + static_cast<std::ptrdiff_t>(x) * D);
            for (int d = 0; d < D; d += 8) cv::v_store(c + d, cv::v_add_wrap(cv::v_load(c + d), cv::v_load(col + d)));
        }
        auto* out = disparity.ptr<std::int16_t>(y);
        auto* tex_out = texture.ptr<std::uint16_t>(y);
        std::int32_t tex = 0;
        for (int x = 0; x < 2 * r + 1; ++x) tex += texture_column_[x];
        const auto* cs = reinterpret_cast<const std::int16_t*>(c);
        for (int x = r; x < W - r; ++x) {
            const auto* in = reinterpret_cast<const std::uint16_t*>(column_sum_ + static_cast<std::ptrdiff_t>(x + r) * D);
            const auto* gone =
                reinterpret_cast<const std::uint16_t*>(column_sum_ + static_cast<std::ptrdiff_t>(x - r - 1) * D);
            if (x > r) tex += texture_column_[x + r] - texture_column_[x - r - 1];
            tex_out[x] = static_cast<std::uint16_t>(std::min(65535.0f, static_cast<float>(tex) * texture_scale));
            // The right view's winners: right pixel xr = x - d, kept mirrored (k = W - 1 - xr).
            std::int16_t* rc = right_cost_ + (W - 1 - x);
            std::int16_t* rb = right_best_ + (W - 1 - x);
            if (x < first_left) {
                if (x > r)
                    for (int d = 0; d < D; d += 8)
                        cv::v_store(c + d, cv::v_sub_wrap(cv::v_add_wrap(cv::v_load(c + d), cv::v_load(in + d)),
                                                          cv::v_load(gone + d)));
                const int dmax = x - r + 1;  // xr = x - d stays inside the window range
                for (int d = 0; d < dmax; ++d) {
                    const bool better = cs[d] < rc[d];
                    rc[d] = better ? cs[d] : rc[d];
                    rb[d] = better ? static_cast<std::int16_t>(d) : rb[d];
                }
                continue;
            }
            // One pass over the disparities: the window slid, the right winners and the left minimum.
            v_int16x8 lane = cv::v_int16x8(0, 1, 2, 3, 4, 5, 6, 7);
            const v_int16x8 eight = cv::v_setall_s16(8);
            v_int16x8 best = cv::v_setall_s16(INT16_MAX);
            for (int d = 0; d < D; d += 8, lane += eight) {
                const cv::v_uint16x8 slid =
                    cv::v_sub_wrap(cv::v_add_wrap(cv::v_load(c + d), cv::v_load(in + d)), cv::v_load(gone + d));
                cv::v_store(c + d, slid);
                const v_int16x8 cost = cv::v_reinterpret_as_s16(slid), held = cv::v_load(rc + d);
                const v_int16x8 better = cost < held;
                cv::v_store(rc + d, cv::v_select(better, cost, held));
                cv::v_store(rb + d, cv::v_select(better, lane, cv::v_load(rb + d)));
                best = cv::v_min(best, cost);
            }
            if (tex < cfg_.texture_threshold) continue;
            const int best_cost = cv::v_reduce_min(best);
            // Clamped to 16 bits: every used cost is below it either way (they fit in 15 bits).
            const int bar = std::min((best_cost * (100 + cfg_.uniqueness_ratio) + 99) / 100, INT16_MAX);
            const v_int16x8 bar_v = cv::v_setall_s16(static_cast<std::int16_t>(bar));
            v_int16x8 under_v = cv::v_setzero_s16();
            for (int d = 0; d < D; d += 8) under_v -= cv::v_reinterpret_as_s16(cv::v_load(cs + d) < bar_v);
            const int under = cv::v_reduce_sum(under_v);
            if (under > 3) continue;
            // The first disparity at the winner's cost, eight at a time.
            const v_int16x8 best_v = cv::v_setall_s16(static_cast<std::int16_t>(best_cost));
            int first = 0;
            while (!cv::v_check_any(cv::v_load(cs + first) == best_v)) first += 8;
            const int w = winner_x16(cs, first, best_cost, under, bar);
            if (w >= 0) out[x] = static_cast<std::int16_t>(w);
        }
        auto* rout = right_disparity.ptr<std::int16_t>(y);
        for (int xr = r; xr < W - r; ++xr) {
            const int d = right_best_[W - 1 - xr];
            if (d > 0) rout[xr] = static_cast<std::int16_t>(d * 16);
        }
    }
}
#endif

}  // namespace roomsense::algo
