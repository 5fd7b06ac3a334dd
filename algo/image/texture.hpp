// WallTexture: seed 000's "Region Isolation using Texture Analysis". Walls (and floor, ceiling) have
// low texture, high homogeneity, large spans (> Iw * Ih / 15) and high grey levels (> 100 / 255). Per
// region large enough, a grey-level co-occurrence matrix (horizontal neighbours, `levels` grey levels)
// gives entropy E, homogeneity H, uniformity energy U, correlation R and contrast C; each feature
// scores its soft weight when it meets the soft threshold, else its hard weight when it meets the hard
// one; a region is wall-like when its score exceeds `score_threshold` (seed: 3.0 of 4.0).
#pragma once

#include "algo/core/arena.hpp"
#include "algo/core/keys.hpp"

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
    int levels = 8;                         // grey levels of the co-occurrence matrix
    bool normalise_exposure = true;         // judge grey levels as if the image median were 128
};

// Its config keys (algo/core/keys.hpp): the section "texture" of the app config.
template <class V>
void describe(TextureConfig& c, V& v) {
    v("soft.homogeneity_min", c.soft.homogeneity_min, Range{.min = 0, .max = 1}, "",
      "Soft threshold: a region's co-occurrence homogeneity (H) above this (seed 000).");
    v("soft_weight.homogeneity", c.soft_weight.homogeneity, Range{.min = 0, .max = 10}, "",
      "Score when the soft homogeneity threshold is met (seed 000).");
    v("hard.homogeneity_min", c.hard.homogeneity_min, Range{.min = 0, .max = 1}, "",
      "Hard threshold: homogeneity (H) above this scores the hard weight when the soft one is missed (seed "
      "000).");
    v("hard_weight.homogeneity", c.hard_weight.homogeneity, Range{.min = 0, .max = 10}, "",
      "Score when only the hard homogeneity threshold is met (seed 000).");
    v("soft.contrast_max", c.soft.contrast_max, Range{.min = 0, .max = 100}, "",
      "Soft threshold: a region's co-occurrence contrast (C) below this (seed 000).");
    v("soft_weight.contrast", c.soft_weight.contrast, Range{.min = 0, .max = 10}, "",
      "Score when the soft contrast threshold is met (seed 000).");
    v("hard.contrast_max", c.hard.contrast_max, Range{.min = 0, .max = 100}, "",
      "Hard threshold: contrast (C) below this scores the hard weight when the soft one is missed (seed 000).");
    v("hard_weight.contrast", c.hard_weight.contrast, Range{.min = 0, .max = 10}, "",
      "Score when only the hard contrast threshold is met (seed 000).");
    v("soft.correlation_min", c.soft.correlation_min, Range{.min = -1, .max = 1}, "",
      "Soft threshold: a region's co-occurrence correlation (R) above this (seed 000).");
    v("soft_weight.correlation", c.soft_weight.correlation, Range{.min = 0, .max = 10}, "",
      "Score when the soft correlation threshold is met (seed 000).");
    v("hard.correlation_min", c.hard.correlation_min, Range{.min = -1, .max = 1}, "",
      "Hard threshold: correlation (R) above this scores the hard weight when the soft one is missed (seed "
      "000).");
    v("hard_weight.correlation", c.hard_weight.correlation, Range{.min = 0, .max = 10}, "",
      "Score when only the hard correlation threshold is met (seed 000).");
    v("soft.energy_min", c.soft.energy_min, Range{.min = 0, .max = 1}, "",
      "Soft threshold: a region's co-occurrence energy (U) above this (seed 000).");
    v("soft_weight.energy", c.soft_weight.energy, Range{.min = 0, .max = 10}, "",
      "Score when the soft energy threshold is met (seed 000).");
    v("hard.energy_min", c.hard.energy_min, Range{.min = 0, .max = 1}, "",
      "Hard threshold: energy (U) above this scores the hard weight when the soft one is missed (seed 000).");
    v("hard_weight.energy", c.hard_weight.energy, Range{.min = 0, .max = 10}, "",
      "Score when only the hard energy threshold is met (seed 000).");
    v("soft.entropy_max", c.soft.entropy_max, Range{.min = 0, .max = 20}, "",
      "Soft threshold: a region's co-occurrence entropy (E) below this (seed 000).");
    v("soft_weight.entropy", c.soft_weight.entropy, Range{.min = 0, .max = 10}, "",
      "Score when the soft entropy threshold is met (seed 000).");
    v("hard.entropy_max", c.hard.entropy_max, Range{.min = 0, .max = 20}, "",
      "Hard threshold: entropy (E) below this scores the hard weight when the soft one is missed (seed 000).");
    v("hard_weight.entropy", c.hard_weight.entropy, Range{.min = 0, .max = 10}, "",
      "Score when only the hard entropy threshold is met (seed 000).");
    v("score_threshold", c.score_threshold, Range{.min = 0, .max = 10}, "",
      "A region is wall-like when its texture score exceeds this (seed 000: 3.0 of 4.0).");
    v("min_span_fraction", c.min_span_fraction, Range{.min = 0, .max = 1}, "",
      "A wall-like region spans more than this share of the image (seed 000: Iw * Ih / 15).");
    v("min_mean_grey", c.min_mean_grey, Range{.min = 0, .max = 255}, "grey levels",
      "A wall-like region's mean grey level is above this (seed 000: 100 / 255).");
    v("normalise_exposure", c.normalise_exposure,
      "Judge the grey-level test as if the image's median grey were 128, as an auto-exposed camera (the seed's) "
      "delivers it: a dimly lit room's walls are not all below 100; false = the absolute 100 / 255.");
    v("levels", c.levels, Range{.min = 2, .max = 64}, "",
      "Grey levels of the co-occurrence matrix (8, as MATLAB's graycomatrix, which the seed's thresholds fit).");
}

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
    std::int32_t* area_ = nullptr;      // per label
    std::int64_t* grey_sum_ = nullptr;  // per label
    std::int16_t* slot_ = nullptr;      // per label: candidate index or -1
    std::uint8_t* wall_ = nullptr;      // per label
    std::uint32_t* glcm_ = nullptr;     // kMaxCandidates x levels x levels
    RegionTexture candidates_[kMaxCandidates];
};

}  // namespace roomsense::algo
