// Middlebury-style scores of a x16 disparity map against ground truth (shared by the stereo tests and
// roomsense_stereo_eval): bad-pixel rates among the pixels with a disparity, with missing ones counted
// as bad, and density.
#pragma once

#include <opencv2/core.hpp>

#include <algorithm>
#include <cstdint>
#include <cstdlib>

namespace roomsense::testing {

struct DisparityScore {
    double bad1 = 0, bad2 = 0;  // |d - d_gt| > 1 / 2 px among kept pixels, %
    double bad2_all = 0;        // the same with missing disparities counted as bad, %
    double density = 0;         // share of the mask with a disparity, %
};

// disp: CV_16SC1 x16 (<= 0: none); gt: CV_16UC1 x16 (0: unknown); mask: CV_8UC1 (255: evaluated).
inline DisparityScore score_disparity(const cv::Mat& disp, const cv::Mat& gt, const cv::Mat& mask) {
    int n = 0, kept = 0, bad1 = 0, bad2 = 0;
    for (int y = 0; y < gt.rows; ++y)
        for (int x = 0; x < gt.cols; ++x) {
            if (mask.at<std::uint8_t>(y, x) != 255 || gt.at<std::uint16_t>(y, x) == 0) continue;
            ++n;
            const int d = disp.at<std::int16_t>(y, x);
            if (d <= 0) continue;
            ++kept;
            const int e = std::abs(d - static_cast<int>(gt.at<std::uint16_t>(y, x)));
            bad1 += e > 16;
            bad2 += e > 32;
        }
    DisparityScore s;
    s.bad1 = 100.0 * bad1 / std::max(kept, 1);
    s.bad2 = 100.0 * bad2 / std::max(kept, 1);
    s.bad2_all = 100.0 * (bad2 + (n - kept)) / std::max(n, 1);
    s.density = 100.0 * kept / std::max(n, 1);
    return s;
}

}  // namespace roomsense::testing
