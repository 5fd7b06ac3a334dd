// Rectifier: undistorts and rectifies a raw stereo pair with maps computed once at construction.
// seed 000 assumes a rectified pair; this is the stage that makes one from any calibrated head.
#pragma once

#include "algo/core/arena.hpp"
#include "algo/core/keys.hpp"
#include "algo/depth/stereo_rig.hpp"

#include <opencv2/core.hpp>

namespace roomsense::algo {

struct RectifierConfig {
    // cv::stereoRectify's free scaling: 0 keeps only valid pixels, 1 keeps every source pixel, -1 default.
    double alpha = 0.0;
    // Use the R1 R2 P1 P2 of the calibration file when it has them (true), or always recompute (false).
    bool use_calibration_rectification = true;
    // The size the rectified images (and every stage after) have; 0 = the camera's. A smaller one is
    // the board's usual choice (a 640x480 camera processed at 320x240): the maps sample it directly.
    int output_width = 0, output_height = 0;
};

// Its config keys (algo/core/keys.hpp): the section "rectify" of the app config.
template <class V>
void describe(RectifierConfig& c, V& v) {
    v("alpha", c.alpha, Range{.min = -1, .max = 1}, "",
      "cv::stereoRectify free scaling: 0 = only valid pixels, 1 = all source pixels, -1 = OpenCV's default.");
    v("use_calibration_rectification", c.use_calibration_rectification,
      "Use R1 R2 P1 P2 from the calibration when it has them; false = always compute them from R and T.");
    v("output_width", c.output_width, Range{.min = 0, .max = 8192}, "px",
      "Processing width: the rectified images and every stage after are this wide (e.g. 320 for a 640x480 "
      "camera); 0 = the camera's width. Set with output_height.");
    v("output_height", c.output_height, Range{.min = 0, .max = 8192}, "px",
      "Processing height; 0 = the camera's. Both 0, or both set.");
}

class Rectifier {
public:
    // Computes the rectification and the fixed-point remap tables (at the output size); the tables live in
    // the arena. Throws std::invalid_argument for an output size with one side 0.
    Rectifier(const RectifierConfig& cfg, const StereoRig& rig, Arena& arena);

    const RectifiedGeometry& geometry() const { return geometry_; }

    // Rectifies one view into `out` (the output size, the type of `in`, preallocated). No allocation.
    void rectify_left(const cv::Mat& in, cv::Mat& out) const { remap_view(in, out, left_map_xy_, left_map_frac_); }
    void rectify_right(const cv::Mat& in, cv::Mat& out) const { remap_view(in, out, right_map_xy_, right_map_frac_); }

private:
    void remap_view(const cv::Mat& in, cv::Mat& out, const cv::Mat& map_xy, const cv::Mat& map_frac) const;

    RectifiedGeometry geometry_;
    cv::Mat left_map_xy_, left_map_frac_, right_map_xy_, right_map_frac_;  // CV_16SC2 + CV_16UC1
};

}  // namespace roomsense::algo
