#include "algo/depth/stereo_matcher.hpp"

#include <opencv2/core/hal/intrin.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <stdexcept>

namespace roomsense::algo {

void disparity_to_depth_mm(const cv::Mat& disparity, double fx, double baseline_m, cv::Mat& depth_mm,
                           double offset_px) {
    const double k = fx * baseline_m * 1000.0 * kDisparityScale;  // mm * (x16 disparity)
    const double offset = offset_px * kDisparityScale;
    for (int y = 0; y < disparity.rows; ++y) {
        const auto* d = disparity.ptr<std::int16_t>(y);
        auto* z = depth_mm.ptr<std::uint16_t>(y);
        for (int x = 0; x < disparity.cols; ++x) {
            const double mm = d[x] > 0 ? k / (d[x] + offset) : 0.0;
            z[x] = mm > 0 && mm <= 65535.0 ? static_cast<std::uint16_t>(mm + 0.5) : std::uint16_t{0};
        }
    }
}

void disparity_px_to_depth_mm(const cv::Mat& disparity_px, double fx, double baseline_m, cv::Mat& depth_mm,
                              double offset_px) {
    const double k = fx * baseline_m * 1000.0;  // mm * px
    for (int y = 0; y < disparity_px.rows; ++y) {
        const auto* d = disparity_px.ptr<float>(y);
        auto* z = depth_mm.ptr<std::uint16_t>(y);
        for (int x = 0; x < disparity_px.cols; ++x) {
            const double mm = d[x] > 0 ? k / (d[x] + offset_px) : 0.0;
            z[x] = mm > 0 && mm <= 65535.0 ? static_cast<std::uint16_t>(mm + 0.5) : std::uint16_t{0};
        }
    }
}

StereoMatcher::StereoMatcher(const StereoMatcherConfig& cfg, cv::Size size, Arena& arena) : cfg_(cfg) {
    check_keys(cfg, "stereo");
    if (cfg.algorithm == "sgbm") {
        // OpenCV's stereo_match sample settings: P1 = 8 cn w^2, P2 = 32 cn w^2 on grey images.
        const int w2 = cfg.block_size * cfg.block_size;
        sgbm_ = cv::StereoSGBM::create(cfg.min_disparity, cfg.num_disparities, cfg.block_size, 8 * w2, 32 * w2, 1, 63,
                                       cfg.uniqueness_ratio, cfg.speckle_window, cfg.speckle_range * kDisparityScale,
                                       cv::StereoSGBM::MODE_SGBM_3WAY);
    } else if (cfg.algorithm == "bm") {
        if (cfg.min_disparity != 0) throw std::invalid_argument("stereo: the block matcher searches from disparity 0");
        BlockMatcherConfig b;
        b.num_disparities = cfg.num_disparities;
        b.block_size = cfg.block_size;
        b.texture_threshold = cfg.texture_threshold;
        b.uniqueness_ratio = cfg.uniqueness_ratio;
        block_matcher_ = std::make_unique<BlockMatcher>(b, size, arena);
    } else {
        throw std::invalid_argument("stereo.algorithm must be bm or sgbm, got '" + cfg.algorithm + "'");
    }
    raw_left_ = arena.scratch_mat(size, CV_16SC1, "stereo raw disparity");
    raw_right_ = arena.scratch_mat(size, CV_16SC1, "stereo right disparity");
    texture_ = arena.scratch_mat(size, CV_16UC1, "stereo texture");
    // cv::filterSpeckles sizes its buffer as pixels * (sizeof(Point2s) + sizeof(int) + 1) bytes.
    speckle_buffer_ = arena.scratch_mat(cv::Size(size.area() * 9, 1), CV_8UC1, "stereo speckle buffer");
    guard_ = arena.scratch_mat(size, CV_8UC1, "stereo discontinuity guard");
    // Texture in grey levels per pixel: the clipped 3x3 Sobel has a gain of 4 (x16 fixed point).
    confidence_of_texture_ = arena.array<std::uint8_t>(65536, "stereo confidence table");
    for (int t = 0; t < 65536; ++t) {
        const double grey = t / (16.0 * 4.0);
        confidence_of_texture_[t] =
            static_cast<std::uint8_t>(std::clamp(255.0 * grey / cfg.confident_texture, 1.0, 255.0));
    }
}

void StereoMatcher::discontinuity_guard(cv::Mat& disparity, cv::Mat& confidence) {
    const int guard = cfg_.discontinuity_guard_px, reach = cfg_.discontinuity_reach_px;
    if (guard <= 0 || reach <= 0) return;
    const int jump = static_cast<int>(std::lround(cfg_.discontinuity_jump_px * kDisparityScale));
    const int W = disparity.cols, H = disparity.rows;
    for (int y = 0; y < H; ++y)
        std::fill(guard_.ptr<std::uint8_t>(y), guard_.ptr<std::uint8_t>(y) + W, std::uint8_t{0});
    // Marks `guard` pixels starting at (x, y) and stepping by (sx, sy): the near side of a jump.
    auto mark = [&](int x, int y, int sx, int sy) {
        for (int s = 0; s < guard; ++s, x += sx, y += sy) {
            if (x < 0 || y < 0 || x >= W || y >= H) return;
            guard_.at<std::uint8_t>(y, x) = 1;
        }
    };
    // One pixel against its `reach` neighbours to the right and below.
    auto look = [&](const std::int16_t* d, int x, int y) {
        const int a = d[x];
        if (a <= 0) return;
        const int reach_x = std::min(reach, W - 1 - x), reach_y = std::min(reach, H - 1 - y);
        for (int k = 1; k <= reach_x; ++k) {
            const int b = d[x + k];
            if (b > 0 && std::abs(b - a) > jump) {
                if (b > a) mark(x + k, y, 1, 0);  // near surface on the right
                else
                    mark(x, y, -1, 0);
            }
        }
        for (int k = 1; k <= reach_y; ++k) {
            const int b = disparity.ptr<std::int16_t>(y + k)[x];
            if (b > 0 && std::abs(b - a) > jump) {
                if (b > a) mark(x, y + k, 0, 1);
                else
                    mark(x, y, 0, -1);
            }
        }
    };
    for (int y = 0; y < H; ++y) {
        const auto* d = disparity.ptr<std::int16_t>(y);
        int x = 0;
#if CV_SIMD128
        // Eight pixels at a time: most have no jump within reach, and are passed over at once.
        const int reach_y = std::min(reach, H - 1 - y);
        const cv::v_int16x8 zero = cv::v_setzero_s16();
        const cv::v_uint16x8 jump_v = cv::v_setall_u16(static_cast<std::uint16_t>(jump));
        auto jumps = [&](const cv::v_int16x8& a, const cv::v_int16x8& b) {
            return cv::v_reinterpret_as_s16(cv::v_reinterpret_as_u16(b > zero) &
                                            (cv::v_absdiff(a, b) > jump_v));
        };
        for (; x + 8 + reach <= W; x += 8) {
            const cv::v_int16x8 a = cv::v_load(d + x);
            cv::v_int16x8 found = zero;
            for (int k = 1; k <= reach; ++k) found = found | jumps(a, cv::v_load(d + x + k));
            for (int k = 1; k <= reach_y; ++k) found = found | jumps(a, cv::v_load(disparity.ptr<std::int16_t>(y + k) + x));
            if (!cv::v_check_any(found & (a > zero))) continue;
            for (int i = 0; i < 8; ++i) look(d, x + i, y);
        }
#endif
        for (; x < W; ++x) look(d, x, y);
    }
    for (int y = 0; y < H; ++y) {
        auto* d = disparity.ptr<std::int16_t>(y);
        auto* conf = confidence.ptr<std::uint8_t>(y);
        const auto* g = guard_.ptr<std::uint8_t>(y);
        for (int x = 0; x < W; ++x)
            if (g[x]) d[x] = kInvalidDisparity, conf[x] = 0;
    }
}

void StereoMatcher::compute(const cv::Mat& left, const cv::Mat& right, cv::Mat& disparity, cv::Mat& confidence) {
    const bool bm = block_matcher_ != nullptr;
    if (bm) {
        block_matcher_->compute(left, right, raw_left_, raw_right_, texture_);
        if (cfg_.speckle_window > 0)
            cv::filterSpeckles(raw_left_, 0, cfg_.speckle_window, cfg_.speckle_range * kDisparityScale,
                               speckle_buffer_);
    } else {
        sgbm_->compute(left, right, raw_left_);
    }
    const int min_valid = cfg_.min_disparity * kDisparityScale;
    const int max_diff = static_cast<int>(std::lround(cfg_.left_right_max_diff_px * kDisparityScale));
    const int width = left.cols;
    const bool lr = bm && cfg_.left_right_check;
    for (int y = 0; y < left.rows; ++y) {
        const auto* dl = raw_left_.ptr<std::int16_t>(y);
        const auto* dr = raw_right_.ptr<std::int16_t>(y);
        const auto* tex = texture_.ptr<std::uint16_t>(y);
        auto* out = disparity.ptr<std::int16_t>(y);
        auto* conf = confidence.ptr<std::uint8_t>(y);
        for (int x = 0; x < width; ++x) {
            const int d = dl[x];
            // OpenCV marks no-match as (min_disparity - 1) * 16; a disparity of 0 is no depth either.
            bool ok = d > std::max(min_valid, 0);
            if (ok && lr) {
                const int xr = x - (d + kDisparityScale / 2) / kDisparityScale;
                ok = xr >= 0 && dr[xr] > 0 && std::abs(dr[xr] - d) <= max_diff;
            }
            out[x] = ok ? static_cast<std::int16_t>(d) : kInvalidDisparity;
            conf[x] = ok ? (bm ? confidence_of_texture_[tex[x]] : std::uint8_t{255}) : std::uint8_t{0};
        }
    }
    // Confidence is already 0 wherever there is no disparity; the guard keeps it so.
    discontinuity_guard(disparity, confidence);
}

}  // namespace roomsense::algo
