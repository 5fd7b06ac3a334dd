// The depth stage: the filtered disparity (x16) -> Z in mm along the left camera's optical axis
// (CV_16UC1, 0 = none), with the rectified geometry's focal length and baseline. Later stages that fit
// surfaces read metres from here rather than converting themselves.
#pragma once

#include "algo/core/stage.hpp"

namespace roomsense::algo {

class DepthStage final : public Stage {
public:
    DepthStage(StageSetup& setup, Arena& arena);
    void run(FrameContext& frame) override;

private:
    RectifiedGeometry geometry_;
    cv::Mat depth_mm_;
};

}  // namespace roomsense::algo
