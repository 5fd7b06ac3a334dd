// The segment stage: regions of the rectified left image by merging along reflectance steps
// (Segmenter): a coarse map for the texture step and a fine one for the diffusion.
#pragma once

#include "algo/core/stage.hpp"
#include "algo/image/segmenter.hpp"

namespace roomsense::algo {

class SegmentStage final : public Stage {
public:
    SegmentStage(const SegmenterConfig& cfg, StageSetup& setup, Arena& arena);
    void run(FrameContext& frame) override;
    void fields(const FrameContext& frame, FieldSink& sink) const override;
    void images(const FrameContext& frame, ImageSink& sink) const override;

private:
    Segmenter segmenter_;
    cv::Mat regions_, fine_regions_;
};

}  // namespace roomsense::algo
