// The planes stage: the frame's planar surfaces (PlaneSegmentation: cells of measured disparity grown
// into surfaces, merged where coplanar, each fitted by IRLS on inverse depth).
#pragma once

#include "algo/core/stage.hpp"
#include "algo/geometry/plane_segmentation.hpp"

namespace roomsense::algo {

class PlanesStage final : public Stage {
public:
    PlanesStage(const PlanesConfig& cfg, StageSetup& setup, Arena& arena);
    void run(FrameContext& frame) override;
    void fields(const FrameContext& frame, FieldSink& sink) const override;
    void images(const FrameContext& frame, ImageSink& sink) const override;

private:
    PlaneSegmentation segmentation_;
    cv::Mat plane_ids_;  // the cells' planes at pixel size, for --dump
};

}  // namespace roomsense::algo
