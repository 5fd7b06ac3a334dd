// The classic filters seed 000 compares its hysteresis filter with: a mode filter and a median filter
// over the valid disparities of a window. Used for the comparison (roomsense_stereo_eval), not in the loop.
#pragma once

#include <opencv2/core.hpp>

namespace roomsense::algo {

// Each valid pixel (x16 disparity > 0) becomes the most frequent whole-pixel disparity of the valid
// pixels in its window (x16), or 0 when fewer than `min_votes` of them agree. Invalid pixels stay 0.
void mode_filter(const cv::Mat& disparity, cv::Mat& out, int window, int min_votes);

// Each valid pixel becomes the median of the valid pixels in its window, or 0 when fewer than half
// of the window is valid. Invalid pixels stay 0.
void median_filter(const cv::Mat& disparity, cv::Mat& out, int window);

}  // namespace roomsense::algo
