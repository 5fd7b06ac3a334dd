// The stereo stage: rectified grey pair -> disparity (x16) and confidence (StereoMatcher). On the first
// frames it also matches the pair with the views exchanged, to tell a swapped camera (PairCheck).
#pragma once

#include "algo/core/stage.hpp"
#include "algo/depth/stereo_matcher.hpp"

namespace roomsense::algo {

// Pixels with a disparity (> 0) in a x16 map.
int count_disparities(const cv::Mat& disparity);

class StereoStage final : public Stage {
public:
    StereoStage(const StereoMatcherConfig& cfg, StageSetup& setup, Arena& arena);
    void run(FrameContext& frame) override;
    void fields(const FrameContext& frame, FieldSink& sink) const override;
    void images(const FrameContext& frame, ImageSink& sink) const override;
    void facts(const FrameContext& frame, DescriptorFacts& facts) const override;

private:
    void check_pair(FrameContext& frame);
    StereoMatcher matcher_;
    cv::Mat disparity_, confidence_, swapped_disparity_, swapped_confidence_;
    int pair_checks_left_ = 30;  // frames the check may take to decide
};

}  // namespace roomsense::algo
