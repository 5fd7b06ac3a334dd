// DepthEdges: seed 000's "Depth Segmentation" (low-complexity multi-scale edge detection and linking
// on the dense depth) with seed 002's boundary classes. Works on disparity, which is affine in the
// image over a plane (zero second difference) and has about constant stereo noise. Along x and y:
//  - occluding: a disparity step between two neighbours larger than what the slopes on either side
//    explain, and a depth ratio (far side at least `jump_depth_ratio` farther, and `jump_min_px`);
//    the nearer pixel is occluding_front, the farther occluding_back (seed 002: which side is in front);
//  - crease: the second difference d(p+s) + d(p-s) - 2 d(p) of s x s box means at scales s (a kink
//    of slope change k gives about s k); inside a room the visible disparity at a corner is the max of the two planes', so a
//    positive one is concave (wall-wall, wall-floor), a negative one convex (a box edge facing us).
// Thin by non-maximum suppression along the test's direction, then linked: 8-connected edge pixels
// are chains; chains under `min_chain_px`, or without one pixel past `hysteresis_ratio` x the
// thresholds, are dropped; a chain's crease pixels take its majority crease class. Surface regions are
// the 4-connected components of the non-edge pixels with disparity. All of it runs on a half-resolution
// grid (each grid pixel the mean of a 2 x 2 block's valid disparities; lengths in the config are input
// px, halved, at least 1 grid px); labels and regions are written back as 2 x 2 blocks on the input
// pixels that have disparity. The method: docs/method.md.
#pragma once

#include "algo/core/arena.hpp"
#include "algo/core/keys.hpp"

#include <opencv2/core.hpp>

#include <cstdint>

namespace roomsense::algo {

enum EdgeClass : std::uint8_t {
    kEdgeNone = 0,
    kEdgeOccludingFront = 1,
    kEdgeOccludingBack = 2,
    kEdgeConvex = 3,
    kEdgeConcave = 4
};
inline constexpr int kEdgeClasses = 5;

struct EdgesConfig {
    // Seed 000 names a multi-scale scheme without its scales; two windows: the small one (one grid
    // pixel, 2 px) localises, the large one sees the weak creases of a short baseline.
    int scale_small_px = 2;
    int scale_large_px = 9;
    int slope_px = 4;                // side length of the slope estimates around a step
    double jump_depth_ratio = 0.05;  // far side >= 5 % farther (the evaluation's truth rule)
    double jump_min_px = 0.5;        // about 5 sigma of a 0.1 px stereo noise on the step residual
    double crease_slope_change = 0.015;  // px/px: the slope change of a kink, s k >= this x s
    double crease_min_px = 0.2;          // second-difference noise floor (px)
    double hysteresis_ratio = 1.25;      // a kept chain has one pixel past this x its thresholds
    int min_chain_px = 12;
    int min_region_px = 200;
    int max_regions = 1024;
};

template <class V>
void describe(EdgesConfig& c, V& v) {
    v("scale_small_px", c.scale_small_px, Range{.min = 1, .max = 32}, "px",
      "Depth edges (seed 000): the small scale s of the second difference d(p+s) + d(p-s) - 2 d(p).");
    v("scale_large_px", c.scale_large_px, Range{.min = 1, .max = 64}, "px",
      "Depth edges: the large scale of the second difference (weak creases).");
    v("slope_px", c.slope_px, Range{.min = 1, .max = 32}, "px",
      "Depth edges: length of the slope estimates on either side of a disparity step.");
    v("jump_depth_ratio", c.jump_depth_ratio, Range{.min = 0.001, .max = 10}, "",
      "Occluding edge: the far side at least this share farther than the near side (Z_far / Z_near - 1).");
    v("jump_min_px", c.jump_min_px, Range{.min = 0, .max = 64}, "px",
      "Occluding edge: the step beyond the slopes at least this many px (stereo noise floor).");
    v("crease_slope_change", c.crease_slope_change, Range{.min = 0, .max = 10}, "px/px",
      "Crease (convex / concave): the change of the disparity's slope across it at least this.");
    v("crease_min_px", c.crease_min_px, Range{.min = 0, .max = 64}, "px",
      "Crease: |second difference| at least this many px at any scale (noise floor).");
    v("hysteresis_ratio", c.hysteresis_ratio, Range{.min = 1, .max = 100}, "",
      "A chain is kept only with one pixel past this times its class's thresholds.");
    v("min_chain_px", c.min_chain_px, Range{.min = 1, .max = 1000000}, "px",
      "Chains (8-connected edge pixels) with fewer pixels are dropped.");
    v("min_region_px", c.min_region_px, Range{.min = 1, .max = 1000000}, "px",
      "Surface regions (4-connected non-edge pixels with depth) with fewer pixels get id 0.");
    v("max_regions", c.max_regions, Range{.min = 1, .max = 65535}, "",
      "Most surface regions per frame (in raster order); further ones are counted as overflow.");
}

struct EdgeStats {
    int pixels[kEdgeClasses] = {};  // per EdgeClass (kEdgeNone: pixels with no edge)
    int chains = 0;                 // chains kept
    int regions = 0;                // surface regions (ids 1..regions)
    int region_overflow = 0;        // regions past max_regions (id 0)
};

class DepthEdges {
public:
    // Throws std::invalid_argument on a config outside its declaration.
    DepthEdges(const EdgesConfig& cfg, cv::Size size, Arena& arena);

    // disparity_px: CV_32FC1, <= 0 = none. labels_out: CV_8UC1 EdgeClass. regions_out: CV_16UC1,
    // 1.. = surface region, 0 = edge, no depth or a small region. All of the configured size.
    EdgeStats run(const cv::Mat& disparity_px, cv::Mat& labels_out, cv::Mat& regions_out);

private:
    void downsample(const cv::Mat& d);
    void find_steps();
    void box_means();
    void find_creases();
    void link(EdgeStats& stats);
    void find_regions(EdgeStats& stats);
    void write_out(const cv::Mat& d, cv::Mat& labels, cv::Mat& regions, EdgeStats& stats) const;

    EdgesConfig cfg_;
    cv::Size size_;
    // The work grid: the disparity at half resolution (means of the 2 x 2 blocks' valid pixels).
    int w_ = 0, h_ = 0;
    int slope_ = 1;                                          // slope_px on the grid
    int shift_[2] = {}, half_box_[2] = {};                   // the two crease scales on the grid
    float crease_threshold_[2] = {}, crease_value_[2] = {};  // |S| threshold (px), S to px/px
    float* half_ = nullptr;           // w x h disparity, 0 = none
    std::uint8_t* steps_ = nullptr;   // w x h occluding bits (front, back, strong)
    std::int32_t* occluding_ = nullptr;  // integral image of the occluding pixels, clamped, (w + 3) x (h + 3)
    float* mean_[2] = {};             // w x h box means per scale, < 0 = under half valid
    float* row_a_ = nullptr;          // row buffers (w + 1)
    float* row_b_ = nullptr;
    float* row_c_ = nullptr;
    float* row_d_ = nullptr;
    std::int32_t* row_code_ = nullptr;
    float* crease_x_ = nullptr;  // (w + 2) x (h + 2) with a zero border: slope change along x (0 = none)
    float* crease_y_ = nullptr;
    std::uint8_t* crease_strong_ = nullptr;  // w x h, bit 0: x strong, bit 1: y strong
    std::uint8_t* labels_ = nullptr;         // w x h EdgeClass
    std::uint8_t* strong_ = nullptr;         // w x h, 1 = past the hysteresis threshold
    std::int32_t* parent_ = nullptr;         // union-find over the grid's edge pixels
    std::int32_t* size_of_ = nullptr;
    std::int32_t* strong_of_ = nullptr;
    std::int32_t* convex_of_ = nullptr;
    std::int32_t* concave_of_ = nullptr;
    // Surface regions as runs of non-edge pixels with disparity along the grid's rows.
    std::int32_t* row_runs_ = nullptr;  // h + 1: the first run of each row
    std::int32_t* run_x0_ = nullptr;    // at most h x ceil(w / 2) runs
    std::int32_t* run_x1_ = nullptr;
    std::int32_t* run_parent_ = nullptr;
    std::int32_t* run_size_ = nullptr;
    std::int32_t* run_id_ = nullptr;  // per root, then per run: region id (0: none yet, -1: not a region)
};

}  // namespace roomsense::algo
