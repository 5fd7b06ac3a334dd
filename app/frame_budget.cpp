#include "app/frame_budget.hpp"

#include <algorithm>

namespace roomsense::app {

FrameBudget::FrameBudget(const FrameBudgetOptions& options) : options_(options) {
    options_.max_level = std::clamp(options_.max_level, 0, kLevels - 1);
    options_.recover_frames = std::max(1, options_.recover_frames);
    hold_frames_ = options_.recover_frames;
}

algo::Degradation FrameBudget::degradation() const {
    algo::Degradation d;
    d.without_filter = level_ >= 1;
    d.fewer_iterations = level_ >= 1;
    d.without_segmentation = level_ >= 2;
    d.half_resolution_matching = level_ >= 3;
    return d;
}

double FrameBudget::allowance_ms() const { return level_ >= 4 ? 2 * options_.budget_ms : options_.budget_ms; }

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
    const double allowance = allowance_ms();
    if (since_lowered_ >= 0) ++since_lowered_;
    if (work_ms > allowance) {
        quiet_frames_ = 0;
        // Down too early: wait longer before the next try.
        if (since_lowered_ >= 0 && since_lowered_ <= options_.recover_frames)
            hold_frames_ = std::min(16 * options_.recover_frames, 2 * hold_frames_);
        since_lowered_ = -1;
        if (level_ < options_.max_level) {
            ++level_;
            ++raises_;
        }
        return;
    }
    // A long time at a level without a miss: the load has changed; back to the normal wait.
    if (since_lowered_ > 4 * hold_frames_) hold_frames_ = options_.recover_frames;
    // Quiet against the budget of the level below (the plain budget even from level 4).
    if (work_ms > options_.recover_ratio * options_.budget_ms) {
        quiet_frames_ = 0;
        return;
    }
    if (++quiet_frames_ >= hold_frames_ && level_ > 0) {
        --level_;
        ++lowers_;
        quiet_frames_ = 0;
        since_lowered_ = 0;
    }
}

}  // namespace roomsense::app
