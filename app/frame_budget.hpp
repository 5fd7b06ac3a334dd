// FrameBudget: keeps the loop inside budget_ms by shedding work in a fixed order, and takes it back when
// there is room again. The levels, each adding to the one before (docs/design.md, "The frame budget"):
//   0  the whole pipeline
//   1  no hysteresis filter, fewer diffusion iterations (diffusion.degraded_max_iterations)
//   2  no segmentation: reflectance, segment and texture do not run; diffuse uses its Sobel region map
//   3  half-resolution matching
//   4  every other frame skipped (counted): a processed frame has two frame periods
// A frame whose work is over the budget (at level 4: over twice the budget) raises the level at once.
// The level comes down one step after degrade.recover_frames processed frames in a row under
// recover_ratio of the budget; coming down and missing again within that many frames doubles the wait before the next
// try (up to 16x), so a load that sits between two levels costs a miss now and then, not every other
// frame. Deterministic: the level depends only on the frames' measured work.
#pragma once

#include "algo/core/frame_context.hpp"

#include <array>
#include <cstdint>

namespace roomsense::app {

struct FrameBudgetOptions {
    bool enabled = false;
    double budget_ms = 100;
    double recover_ratio = 0.7;
    int recover_frames = 30;
    int max_level = 4;
};

class FrameBudget {
public:
    static constexpr int kLevels = 5;

    explicit FrameBudget(const FrameBudgetOptions& options);

    int level() const { return level_; }
    // What the stages shed at the current level.
    algo::Degradation degradation() const;
    // Level 4: this frame is not processed (every other frame).
    bool skip_this_frame() const { return level_ >= 4 && processed_last_; }
    // The budget this frame's work is held against (twice the budget at level 4).
    double allowance_ms() const;

    // After each frame: its work, whether it was skipped, whether it was a measure of the load (a valid,
    // processed frame; an invalid one from the camera says nothing); moves the level.
    void after_frame(std::int64_t work_ns, bool skipped, bool measured);

    const std::array<std::uint64_t, kLevels>& frames_at_level() const { return frames_at_level_; }
    std::uint64_t skipped() const { return skipped_; }
    std::uint64_t raises() const { return raises_; }
    std::uint64_t lowers() const { return lowers_; }

private:
    FrameBudgetOptions options_;
    int level_ = 0;
    bool processed_last_ = false;
    int quiet_frames_ = 0;    // processed frames in a row under recover_ratio of the allowance
    int hold_frames_ = 0;     // quiet frames needed before coming down a level
    int since_lowered_ = -1;  // processed frames since the level last came down (-1: never)
    std::array<std::uint64_t, kLevels> frames_at_level_{};
    std::uint64_t skipped_ = 0, raises_ = 0, lowers_ = 0;
};

}  // namespace roomsense::app
