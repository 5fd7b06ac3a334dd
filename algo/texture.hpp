// WallTexture: seed 000's "Region Isolation using Texture Analysis". Walls (and floor, ceiling) have
// low texture, high homogeneity, large spans (> Iw * Ih / 15) and high grey levels (> 100 / 255). Per
// region large enough, a grey-level co-occurrence matrix (horizontal neighbours, `levels` grey levels)
// gives entropy E, homogeneity H, uniformity energy U, correlation R and contrast C; each feature
// scores its soft weight when it meets the soft threshold, else its hard weight when it meets the hard
// one; a region is wall-like when its score exceeds `score_threshold` (seed: 3.0 of 4.0).
#pragma once

#include "algo/arena.hpp"

#include <opencv2/core.hpp>

#include <cstdint>

namespace roomsense::algo {

struct TextureThresholds {
    double homogeneity_min, contrast_max, correlation_min, energy_min, entropy_max;
};
struct TextureWeights {
    double homogeneity, contrast, correlation, energy, entropy;
};

struct TextureConfig {
    // Seed 000's values.
    TextureThresholds soft{0.99, 0.0275, 0.9, 0.6, 5.5};
    TextureWeights soft_weight{1.0, 1.0, 0.9, 0.3, 0.8};
    TextureThresholds hard{0.96, 0.0475, 0.85, 0.3, 7.0};
    TextureWeights hard_weight{0.8, 0.7, 0.6, 0.1, 0.5};
    double score_threshold = 3.0;
    double min_span_fraction = 1.0 / 15.0;  // of the image (seed: Iw * Ih / 15)
    double min_mean_grey = 100.0;           // of 255 (seed: 100 / 255)
    int levels = 8;                          // grey levels of the co-occurrence matrix
    bool normalise_exposure = true;          // judge grey levels as if the image median were 128
};

struct RegionTexture {
    std::uint16_t label = 0;
    int area = 0;
    double mean_grey = 0;
    double entropy = 0, homogeneity = 0, energy = 0, correlation = 0, contrast = 0;
    bool correlation_defined = true;
    double score = 0;
    bool wall_like = false;
};

class WallTexture {
public:
    static constexpr int kMaxCandidates = 16;  // regions larger than 1/15 of the image: at most 14

    WallTexture(const TextureConfig& cfg, cv::Size size, Arena& arena);

    // gray: CV_8UC1; regions: CV_16UC1 (labels 1..max_label); wall_mask: CV_8UC1, 255 = wall-like.
    // Returns how many candidate regions (large enough) were scored; their figures are in candidates().
    int run(const cv::Mat& gray, const cv::Mat& regions, int max_label, cv::Mat& wall_mask);

    const RegionTexture* candidates() const { return candidates_; }

private:
    TextureConfig cfg_;
    cv::Size size_;
    std::int32_t* area_ = nullptr;       // per label
    std::int64_t* grey_sum_ = nullptr;   // per label
    std::int16_t* slot_ = nullptr;       // per label: candidate index or -1
    std::uint8_t* wall_ = nullptr;       // per label
    std::uint32_t* glcm_ = nullptr;      // kMaxCandidates x levels x levels
    RegionTexture candidates_[kMaxCandidates];
};

}  // namespace roomsense::algo
