// RegionLabeller: a region map from a border mask. A region is a 4-connected component of the pixels
// on no border; components smaller than `min_region_px`, and those past `max_regions` (by size, the
// largest kept), are not regions; every pixel not in a region then joins the 4-neighbouring region of
// the nearest intensity (RegionFiller), so the map has no gaps along its borders.
// Labels are 1..regions in raster order of the regions' first pixels (deterministic).
#pragma once

#include "algo/arena.hpp"

#include <opencv2/core.hpp>

#include <cstdint>

namespace roomsense::algo {

struct RegionLabelStats {
    int regions = 0;        // labels used (1..regions)
    int border_pixels = 0;  // pixels on a border
    int unlabelled = 0;     // pixels left with label 0 (no region within reach)
};

// Gives every pixel with label 0 the label of its 4-neighbour region of most similar grey level;
// run() returns how many stay 0 (no region within reach). Layered: all regions grow a layer at a time,
// so a border band fills from both sides towards its middle (the borders land on the image edges).
// Sweeps: a forward and a backward raster sweep, labels running along a band (cheaper; bands a pixel
// or two wide, as depth edges are, come out the same).
class RegionFiller {
public:
    RegionFiller(cv::Size size, bool layered, Arena& arena);
    int run(const cv::Mat& gray, cv::Mat& regions);

private:
    int run_sweeps(const cv::Mat& gray, cv::Mat& regions) const;
    cv::Size size_;
    bool layered_;
    std::int32_t* pending_ = nullptr;
    std::uint16_t* chosen_ = nullptr;
};

class RegionLabeller {
public:
    // max_regions <= 65535; layered_fill: see RegionFiller.
    RegionLabeller(cv::Size size, int max_regions, int min_region_px, bool layered_fill, Arena& arena);

    // border: width*height bytes, row-major, 1 = border. gray: CV_8UC1. regions: CV_16UC1.
    RegionLabelStats run(const std::uint8_t* border, const cv::Mat& gray, cv::Mat& regions);

private:
    cv::Size size_;
    int max_regions_, min_region_px_;
    std::int32_t* parent_ = nullptr;
    std::int32_t* area_ = nullptr;     // per root: pixels, then per component slot
    std::int32_t* order_ = nullptr;    // components by size (counting sort scratch)
    RegionFiller filler_;
};

}  // namespace roomsense::algo
