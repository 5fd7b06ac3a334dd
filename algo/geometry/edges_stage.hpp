// The edges stage: depth edges and their seed 002 classes (occluding front / back, convex, concave) on
// the dense disparity (DepthEdges), and the surface regions between them. Without a diffusion it
// works on the measured (filtered) disparity.
#pragma once

#include "algo/core/stage.hpp"
#include "algo/geometry/depth_edges.hpp"

namespace roomsense::algo {

class EdgesStage final : public Stage {
public:
    EdgesStage(const EdgesConfig& cfg, StageSetup& setup, Arena& arena);
    void run(FrameContext& frame) override;
    void fields(const FrameContext& frame, FieldSink& sink) const override;
    void images(const FrameContext& frame, ImageSink& sink) const override;

private:
    DepthEdges edges_;
    cv::Mat measured_px_, labels_, regions_;
};

}  // namespace roomsense::algo
