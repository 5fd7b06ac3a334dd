#include "hal/source/sim/sim_source.hpp"
#include "hal/format.hpp"

#include <cstdio>

namespace roomsense::hal::sim {

SimSource::SimSource(const SimOptions& options)
    : camera_(options),
      calibration_(camera_.calibration()),
      left_(options.height, options.width, CV_8UC3),
      right_(options.height, options.width, CV_8UC3),
      pose_(camera_.pose(0)) {
    odometry_.valid = true;
    const Scene& s = camera_.scene();
    description_ =
        format_text("simulated camera, seed %u: %s %.1fx%.1fx%.2f m, %zu openings, %s, %s, %dx%d, baseline %.3f m",
                    options.scene.seed, s.kind.c_str(), s.width_m, s.depth_m, s.height_m, s.openings.size(),
                    s.dim ? "dim" : "normal light", options.trajectory ? "moving" : "static", options.width,
                    options.height, options.baseline_m);
}

NextResult SimSource::next(StereoFrame& frame) {
    // The pose of frame k follows from the start pose by k steps of the drive (deterministic), kept
    // incrementally so a long run costs one step per frame.
    camera_.render_frame_at(pose_, frame_, left_, right_, nullptr);
    frame.odometry = camera_.options().odometry ? odometry_ : Odometry{};
    const Pose next_pose = camera_.advance(pose_, frame_);
    odometry_ = camera_.odometry_step(pose_, next_pose, frame_, odometry_);
    pose_ = next_pose;
    frame.left = left_;
    frame.right = right_;
    frame.t_ns = frame_ * camera_.options().frame_period_ns;
    frame.skew_ns = 0;
    frame.sequence = static_cast<std::uint64_t>(frame_);
    frame.valid = true;
    frame.reason[0] = '\0';
    ++frame_;
    return NextResult::Frame;
}

}  // namespace roomsense::hal::sim
