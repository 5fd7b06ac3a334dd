// Depth error of a map in mm against a ground-truth depth image (shared by the evaluation tools):
// over the truth's pixels, the error where the map has a depth, and how many pixels have one.
#pragma once

#include <opencv2/core.hpp>

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <vector>

namespace roomsense::testing {

struct DepthScore {
    double median_mm = 0, p90_mm = 0;
    double relative_bad = 0;  // % of the pixels with a depth that are off by more than 10 %
    double density = 0;       // % of the truth's pixels with a depth
};

// depth_mm, gt_mm: CV_16UC1, 0 = none.
inline DepthScore score_depth(const cv::Mat& depth_mm, const cv::Mat& gt_mm) {
    std::vector<double> err;
    int n = 0, rel_bad = 0;
    for (int y = 0; y < gt_mm.rows; ++y)
        for (int x = 0; x < gt_mm.cols; ++x) {
            const int g = gt_mm.at<std::uint16_t>(y, x);
            if (g == 0) continue;
            ++n;
            const int z = depth_mm.at<std::uint16_t>(y, x);
            if (z == 0) continue;
            err.push_back(std::abs(z - g));
            rel_bad += std::abs(z - g) > 0.1 * g;
        }
    std::sort(err.begin(), err.end());
    DepthScore s;
    s.median_mm = err.empty() ? 0 : err[err.size() / 2];
    s.p90_mm = err.empty() ? 0 : err[err.size() * 9 / 10];
    s.relative_bad = 100.0 * rel_bad / std::max<double>(1.0, static_cast<double>(err.size()));
    s.density = 100.0 * static_cast<double>(err.size()) / std::max(n, 1);
    return s;
}

// Per method, the scenes' scores -> "dev overall" lines (median of the scene medians, mean density).
struct SceneSummary {
    const char* method = "";
    std::vector<double> medians, densities;

    void add(const DepthScore& s) {
        medians.push_back(s.median_mm);
        densities.push_back(s.density);
    }
    void print() {
        if (medians.empty()) return;
        std::sort(medians.begin(), medians.end());
        double d = 0;
        for (double v : densities) d += v;
        std::printf("dev overall %-9s median of scene medians %.0f mm, mean density %.1f %%\n", method,
                    medians[medians.size() / 2], d / static_cast<double>(densities.size()));
    }
};

}  // namespace roomsense::testing
