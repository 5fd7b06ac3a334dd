// The reflectance stage: seed 000's colour pre-processing on the rectified left image: bilateral
// filter, log-intensity gradients classified as reflectance or shading, chromaticity (ReflectanceGradients).
#pragma once

#include "algo/core/stage.hpp"
#include "algo/image/reflectance.hpp"

namespace roomsense::algo {

class ReflectanceStage final : public Stage {
public:
    ReflectanceStage(const ReflectanceConfig& cfg, StageSetup& setup, Arena& arena);
    void run(FrameContext& frame) override;
    void fields(const FrameContext& frame, FieldSink& sink) const override;

private:
    ReflectanceGradients reflectance_;
};

}  // namespace roomsense::algo
