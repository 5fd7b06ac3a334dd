// The doors stage: open doorways, open boundaries and closed doors on the room's walls (DoorFinder),
// and the pixel labels refined with them (4: seen through an opening, 5: closed door).
#pragma once

#include "algo/core/stage.hpp"
#include "algo/room/doors.hpp"

namespace roomsense::algo {

class DoorsStage final : public Stage {
public:
    DoorsStage(const RoomConfig& room_cfg, const DoorsConfig& cfg, StageSetup& setup, Arena& arena);
    void run(FrameContext& frame) override;
    void fields(const FrameContext& frame, FieldSink& sink) const override;
    void images(const FrameContext& frame, ImageSink& sink) const override;
    void facts(const FrameContext& frame, DescriptorFacts& facts) const override;

private:
    DoorFinder finder_;
    RectifiedGeometry geometry_;
    cv::Mat labels_, wall_mask_;
    cv::Mat grids_;  // the walls' grids side by side, for --dump
    DoorList found_;  // this frame's own doors, on its grids (frame.doors may become the fused room's)
};

}  // namespace roomsense::algo
