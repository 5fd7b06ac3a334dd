// ReflectanceGradients: seed 000's "Color Image Processing" on the rectified left image (BGR or grey):
// a 3x3 bilateral filter, then each log-intensity gradient classified as a reflectance or a shading
// change by the extended Weiss-Tappen rule (chromaticity), so that shading draws no border in the
// segmentation; grey cameras keep every gradient. The image is on the disparity's pixel grid (the left
// view), so no registration is needed. The method: docs/method.md, "reflectance".
#pragma once

#include "algo/core/arena.hpp"
#include "algo/core/keys.hpp"

#include <opencv2/core.hpp>

namespace roomsense::algo {

struct ReflectanceConfig {
    bool bilateral = true;
    double bilateral_sigma_grey = 12.0;  // range sigma of the bilateral filter, grey levels (sum over channels / 3)
    double chroma_threshold = 0.02;      // |dr| + |dg| at or above which a gradient is a reflectance change
    double shading_max_step = 0.25;      // |d log I| at or above which a gradient is a reflectance change even
                                         // at constant chromaticity (lighting varies smoothly; a white door on
                                         // a white wall does not)
    bool reflectance_only = true;        // false: keep every gradient (the seed's full-gradient figure E)
};

// Its config keys (algo/core/keys.hpp): the section "reflectance" of the app config.
template <class V>
void describe(ReflectanceConfig& c, V& v) {
    v("bilateral", c.bilateral,
      "3x3 bilateral filter on the left image before the gradients (seed 000's colour pre-processing).");
    v("bilateral_sigma_grey", c.bilateral_sigma_grey, Range{.min = 0.1, .max = 255}, "grey levels",
      "Range sigma of the bilateral filter (mean channel difference).");
    v("chroma_threshold", c.chroma_threshold, Range{.min = 0.0001, .max = 2}, "",
      "A gradient across which the chromaticity (r, g) changes by at least this (|dr| + |dg|) is a reflectance "
      "change; below it the intensity change is shading (extended Weiss-Tappen rule).");
    v("shading_max_step", c.shading_max_step, Range{.min = 0.001, .max = 10}, "log intensity",
      "A gradient of |d log I| at least this is a reflectance change even at constant chromaticity: lighting "
      "varies smoothly, a grey table against a white wall does not.");
    v("reflectance_only", c.reflectance_only,
      "Segment on reflectance-only gradients (seed 000's figure F); false keeps every gradient (figure E).");
}

struct ReflectanceStats {
    bool colour = false;              // the input had chromaticity
    double reflectance_fraction = 0;  // share of the gradient magnitude kept as reflectance
};

class ReflectanceGradients {
public:
    ReflectanceGradients(const ReflectanceConfig& cfg, cv::Size size, Arena& arena);

    // left: CV_8UC3 (BGR) or CV_8UC1, rectified.
    ReflectanceStats run(const cv::Mat& left);

    const cv::Mat& smoothed_gray() const { return gray_; }  // CV_8UC1, after the bilateral filter
    const cv::Mat& gradient_x() const { return gx_; }       // CV_32FC1, d log I / dx (forward), 0 = shading
    const cv::Mat& gradient_y() const { return gy_; }
    const cv::Mat& chroma_r() const { return chroma_r_; }  // CV_32FC1, R / (R + G + B) after the filter
    const cv::Mat& chroma_g() const { return chroma_g_; }  // CV_32FC1, G / (R + G + B)

private:
    ReflectanceConfig cfg_;
    cv::Size size_;
    cv::Mat gray_;              // CV_8UC1
    float* plane_b_ = nullptr;  // the input's channels with a replicated one-pixel frame
    float* plane_g_ = nullptr;
    float* plane_r_ = nullptr;
    std::uint16_t* plane_sum_ = nullptr;   // B + G + R, framed the same
    float* pair_rows_ = nullptr;           // two rows of the bilateral weights of 4 pairs per pixel
    float* filtered_rows_ = nullptr;       // one row of the 3 filtered channels
    float* row_all_ = nullptr;             // one row: |gx| + |gy| before the classification
    float* row_kept_ = nullptr;            // one row: |gx| + |gy| after it
    float* inverse_row_ = nullptr;         // one row: 1 / the sum of each pixel's bilateral weights
    cv::Mat log_i_, chroma_r_, chroma_g_;  // CV_32FC1
    cv::Mat gx_, gy_;
    float near_weight_[766] = {};      // bilateral weight of a 4-neighbour by |d(B + G + R)| (range x spatial)
    float diagonal_weight_[766] = {};  // the same for a diagonal neighbour
    float log_table_[766] = {};        // log(B + G + R + 3)
};

}  // namespace roomsense::algo
