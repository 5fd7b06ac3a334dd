// The rectify stage: the camera's pair -> rectified left (its own format and grey) and right (grey),
// with the Rectifier's maps; it gives the later stages the rectified geometry (StageSetup::geometry).
#pragma once

#include "algo/core/stage.hpp"
#include "algo/depth/rectifier.hpp"

namespace roomsense::algo {

class RectifyStage final : public Stage {
public:
    // Throws std::invalid_argument for images other than 8-bit grey or BGR.
    RectifyStage(const RectifierConfig& cfg, StageSetup& setup, Arena& arena);
    void run(FrameContext& frame) override;
    void images(const FrameContext& frame, ImageSink& sink) const override;

private:
    Rectifier rectifier_;
    int left_type_, right_type_;
    cv::Mat left_, left_gray_, right_gray_, right_gray_raw_;
};

}  // namespace roomsense::algo
