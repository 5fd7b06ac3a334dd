// The texture stage: seed 000's texture analysis of each region (grey-level co-occurrence features
// against soft and hard thresholds, span and grey level; WallTexture) -> the wall-like mask.
#pragma once

#include "algo/core/stage.hpp"
#include "algo/image/texture.hpp"

namespace roomsense::algo {

class TextureStage final : public Stage {
public:
    TextureStage(const TextureConfig& cfg, StageSetup& setup, Arena& arena);
    void run(FrameContext& frame) override;
    void fields(const FrameContext& frame, FieldSink& sink) const override;
    void images(const FrameContext& frame, ImageSink& sink) const override;
    void facts(const FrameContext& frame, DescriptorFacts& facts) const override;

private:
    WallTexture texture_;
    cv::Mat wall_mask_;
};

}  // namespace roomsense::algo
