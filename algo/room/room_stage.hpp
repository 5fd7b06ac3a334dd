// The room stage: the cuboid room model from the frame's planes (RoomBuilder: floor, up, Manhattan
// frame, a wall per direction, dimensions, the camera's height, pitch and roll) and every pixel's class.
#pragma once

#include "algo/core/stage.hpp"
#include "algo/room/room_model.hpp"

namespace roomsense::algo {

class RoomStage final : public Stage {
public:
    RoomStage(const RoomConfig& cfg, StageSetup& setup, Arena& arena);
    void run(FrameContext& frame) override;
    void fields(const FrameContext& frame, FieldSink& sink) const override;
    void images(const FrameContext& frame, ImageSink& sink) const override;
    void facts(const FrameContext& frame, DescriptorFacts& facts) const override;

private:
    RoomBuilder builder_;
    RectifiedGeometry geometry_;
    cv::Mat labels_;
    int cells_total_ = 0;
};

}  // namespace roomsense::algo
