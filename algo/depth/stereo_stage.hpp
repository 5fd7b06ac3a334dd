// The stereo stage: rectified grey pair -> disparity (x16) and confidence (StereoMatcher). On the first
// frames it also matches the pair with the views exchanged, to tell a swapped camera (PairCheck). On a
// frame the frame budget degrades to half-resolution matching, the pair is matched at half size (half
// the disparities, a quarter of the pixels) and the disparity scaled back up (nearest, values x2).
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
    void match_at_half_size(FrameContext& frame);
    StereoMatcher matcher_;
    StereoMatcher half_matcher_;
    cv::Mat disparity_, confidence_, swapped_disparity_, swapped_confidence_;
    cv::Mat half_left_, half_right_, half_disparity_, half_confidence_;
    int pair_checks_left_ = 30;  // frames the check may take to decide
};

}  // namespace roomsense::algo
