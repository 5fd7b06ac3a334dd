// EdgeRegions: the diffusion's region map. Its borders are the disparity steps between valid neighbours
// joined with the 2D segmentation's region borders or, without a segmentation, strong intensity
// gradients (3x3 Sobel); a region is a 4-connected component of the pixels on neither
// (algo/dense/region_labels.hpp). The method: docs/method.md, "diffuse".
#pragma once

#include "algo/core/arena.hpp"
#include "algo/core/keys.hpp"
#include "algo/dense/region_labels.hpp"

#include <opencv2/core.hpp>

#include <cstdint>

namespace roomsense::algo {

struct EdgeRegionsConfig {
    double depth_jump_px = 1.0;    // a disparity step larger than this between valid neighbours is a border
    int gradient_threshold = 100;  // |Gx| + |Gy| of the 3x3 Sobel (0..2040) at or above which a pixel is a border
};

// Its config keys (algo/core/keys.hpp): the section "regions" of the app config.
template <class V>
void describe(EdgeRegionsConfig& c, V& v) {
    v("depth_jump_px", c.depth_jump_px, Range{.min = 0.0625, .max = 64}, "px",
      "Region map for the diffusion (until the 2D segmentation): a disparity step larger than this between "
      "valid neighbours is a region border.");
    v("gradient_threshold", c.gradient_threshold, Range{.min = 1, .max = 2041}, "grey levels",
      "Region map for the diffusion: pixels whose 3x3 Sobel |Gx| + |Gy| (0..2040) reaches this are region "
      "borders (2041 = depth edges only).");
}

struct EdgeRegionsStats {
    int regions = 0;        // labels used (1..regions)
    int border_pixels = 0;  // pixels on a depth or image edge
    int unlabelled = 0;     // pixels left with label 0 (label space exhausted, or border pixels with no region near)
};

class EdgeRegions {
public:
    EdgeRegions(const EdgeRegionsConfig& cfg, cv::Size size, Arena& arena);

    // gray: CV_8UC1 rectified left image; disparity: CV_16SC1 x16, <= 0 = none.
    // regions: CV_16UC1, 1.. = region id, 0 = none. segment_regions (CV_16UC1), when given, replaces
    // the Sobel test: the borders of the 2D segmentation's regions, joined with the depth edges.
    EdgeRegionsStats run(const cv::Mat& gray, const cv::Mat& disparity, cv::Mat& regions,
                         const cv::Mat* segment_regions = nullptr);

private:
    EdgeRegionsConfig cfg_;
    cv::Size size_;
    RegionLabeller labeller_;
    std::uint8_t* border_ = nullptr;  // 1 = on an edge
};

}  // namespace roomsense::algo
