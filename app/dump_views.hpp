// Colourised views of the dump images that hold numbers (disparity x16, depth in mm, region ids),
// which look black in an image viewer: `<name>_view.png` beside each, for people. Each view carries a
// colour bar with its range written on it. Dump-only code: it allocates, as every PNG write does.
#pragma once

#include <opencv2/core.hpp>

namespace roomsense::app {

// Values in [lo, hi] through the turbo colour map, `invalid` pixels black; a bar with "lo unit" and
// "hi unit" below the image. values: any single-channel type; invalid: CV_8UC1, non-zero = no value.
cv::Mat scaled_view(const cv::Mat& values, const cv::Mat& invalid, double lo, double hi, const char* unit);

// The range a view is drawn over: from 0 to the largest valid value (at least `min_hi`).
double view_top(const cv::Mat& values, const cv::Mat& invalid, double min_hi);

// Region ids (CV_16UC1) as distinct colours, 0 black.
cv::Mat label_view(const cv::Mat& ids);

// Pixel classes (CV_8UC1, CONTRACT codes) in a fixed palette, with its legend.
cv::Mat class_view(const cv::Mat& labels);

// The colour of a pixel class in class_view, for drawings of the room.
cv::Scalar class_colour(int label);

// Edge classes (CV_8UC1 algo::EdgeClass) in seed 002's colours: occluding red (front) and dark red
// (back), convex blue, concave yellow; none black.
cv::Mat edge_class_view(const cv::Mat& classes);

}  // namespace roomsense::app
