#include "app/pipeline.hpp"

#include "hal/clock.hpp"

#include <cstdio>
#include <cstring>

namespace roomsense::app {

algo::StereoRig to_rig(const hal::StereoCalibration& c) {
    algo::StereoRig rig;
    rig.image_size = c.image_size;
    rig.K_left = c.M1;
    rig.K_right = c.M2;
    rig.dist_left = c.D1;
    rig.dist_right = c.D2;
    rig.R = c.R;
    rig.T = c.T;
    rig.has_rectification = c.has_rectification;
    rig.R1 = c.R1;
    rig.R2 = c.R2;
    rig.P1 = c.P1;
    rig.P2 = c.P2;
    return rig;
}

Pipeline::Pipeline(const Config& cfg, const hal::StereoCalibration& calib, cv::Size frame_size, int left_type,
                   int right_type)
    : arena_(static_cast<std::size_t>(cfg.memory.arena_mb) << 20, "memory.arena_mb"),
      scratch_fill_(cfg.memory.scratch_fill) {
    setup_.frame_size = frame_size;
    setup_.left_type = left_type;
    setup_.right_type = right_type;
    setup_.rig = to_rig(calib);
    const auto table = stage_table();
    for (std::size_t i = 0; i < table.size(); ++i) {
        const StageEntry& e = table[i];
        if (e.make == nullptr || (e.enabled != nullptr && !e.enabled(cfg))) continue;
        // Each stage's scratch (what only its run() reads) starts at the shared region's start: the
        // region is as large as the largest stage's, not their sum.
        arena_.begin_scratch();
        stages_[i] = e.make(cfg, setup_, arena_);
        arena_.end_scratch();
    }
    arena_.trim();  // the arena is what the stages claimed, no more (docs/design.md, memory)
    hal::StereoFrame blank;
    blank.valid = true;
    blank.left = cv::Mat::zeros(frame_size, left_type);
    blank.right = cv::Mat::zeros(frame_size, right_type);
    const auto scratch = std::make_unique<Telemetry>();
    // The degraded paths (the half-size matcher, ...) make their library buffers on a blank pair too:
    // the first degraded frame, however late, takes no heap memory.
    if (cfg.degrade.mode != "off") process(blank, *scratch, algo::Degradation{true, true, true, true});
    if (cfg.realtime.warm_start) {
        arena_.touch_used();  // the first frame's page faults, taken here
        // One blank pair through every stage at start-up: the libraries' own buffers (the matcher's, the
        // speckle filter's) are made now, so the first real frame costs what a later one does. No stage
        // keeps what it saw (a blank pair decides nothing, not even the exchanged-views check).
        process(blank, *scratch);
    }
    frame_.valid = false;
}

const FrameContext& Pipeline::skip(const char* reason) {
    frame_.valid = false;
    std::snprintf(frame_.reason, sizeof frame_.reason, "%s", reason);
    return frame_;
}

const FrameContext& Pipeline::process(const hal::StereoFrame& frame, Telemetry& telemetry,
                                      const algo::Degradation& degradation) {
    frame_.valid = frame.valid;
    std::memcpy(frame_.reason, frame.reason, sizeof frame_.reason);
    if (!frame.valid) return frame_;
    frame_.degradation = degradation;
    // What a shed stage would have written reads as "did not run" (the stages after it check these).
    frame_.segmented = false;
    frame_.left = frame.left;
    frame_.right = frame.right;
    frame_.odometry = algo::OdometryPose{frame.odometry.valid, frame.odometry.x_m, frame.odometry.y_m, frame.odometry.yaw_rad};
    const auto table = stage_table();
    for (std::size_t i = 0; i < stages_.size(); ++i) {
        ran_[i] = false;
        if (!stages_[i] || (table[i].shed != nullptr && table[i].shed(degradation))) continue;
        ran_[i] = true;
        if (scratch_fill_ >= 0) arena_.fill_scratch(static_cast<std::uint8_t>(scratch_fill_));
        const std::int64_t start_ns = hal::monotonic_ns();
        stages_[i]->run(frame_);
        telemetry.record(i, hal::monotonic_ns() - start_ns);
    }
    // What is read after the frame (fields, images, facts) must not be scratch either.
    if (scratch_fill_ >= 0) arena_.fill_scratch(static_cast<std::uint8_t>(scratch_fill_));
    return frame_;
}

void Pipeline::fields(algo::FieldSink& sink) const {
    if (!frame_.valid) return;
    for (std::size_t i = 0; i < stages_.size(); ++i)
        if (ran_[i]) stages_[i]->fields(frame_, sink);
}

void Pipeline::images(algo::ImageSink& sink) const {
    if (!frame_.valid) return;
    for (std::size_t i = 0; i < stages_.size(); ++i)
        if (ran_[i]) stages_[i]->images(frame_, sink);
}

algo::DescriptorFacts Pipeline::facts() const {
    algo::DescriptorFacts f;
    if (!frame_.valid) return f;
    for (std::size_t i = 0; i < stages_.size(); ++i)
        if (ran_[i]) stages_[i]->facts(frame_, f);
    return f;
}

}  // namespace roomsense::app
