#include "algo/depth/block_matcher.hpp"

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
    pre_left_ = arena.mat(size, CV_8UC1, "block matcher prefiltered left");
    pre_right_ = arena.mat(size, CV_8UC1, "block matcher prefiltered right");
    const auto cells = static_cast<std::size_t>(cfg.num_disparities) * static_cast<std::size_t>(size.width);
    column_sum_ = arena.array<std::int16_t>(cells, "block matcher column sums");
    cost_ = arena.array<std::int16_t>(cells, "block matcher costs");
    texture_column_ = arena.array<std::int32_t>(static_cast<std::size_t>(size.width), "block matcher texture");
    reversed_row_ = arena.array<std::uint8_t>(2 * static_cast<std::size_t>(size.width), "block matcher mirrored rows");
    right_cost_ = arena.array<std::int16_t>(static_cast<std::size_t>(size.width), "block matcher right costs");
    right_best_ = arena.array<std::int16_t>(static_cast<std::size_t>(size.width), "block matcher right winners");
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
    const int D = cfg_.num_disparities, r = cfg_.block_size / 2, W = size_.width, H = size_.height;
    const int cap = cfg_.prefilter_cap;
    const auto outside = static_cast<std::int16_t>(2 * cap);  // a right pixel left of the image: worst difference
    const float texture_scale = 16.0f / static_cast<float>(cfg_.block_size * cfg_.block_size);  // mean, x16
    for (int y = 0; y < H; ++y) {  // (cv::Mat::setTo takes heap memory)
        std::fill(disparity.ptr<std::int16_t>(y), disparity.ptr<std::int16_t>(y) + W, std::int16_t{0});
        std::fill(right_disparity.ptr<std::int16_t>(y), right_disparity.ptr<std::int16_t>(y) + W, std::int16_t{0});
        std::fill(texture.ptr<std::uint16_t>(y), texture.ptr<std::uint16_t>(y) + W, std::uint16_t{0});
    }

    // Column sums move down one row at a time: row `add` comes in, row `drop` goes out (-1: none).
    // The right rows are read mirrored (rev[W - 1 - x + d] = b[x - d]) so the loop over disparities
    // walks memory forwards (this loop is most of the matcher's time).
    std::uint8_t* rev_add = reversed_row_;
    std::uint8_t* rev_drop = reversed_row_ + W;
    auto move_rows = [&](int add, int drop) {
        const std::uint8_t* a1 = pre_left_.ptr<std::uint8_t>(add);
        const std::uint8_t* b1 = pre_right_.ptr<std::uint8_t>(add);
        for (int x = 0; x < W; ++x) rev_add[W - 1 - x] = b1[x];
        for (int x = 0; x < W; ++x) texture_column_[x] += std::abs(a1[x] - cap);
        const std::uint8_t* a0 = drop >= 0 ? pre_left_.ptr<std::uint8_t>(drop) : nullptr;
        if (a0 != nullptr) {
            const std::uint8_t* b0 = pre_right_.ptr<std::uint8_t>(drop);
            for (int x = 0; x < W; ++x) rev_drop[W - 1 - x] = b0[x];
            for (int x = 0; x < W; ++x) texture_column_[x] -= std::abs(a0[x] - cap);
        }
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
    std::fill(column_sum_, column_sum_ + static_cast<std::ptrdiff_t>(D) * W, std::int16_t{0});
    std::fill(texture_column_, texture_column_ + W, 0);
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
            // The winner's cost: a vectorisable minimum.
            std::int16_t best = INT16_MAX;
            for (int d = 0; d < D; ++d) best = std::min(best, c[d]);
            // Uniqueness (StereoBM's rule): every disparity beyond the winner's neighbours must cost at
            // least (100 + ratio) % of the winner. Count the disparities under that bar (vectorisable);
            // more than three cannot all be the winner and its two neighbours.
            const int bar = (static_cast<int>(best) * (100 + cfg_.uniqueness_ratio) + 99) / 100;
            int under = 0;
            for (int d = 0; d < D; ++d) under += c[d] < bar;
            if (under > 3) continue;
            int best_d = 0;
            while (c[best_d] != best) ++best_d;
            int near = 0;
            for (int d = std::max(best_d - 1, 0); d <= std::min(best_d + 1, D - 1); ++d) near += c[d] < bar;
            if (near != under || best_d == 0) continue;
            float sub = static_cast<float>(best_d);
            if (best_d < D - 1) {
                // Parabola through the winner and its neighbours.
                const float p = c[best_d - 1], n = c[best_d + 1];
                const float denom = p + n - 2.0f * best;
                if (denom > 0) sub += (p - n) / (2.0f * denom);
            }
            out[x] = static_cast<std::int16_t>(std::max(sub, 0.0f) * 16.0f + 0.5f);
        }
    }
}

}  // namespace roomsense::algo
