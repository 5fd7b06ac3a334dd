// The function stage: what the room is for (seed 000's rules, room_function.hpp) from the room model, its
// doors and the measured points' reach, and a guess for the space seen through each open doorway or
// boundary.
#pragma once

#include "algo/core/stage.hpp"
#include "algo/room/room_function.hpp"

namespace roomsense::algo {

class FunctionStage final : public Stage {
public:
    FunctionStage(const FunctionConfig& cfg, StageSetup& setup, Arena& arena);
    void run(FrameContext& frame) override;
    void fields(const FrameContext& frame, FieldSink& sink) const override;
    void facts(const FrameContext& frame, DescriptorFacts& facts) const override;

private:
    FunctionConfig cfg_;
    RectifiedGeometry geometry_;
    FunctionGatherer gatherer_;
};

}  // namespace roomsense::algo
