#include "algo/room/fuse_stage.hpp"

#include <cmath>

namespace roomsense::algo {

FuseStage::FuseStage(const FuseConfig& cfg, const FunctionConfig& function_cfg, StageSetup& setup, Arena&)
    : map_(cfg), reach_quantile_(function_cfg.reach_quantile), geometry_(setup.geometry) {}

void FuseStage::run(FrameContext& frame) {
    frame.fused = false;
    frame.room_map = nullptr;
    if (!frame.room_built) return;
    map_.update(frame.room, frame.doors, frame.odometry, frames_++);
    // The points' reach: along the map's four directions where the frame was placed (the room holds every
    // point of it seen); along the frame's own only where it hands back its own room (write()).
    double reach_m[4];
    if (map_.placed()) {
        RoomModel axes;  // no walls: the reach along all four
        for (int j = 0; j < 4; ++j) axes.directions[j] = map_.direction_in_camera(j);
        gatherer_.reach(axes, geometry_, frame.depth_mm, frame.labels, reach_quantile_, reach_m);
        map_.add_reach(reach_m);
    }
    if (!map_.hands_back_fused())
        gatherer_.reach(frame.room, geometry_, frame.depth_mm, frame.labels, reach_quantile_, reach_m);
    map_.write(frame.room, frame.doors, reach_m, geometry_, fused_room_, fused_doors_, frame.room_reach_m);
    frame.room = fused_room_;
    frame.doors = fused_doors_;
    frame.fused = true;
    frame.room_map = &map_;
}

void FuseStage::fields(const FrameContext& frame, FieldSink& sink) const {
    if (!frame.fused) return;
    const MapStats& s = map_.stats();
    const MapPose& p = map_.pose();
    sink.object("room");
    sink.count("frames_fused", s.frames_fused);
    // How the frame went into the room: registered (merged), placed by odometry only, or neither (and why);
    // where the camera is in the room's frame; what the map holds.
    sink.object("fuse");
    sink.flag("registered", p.registered);
    sink.flag("predicted", p.predicted);
    if (!p.registered) sink.text("reason", p.reason);
    sink.count("room_id", s.room_id);
    sink.count("rooms", s.rooms);
    const double position[3] = {p.position[0], p.position[1], p.position[2]};
    sink.numbers("position_m", position, 3, 3);
    constexpr double kDeg = 180 / 3.14159265358979323846;
    sink.number("heading_deg", p.heading_rad * kDeg, 2);
    sink.number("heading_sigma_deg", std::sqrt(p.heading_var_rad2) * kDeg, 2);
    if (p.registered) sink.number("heading_innovation_deg", p.innovation_rad * kDeg, 2);
    sink.flag("odometry", frame.odometry.valid);
    sink.count("walls_kept", s.walls_kept);
    sink.count("doors_kept", s.doors_kept);
    sink.count("walls_dropped", s.walls_dropped);
    sink.count("doors_dropped", s.doors_dropped);
    sink.count("unregistered", s.unregistered);
    sink.count("restarts", s.restarts);
}

}  // namespace roomsense::algo
