#include "app/frame_budget.hpp"

#include <algorithm>
#include <cmath>

namespace roomsense::app {

FrameBudget::FrameBudget(const FrameBudgetOptions& options) : options_(options) {
    options_.max_level = std::clamp(options_.max_level, 0, kLevels - 1);
    options_.min_level = std::clamp(options_.min_level, 0, options_.max_level);
    level_ = options_.enabled ? options_.min_level : 0;
    options_.recover_frames = std::max(1, options_.recover_frames);
    hold_frames_ = options_.recover_frames;
}

algo::Degradation FrameBudget::degradation() const {
    algo::Degradation d;
    d.without_segmentation = level_ >= 1;
    d.without_filter = level_ >= 2;
    d.fewer_iterations = level_ >= 2;
    d.half_resolution_matching = level_ >= 3;
    return d;
}

double FrameBudget::allowance_ms() const { return level_ >= 4 ? 2 * options_.budget_ms : options_.budget_ms; }

void FrameBudget::change_level(int to) {
    left_level_ = level_;
    left_work_ms_ = level_frames_ > 0 ? level_work_ms_ : 0;
    lowered_ = to < level_;
    level_ = to;
    level_frames_ = 0;
    quiet_frames_ = 0;
}

// After a step down, tried on a steady load: the new level's work against the old one's is what the step
// costs. (A step up follows a late frame, a spike or a change of load: nothing to learn from it.)
void FrameBudget::learn_step_cost() {
    if (!lowered_ || left_work_ms_ <= 0 || level_frames_ == 0 || left_level_ >= 4) return;
    cost_ratio_[static_cast<std::size_t>(left_level_)] = std::clamp(level_work_ms_ / left_work_ms_, 1.0, 4.0);
    lowered_ = false;
}

void FrameBudget::after_frame(std::int64_t work_ns, bool skipped, bool measured) {
    ++frames_at_level_[static_cast<std::size_t>(level_)];
    if (skipped) {
        ++skipped_;
        processed_last_ = false;
        return;
    }
    processed_last_ = true;
    if (!options_.enabled || !measured) return;
    const double work_ms = static_cast<double>(work_ns) / 1e6;
    if (since_lowered_ >= 0) ++since_lowered_;
    level_work_ms_ = level_frames_ == 0 ? work_ms : 0.8 * level_work_ms_ + 0.2 * work_ms;
    ++level_frames_;
    if (level_frames_ == kLearnFrames) learn_step_cost();

    if (work_ms > allowance_ms()) {
        quiet_frames_ = 0;
        // Down too early: wait longer before the next try.
        if (since_lowered_ >= 0 && since_lowered_ <= options_.recover_frames)
            hold_frames_ = std::min(16 * options_.recover_frames, 2 * hold_frames_);
        since_lowered_ = -1;
        // A late frame raises the level when the level's recent mean is near the budget too (a load that
        // has grown, not one spike of a comfortable one); into frame skipping only when the mean is over
        // it: skipping halves what the robot sees.
        const bool into_skipping = level_ + 1 >= 4;
        const double mean_needed_ms = (into_skipping ? 1.0 : kRaiseMeanRatio) * options_.budget_ms;
        if (level_ < options_.max_level && level_work_ms_ > mean_needed_ms) {
            learn_step_cost();  // a step down that failed at once still says what it cost
            change_level(level_ + 1);
            ++raises_;
        }
        return;
    }
    // A long time at a level without a miss: the load has changed; back to the normal wait.
    if (since_lowered_ > 4 * hold_frames_) hold_frames_ = options_.recover_frames;
    if (level_ <= options_.min_level) return;
    // Quiet: what this frame would have cost one level down fits under recover_ratio of the budget. From
    // level 4 the level below runs the same stages in one frame period (a margin of 0.9); below it, by
    // the step's learned cost (1 until a step down was tried: no saving assumed).
    const double ratio = level_ >= 4 ? 1.0 : cost_ratio_[static_cast<std::size_t>(level_)];
    const double quiet_ms = (level_ >= 4 ? kSkipRecoverRatio : options_.recover_ratio) * options_.budget_ms;
    if (work_ms * ratio > quiet_ms) {
        quiet_frames_ = 0;
        return;
    }
    if (++quiet_frames_ >= hold_frames_) {
        change_level(level_ - 1);
        ++lowers_;
        since_lowered_ = 0;
    }
}

}  // namespace roomsense::app
