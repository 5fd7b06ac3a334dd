#include "algo/room/function_stage.hpp"

namespace roomsense::algo {

FunctionStage::FunctionStage(const FunctionConfig& cfg, StageSetup& setup, Arena&) : cfg_(cfg), geometry_(setup.geometry) {}

void FunctionStage::run(FrameContext& frame) {
    frame.function_ran = false;
    frame.function = RoomFunction{};
    frame.function_evidence = RoomEvidence{};
    for (auto& b : frame.beyond) b = RoomFunction{};
    for (double& d : frame.beyond_depth_m) d = -1;
    if (!frame.room_built) return;
    frame.function_ran = true;
    if (!frame.room.found) return;
    // The room's reach where no wall is known: the fuse stage's (over the sequence), else this frame's points.
    double reach_lower_m[4];
    if (frame.fused) {
        for (int k = 0; k < 4; ++k) reach_lower_m[k] = frame.room_reach_m[k];
    } else {
        gatherer_.reach(frame.room, geometry_, frame.depth_mm, frame.labels, cfg_.reach_quantile, reach_lower_m);
    }
    frame.function_evidence = room_evidence(frame.room, frame.doors, reach_lower_m);
    frame.function = classify_room(frame.function_evidence, cfg_);
    for (int i = 0; i < frame.doors.count; ++i) {
        const Door& d = frame.doors.doors[i];
        if (d.state == DoorState::closed) continue;
        frame.beyond_depth_m[i] =
            gatherer_.beyond_depth(frame.room, d, geometry_, frame.depth_mm, frame.labels, cfg_.reach_quantile);
        frame.beyond[i] = guess_beyond(frame.function.type, d, frame.beyond_depth_m[i], cfg_);
    }
}

void FunctionStage::fields(const FrameContext& frame, FieldSink& sink) const {
    if (!frame.function_ran) return;
    const RoomFunction& f = frame.function;
    const RoomEvidence& e = frame.function_evidence;
    sink.object("room");
    sink.text("type", room_type_name(f.type));
    sink.number("type_conf", f.confidence, 2);
    // What it was decided on: the rule, the room's extent along its two axes (closed: both walls seen,
    // else a lower bound), the area (a lower bound unless both are closed) and the openings counted.
    sink.object("function");
    sink.text("rule", function_rule_name(f.rule));
    sink.text("guess", room_type_name(f.guess));
    const double extent[2] = {e.extent_m[0], e.extent_m[1]};
    sink.numbers("extent_m", extent, 2, 2);
    sink.flag("extent0_closed", e.extent_closed[0]);
    sink.flag("extent1_closed", e.extent_closed[1]);
    sink.number("area_m2", e.area_m2, 2);
    sink.count("doors", e.open_doors + e.closed_doors);
    sink.count("open_boundaries", e.boundaries);
}

void FunctionStage::facts(const FrameContext& frame, DescriptorFacts& facts) const {
    if (!frame.function_ran) return;
    facts.function = &frame.function;
    facts.beyond = frame.beyond;
}

}  // namespace roomsense::algo
