// Segmenter: seed 000's "2D Reflectance Gradient based Segmentation", a low-complexity multi-scale
// edge analysis on the (reflectance) gradient magnitude:
//   1. full scale: a pixel is an edge when its gradient reaches `edge_threshold` and the 2x2 mean at
//      half scale keeps at least half of it (isolated noise does not persist, real boundaries do);
//   2. quarter scale: a 4x4 cell is a border cell when it holds an edge pixel. Gaps of a pixel or two
//      in a contour close at this scale, so regions are closed; regions are the 4-connected components
//      of the other cells (algo/region_labels.hpp: at most `max_regions`, each at least
//      `min_region_fraction` of the image);
//   3. full scale again: pixels of border cells join the neighbouring region of the nearest grey
//      level, which puts the borders back on the pixel edges.
#pragma once

#include "algo/arena.hpp"
#include "algo/region_labels.hpp"

#include <opencv2/core.hpp>

namespace roomsense::algo {

struct SegmenterConfig {
    double edge_threshold = 0.12;         // |d log I / dx| + |d log I / dy| (0.12: a 12 % step)
    int max_regions = 256;
    double min_region_fraction = 0.001;   // of the image's pixels
};

class Segmenter {
public:
    static constexpr int kCell = 4;  // px, the coarse scale

    Segmenter(const SegmenterConfig& cfg, cv::Size size, Arena& arena);

    // magnitude: CV_32FC1 gradient magnitude; gray: CV_8UC1. regions: CV_16UC1 (1.., 0 = none).
    RegionLabelStats run(const cv::Mat& magnitude, const cv::Mat& gray, cv::Mat& regions);

    // The full-scale edge map of the last run: CV_8UC1, 1 = edge pixel.
    const cv::Mat& edges() const { return edges_; }

private:
    SegmenterConfig cfg_;
    cv::Size size_, cells_;
    cv::Mat half_;         // CV_32FC1 2x2 means
    cv::Mat edges_;        // CV_8UC1, full scale
    cv::Mat cell_border_;  // CV_8UC1 packed, quarter scale
    cv::Mat cell_gray_;    // CV_8UC1, 4x4 means
    cv::Mat cell_regions_; // CV_16UC1
    RegionLabeller labeller_;
    RegionFiller filler_;
};

}  // namespace roomsense::algo
