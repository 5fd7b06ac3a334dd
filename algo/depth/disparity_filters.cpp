#include "algo/depth/disparity_filters.hpp"

#include <algorithm>
#include <array>
#include <cstdint>

namespace roomsense::algo {

void mode_filter(const cv::Mat& disparity, cv::Mat& out, int window, int min_votes) {
    const int r = window / 2, W = disparity.cols, H = disparity.rows;
    std::array<int, 4096> votes{};  // whole-pixel disparities up to 4095
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x) {
            auto& o = out.at<std::int16_t>(y, x);
            const int d = disparity.at<std::int16_t>(y, x);
            if (d <= 0) {
                o = 0;
                continue;
            }
            int best = 0, best_votes = 0;
            for (int yy = std::max(y - r, 0); yy <= std::min(y + r, H - 1); ++yy)
                for (int xx = std::max(x - r, 0); xx <= std::min(x + r, W - 1); ++xx) {
                    const int v = disparity.at<std::int16_t>(yy, xx);
                    if (v <= 0) continue;
                    const int bin = std::min((v + 8) / 16, 4095);
                    if (++votes[static_cast<std::size_t>(bin)] > best_votes)
                        best_votes = votes[static_cast<std::size_t>(bin)], best = bin;
                }
            for (int yy = std::max(y - r, 0); yy <= std::min(y + r, H - 1); ++yy)
                for (int xx = std::max(x - r, 0); xx <= std::min(x + r, W - 1); ++xx) {
                    const int v = disparity.at<std::int16_t>(yy, xx);
                    if (v > 0) votes[static_cast<std::size_t>(std::min((v + 8) / 16, 4095))] = 0;
                }
            o = best_votes >= min_votes ? static_cast<std::int16_t>(best * 16) : std::int16_t{0};
        }
}

void median_filter(const cv::Mat& disparity, cv::Mat& out, int window) {
    const int r = window / 2, W = disparity.cols, H = disparity.rows;
    std::array<std::int16_t, 64 * 64> values{};
    const int area = window * window;
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x) {
            auto& o = out.at<std::int16_t>(y, x);
            if (disparity.at<std::int16_t>(y, x) <= 0) {
                o = 0;
                continue;
            }
            int n = 0;
            for (int yy = std::max(y - r, 0); yy <= std::min(y + r, H - 1); ++yy)
                for (int xx = std::max(x - r, 0); xx <= std::min(x + r, W - 1); ++xx) {
                    const std::int16_t v = disparity.at<std::int16_t>(yy, xx);
                    if (v > 0 && n < static_cast<int>(values.size())) values[static_cast<std::size_t>(n++)] = v;
                }
            if (2 * n < area) {
                o = 0;
                continue;
            }
            std::nth_element(values.begin(), values.begin() + n / 2, values.begin() + n);
            o = values[static_cast<std::size_t>(n / 2)];
        }
}

}  // namespace roomsense::algo
