// The fuse stage: the room over the sequence (RoomMap). Each frame's room model and doors are registered
// against the map and merged; the frame's room and doors become the fused room's, in the frame's camera
// frame, for the stages after it, the JSON and the descriptor. The labels stay the frame's own.
#pragma once

#include "algo/core/stage.hpp"
#include "algo/room/room_function.hpp"
#include "algo/room/room_map.hpp"

namespace roomsense::algo {

class FuseStage final : public Stage {
public:
    FuseStage(const FuseConfig& cfg, const FunctionConfig& function_cfg, StageSetup& setup, Arena& arena);
    void run(FrameContext& frame) override;
    void fields(const FrameContext& frame, FieldSink& sink) const override;

private:
    RoomMap map_;
    FunctionGatherer gatherer_;
    double reach_quantile_;
    RectifiedGeometry geometry_;
    RoomModel fused_room_;
    DoorList fused_doors_;
    std::uint64_t frames_ = 0;
};

}  // namespace roomsense::algo
