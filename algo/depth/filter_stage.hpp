// The filter stage: seed 000's iterative hysteresis filter and morphological reconstruction on the
// matcher's disparity (HysteresisFilter).
#pragma once

#include "algo/core/stage.hpp"
#include "algo/depth/hysteresis_filter.hpp"

namespace roomsense::algo {

class FilterStage final : public Stage {
public:
    FilterStage(const HysteresisConfig& cfg, StageSetup& setup, Arena& arena);
    void run(FrameContext& frame) override;
    void fields(const FrameContext& frame, FieldSink& sink) const override;
    void images(const FrameContext& frame, ImageSink& sink) const override;
    void facts(const FrameContext& frame, DescriptorFacts& facts) const override;

private:
    HysteresisFilter filter_;
    cv::Mat filtered_;
};

}  // namespace roomsense::algo
