// Segmenter: seed 000's "2D Reflectance Gradient based Segmentation". Reflectance-only log-intensity
// gradients and chromaticity (as ReflectanceGradients gives them) -> closed regions, merged along the
// half-scale cell grid, weakest reflectance step first (Felzenszwalb and Huttenlocher's adaptive
// criterion): the map the texture step judges (merge_scale) and, optionally, a finer one the diffusion
// keeps to (fine_merge_scale). The method: docs/method.md, "segment".
#pragma once

#include "algo/core/arena.hpp"
#include "algo/core/keys.hpp"

#include <opencv2/core.hpp>

#include <cstdint>

namespace roomsense::algo {

struct SegmentStats {
    int regions = 0;       // labels of the map (1..regions); every pixel has one
    int fine_regions = 0;  // labels of the fine map, when asked for (else 0)
};

struct SegmenterConfig {
    bool enabled = true;             // the stage runs (the pipeline skips it otherwise)
    double merge_scale = 100.0;      // log intensity x pixels
    double fine_merge_scale = 20.0;  // the fine map's (the diffusion's region map)
    int max_regions = 256;
    double min_region_fraction = 0.0005;  // of the image's pixels
    double min_width_px = 6;              // narrower regions join a neighbour
    double chroma_weight = 1.0;           // a boundary's chromaticity step |dr| + |dg| counts this much log intensity
};

// Its config keys (algo/core/keys.hpp): the section "segment" of the app config.
template <class V>
void describe(SegmenterConfig& c, V& v) {
    v("enabled", c.enabled,
      "Run the colour-image stages (reflectance, segment, texture): the region map and the wall-like mask.");
    v("merge_scale", c.merge_scale, Range{.min = 0, .max = 100000}, "log intensity x px",
      "Two regions merge across a boundary whose reflectance step is at most the strongest one inside either "
      "plus this over its size in pixels (larger: fewer, larger regions).");
    v("fine_merge_scale", c.fine_merge_scale, Range{.min = 0, .max = 100000}, "log intensity x px",
      "The same for the fine map, which the diffusion keeps to: smaller, so that its regions keep the borders "
      "of objects that the map at merge_scale (the texture step's) lets go.");
    v("max_regions", c.max_regions, Range{.min = 1, .max = 65535}, "",
      "Most regions in the region map (while there are more, the smallest join their neighbours).");
    v("min_region_fraction", c.min_region_fraction, Range{.min = 0, .max = 1}, "",
      "Smallest region, as a share of the image; smaller ones join the neighbour across their weakest boundary.");
    v("min_width_px", c.min_width_px, Range{.min = 0, .max = 1000}, "px",
      "Regions narrower than this (from their area and perimeter) join the neighbour across their weakest "
      "boundary: the strips an antialiased or blurred boundary leaves between its two sides.");
    v("chroma_weight", c.chroma_weight, Range{.min = 0, .max = 100}, "log intensity",
      "A boundary's change of mean chromaticity |dr| + |dg| (r, g = R, G over R + G + B) counts this much "
      "log-intensity step: a change of colour at equal brightness is a boundary too.");
}

class Segmenter {
public:
    static constexpr int kBins = 1024;              // weight bins of the counting sort
    static constexpr float kBinWidth = 1.0f / 512;  // log intensity per bin (the last bin holds the rest)

    Segmenter(const SegmenterConfig& cfg, cv::Size size, Arena& arena);

    // gradient_x, gradient_y: CV_32FC1 forward differences of log intensity (0 = shading); chroma_r,
    // chroma_g: CV_32FC1 chromaticity; as ReflectanceGradients gives them. regions: CV_16UC1 (1..; every
    // pixel gets a region).
    // fine_regions (optional, CV_16UC1): the map at fine_merge_scale, whose regions keep the borders
    // of objects that the one at merge_scale lets go.
    SegmentStats run(const cv::Mat& gradient_x, const cv::Mat& gradient_y, const cv::Mat& chroma_r,
                     const cv::Mat& chroma_g, cv::Mat& regions, cv::Mat* fine_regions = nullptr);

private:
    std::int32_t find(std::int32_t p);
    std::int32_t unite(std::int32_t a, std::int32_t b, float weight);
    int merge_small(int min_px);
    void merge_regions(double merge_scale, int min_px);
    int write_labels(cv::Mat& regions);

    SegmenterConfig cfg_;
    cv::Size size_, grid_;                  // the image; its 2x2 cells
    std::uint16_t* bin_ = nullptr;          // per boundary (2 per pixel: right, down)
    std::int32_t* order_ = nullptr;         // boundaries sorted by weight
    const std::int32_t* sorted_ = nullptr;  // the part of order_ in bins 1 .. kBins - 1
    std::int32_t* parent_ = nullptr;        // union-find over the pixels
    std::int32_t* area_ = nullptr;          // at a root: its region's pixels
    float* inside_ = nullptr;               // at a root: its strongest inner boundary merged (FH's internal difference)
    float* threshold_ = nullptr;            // at a root, while merging: inside + the scale over the area
    std::int32_t* candidate_ = nullptr;     // the boundaries of the regions to absorb, by weight
    std::int32_t* label_ = nullptr;         // at a root: its label
    std::int32_t* perimeter_ = nullptr;     // at a root: its boundaries to other regions
    std::uint8_t* absorb_ = nullptr;        // at a root: to join a neighbour
    std::int32_t* start_parent_ = nullptr;  // the unions across zero-weight boundaries, kept for the second map
    std::int32_t* start_area_ = nullptr;
    float* cell_r_ = nullptr;  // per cell: mean chromaticity r, g
    float* cell_g_ = nullptr;
    std::int32_t bin_count_[kBins + 1] = {};
    int boundaries_ = 0;
    int roots_ = 0;  // regions in the union-find
};

}  // namespace roomsense::algo
