// The frame budget's controller (app/frame_budget): the order of the levels, raising on a miss,
// coming down after quiet frames, the backoff after a try that missed, skipping at level 4.
#include "app/frame_budget.hpp"

#include <gtest/gtest.h>

namespace {

using roomsense::app::FrameBudget;
using roomsense::app::FrameBudgetOptions;

constexpr std::int64_t kMs = 1'000'000;

FrameBudgetOptions options() {
    FrameBudgetOptions o;
    o.enabled = true;
    o.budget_ms = 100;
    o.recover_ratio = 0.7;
    o.recover_frames = 10;
    return o;
}

// Runs frames of `work_ms` until the level changes or `frames` have run; returns how many ran.
int run(FrameBudget& b, double work_ms, int frames) {
    const int start = b.level();
    for (int k = 1; k <= frames; ++k) {
        const bool skip = b.skip_this_frame();
        b.after_frame(skip ? 0 : static_cast<std::int64_t>(work_ms * kMs), skip, !skip);
        if (b.level() != start) return k;
    }
    return frames;
}

}  // namespace

TEST(FrameBudget, TheLevelsShedWorkInTheDocumentedOrder) {
    FrameBudget b(options());
    EXPECT_EQ(b.level(), 0);
    auto d = b.degradation();
    EXPECT_FALSE(d.without_filter || d.fewer_iterations || d.without_segmentation || d.half_resolution_matching);
    // {no segmentation, no filter and fewer iterations, half-resolution matching}
    const bool expected[4][3] = {{true, false, false}, {true, true, false}, {true, true, true}, {true, true, true}};
    for (int level = 1; level <= 4; ++level) {
        b.after_frame(150 * kMs, false, true);  // each miss raises one level
        ASSERT_EQ(b.level(), level);
        d = b.degradation();
        EXPECT_EQ(d.without_segmentation, expected[level - 1][0]);
        EXPECT_EQ(d.without_filter, expected[level - 1][1]);
        EXPECT_EQ(d.fewer_iterations, expected[level - 1][1]);
        EXPECT_EQ(d.half_resolution_matching, expected[level - 1][2]);
    }
    b.after_frame(500 * kMs, false, true);
    EXPECT_EQ(b.level(), 4) << "no level past the last";
}

TEST(FrameBudget, OnlyLevelFourSkipsAndItSkipsEveryOtherFrame) {
    FrameBudget b(options());
    for (int k = 0; k < 3; ++k) b.after_frame(150 * kMs, false, true);
    EXPECT_EQ(b.level(), 3);
    EXPECT_FALSE(b.skip_this_frame());
    b.after_frame(150 * kMs, false, true);
    ASSERT_EQ(b.level(), 4);
    EXPECT_DOUBLE_EQ(b.allowance_ms(), 200.0) << "a processed frame has two frame periods";
    int skipped = 0;
    for (int k = 0; k < 10; ++k) {
        const bool skip = b.skip_this_frame();
        skipped += skip;
        b.after_frame(skip ? 0 : 150 * kMs, skip, !skip);  // 150 ms fits twice the budget
    }
    EXPECT_EQ(skipped, 5);
    EXPECT_EQ(b.skipped(), 5u);
    EXPECT_EQ(b.level(), 4);
}

TEST(FrameBudget, QuietFramesBringTheLevelBackOneStepAtATime) {
    FrameBudget b(options());
    b.after_frame(150 * kMs, false, true);
    b.after_frame(150 * kMs, false, true);
    ASSERT_EQ(b.level(), 2);
    EXPECT_EQ(run(b, 80, 50), 50) << "80 ms is within the budget but not under 70 %: the level stays";
    EXPECT_EQ(b.level(), 2);
    EXPECT_EQ(run(b, 50, 50), 10);
    EXPECT_EQ(b.level(), 1);
    EXPECT_EQ(run(b, 50, 50), 10);
    EXPECT_EQ(b.level(), 0);
    EXPECT_EQ(b.lowers(), 2u);
}

TEST(FrameBudget, ATryThatMissesTeachesWhatTheStepCostsAndDoublesTheWait) {
    FrameBudget b(options());
    b.after_frame(150 * kMs, false, true);
    ASSERT_EQ(b.level(), 1);
    // Quiet at level 1 (60 ms): down after 10 frames, not knowing yet what level 0 costs.
    EXPECT_EQ(run(b, 60, 100), 10);
    EXPECT_EQ(b.level(), 0);
    EXPECT_EQ(run(b, 101, 5), 1) << "level 0 costs 101 ms: a miss, back up";
    EXPECT_EQ(b.level(), 1);
    // Now it knows the step costs 101/60: at 60 ms, level 0 would miss again; it stays.
    EXPECT_EQ(run(b, 60, 100), 100);
    EXPECT_EQ(b.level(), 1);
    // A lighter load (40 ms, level 0 about 67 ms): it tries again, after twice the wait.
    EXPECT_EQ(run(b, 40, 100), 20);
    EXPECT_EQ(b.level(), 0);
}

TEST(FrameBudget, InvalidFramesAndADisabledBudgetMoveNothing) {
    FrameBudget b(options());
    b.after_frame(0, false, false);
    b.after_frame(500 * kMs, false, false);  // an invalid frame's time says nothing about the load
    EXPECT_EQ(b.level(), 0);
    FrameBudgetOptions off = options();
    off.enabled = false;
    FrameBudget disabled(off);
    for (int k = 0; k < 5; ++k) disabled.after_frame(500 * kMs, false, true);
    EXPECT_EQ(disabled.level(), 0);
    EXPECT_EQ(disabled.frames_at_level()[0], 5u);
}

TEST(FrameBudget, MaxLevelCapsTheShedding) {
    FrameBudgetOptions o = options();
    o.max_level = 2;
    FrameBudget b(o);
    for (int k = 0; k < 5; ++k) b.after_frame(500 * kMs, false, true);
    EXPECT_EQ(b.level(), 2);
    EXPECT_FALSE(b.skip_this_frame());
}

TEST(FrameBudget, SkippingNeedsASustainedOverloadAndEndsWhenLevelThreeFits) {
    FrameBudget b(options());
    for (int k = 0; k < 3; ++k) b.after_frame(150 * kMs, false, true);
    ASSERT_EQ(b.level(), 3);
    for (int k = 0; k < 20; ++k) b.after_frame(80 * kMs, false, true);
    b.after_frame(130 * kMs, false, true);  // one late frame in a load level 3 carries
    EXPECT_EQ(b.level(), 3) << "one late frame does not start skipping";
    for (int k = 0; k < 5 && b.level() == 3; ++k) b.after_frame(130 * kMs, false, true);
    EXPECT_EQ(b.level(), 4) << "a sustained overload does";
    // Level 4's processed frames run level 3's stages: 85 ms fits one period with a margin.
    EXPECT_EQ(run(b, 85, 100), 20) << "10 processed frames (and 10 skipped) under 0.9 of the budget";
    EXPECT_EQ(b.level(), 3);
}

TEST(FrameBudget, MinLevelIsWhereItStartsAndTheFloorItComesBackTo) {
    FrameBudgetOptions o = options();
    o.min_level = 2;
    FrameBudget b(o);
    EXPECT_EQ(b.level(), 2);
    EXPECT_TRUE(b.degradation().without_filter);
    b.after_frame(150 * kMs, false, true);
    EXPECT_EQ(b.level(), 3);
    EXPECT_EQ(run(b, 10, 100), 10);
    EXPECT_EQ(b.level(), 2);
    EXPECT_EQ(run(b, 10, 100), 100) << "not below min_level";
}

TEST(FrameBudget, OneSpikeOfAComfortableLoadRaisesNothing) {
    FrameBudget b(options());
    for (int k = 0; k < 20; ++k) b.after_frame(60 * kMs, false, true);
    b.after_frame(130 * kMs, false, true);  // the mean goes to about 74 ms: under 0.8 of the budget
    EXPECT_EQ(b.level(), 0);
    b.after_frame(130 * kMs, false, true);  // two in a row: the load has grown
    EXPECT_EQ(b.level(), 1);
}
