// FrameBudget: keeps the loop inside budget_ms by shedding work in a fixed order, and takes it back when
// there is room again. The levels, each adding to the one before (docs/design.md, "The frame budget"):
//   0  the whole pipeline
//   1  no segmentation: reflectance, segment and texture do not run; diffuse uses its Sobel region map
//   2  no hysteresis filter, fewer diffusion iterations (diffusion.degraded_max_iterations)
//   3  half-resolution matching
//   4  every other frame skipped (counted): a processed frame has two frame periods
// A frame whose work is over the budget (at level 4: over twice the budget) raises the level at once
// when the level's recent mean work (an exponential mean, restarted at each change) is over 0.8 of the
// budget too: a load that has grown, not one spike of a comfortable one. Into level 4 only when that
// mean is over the budget (skipping frames halves what the robot sees). The level comes down one step after
// degrade.recover_frames processed frames in a row whose work, scaled by what the step down costs
// (learned from the last step down tried from this level), is under recover_ratio of the budget (from level 4, whose processed frames run level 3's stages: their work under 0.9 of it); coming down and missing again within that many frames doubles the wait before the next
// try (up to 16x), so a load that sits between two levels costs a miss now and then, not every other
// frame. Deterministic: the level depends only on the frames' measured work. The loop does not count the
// first telemetry.warmup_frames frames (cold caches) nor invalid ones.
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
    int min_level = 0;  // never below: a board that always runs degraded (and measuring a level)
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
    void change_level(int to);
    void learn_step_cost();

    FrameBudgetOptions options_;
    int level_ = 0;
    bool processed_last_ = false;
    int quiet_frames_ = 0;    // processed frames in a row under recover_ratio of the allowance
    int hold_frames_ = 0;     // quiet frames needed before coming down a level
    int since_lowered_ = -1;  // processed frames since the level last came down (-1: never)
    double level_work_ms_ = 0;  // the current level's recent work (exponential mean)
    int level_frames_ = 0;      // measured frames at the current level
    int left_level_ = 0;        // the level before the last change, and its recent work then
    double left_work_ms_ = 0;
    bool lowered_ = false;      // the last change was a step down, its cost not yet learned
    // cost_ratio_[L]: work at level L - 1 over work at level L under the same load, learned from each step
    // down from L; 1 until then.
    std::array<double, kLevels> cost_ratio_{1, 1, 1, 1, 1};
    static constexpr double kSkipRecoverRatio = 0.9;
    static constexpr double kRaiseMeanRatio = 0.8;
    static constexpr int kLearnFrames = 5;
    std::array<std::uint64_t, kLevels> frames_at_level_{};
    std::uint64_t skipped_ = 0, raises_ = 0, lowers_ = 0;
};

}  // namespace roomsense::app
