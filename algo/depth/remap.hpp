// Bilinear remap with OpenCV's fixed-point maps, writing into a preallocated image.
// Our own kernel because cv::remap takes scratch buffers from the heap on every call; this one takes
// none. Tested against cv::remap.
#pragma once

#include <opencv2/core.hpp>

namespace roomsense::algo {

// src: CV_8UC1 or CV_8UC3; map_xy: CV_16SC2 integer source coordinates; map_frac: CV_16UC1 index
// into the 32x32 sub-pixel table (cv::convertMaps / initUndistortRectifyMap with CV_16SC2).
// dst must have map_xy's size and src's type. Samples outside src blend with 0 (BORDER_CONSTANT).
void remap_bilinear_fixed(const cv::Mat& src, cv::Mat& dst, const cv::Mat& map_xy, const cv::Mat& map_frac);

}  // namespace roomsense::algo
