// The reflectance image from the reflectance-only gradients: seed 000's pseudo-inverse filter
//   C(x, y) = g * [(f_x(-x, -y) * F_cx) + (f_y(-x, -y) * F_cy)],  g * [f_x(-) * f_x + f_y(-) * f_y] = delta
// (Weiss' reconstruction), evaluated in the Fourier domain: with forward differences f_x, f_y,
//   log R = IDFT( (conj(Fx) Gx + conj(Fy) Gy) / (|Fx|^2 + |Fy|^2) ),  the mean (DC) left at 0.
// For looking at what the classification kept (`roomsense_segment_eval --out`, `bench`): it runs
// OpenCV's DFT, which takes heap memory, so it is not a stage of the frame loop. Its cost is in the
// bench (stage "reflectance-image").
#pragma once

#include <opencv2/core.hpp>

namespace roomsense::app {

// gx, gy: CV_32FC1 gradients of log intensity (forward differences). out: CV_8UC1, the reflectance
// image scaled to 0..255 (its 1st..99th percentile range).
void reconstruct_reflectance(const cv::Mat& gx, const cv::Mat& gy, cv::Mat& out);

}  // namespace roomsense::app
