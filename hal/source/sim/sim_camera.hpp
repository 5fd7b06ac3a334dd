// The simulated stereo camera: a generated room, a rectified stereo rig placed in it like a robot's
// (or a person's) camera, and its motion. Like V4L2's vivid, a camera like any other: it renders
// images and knows their ground truth; it never runs the pipeline.
#pragma once

#include "hal/calibration/calibration.hpp"
#include "hal/source/sim/renderer.hpp"
#include "hal/source/sim/room_generator.hpp"
#include "hal/source/sim/scene.hpp"
#include "hal/stereo_source.hpp"

#include <cstdint>
#include <memory>
#include <string>

namespace roomsense::hal::sim {

struct SimOptions {
    SceneRequest scene;
    int width = 640, height = 480;
    double hfov_deg = 75;
    double baseline_m = 0.06;
    bool trajectory = true;              // false: a static camera
    double rectification_error_deg = 0;  // the right camera turned by this, unknown to the calibration
    std::int64_t frame_period_ns = 100'000'000;
    bool odometry = true;  // the drive's wheel odometry, with drift (SimCamera::odometry_step)
};

// One frame's ground truth (left view), filled by render_frame when asked.
struct GroundTruth {
    cv::Mat labels, depth_mm, instances, openings, depth_right_mm;
};

class SimCamera {
public:
    // Builds the room, chooses the first pose and the exposure. Throws std::invalid_argument on bad options.
    explicit SimCamera(const SimOptions& options);

    // Renders frame `k` of the motion into the preallocated BGR images (size of the options).
    // With `truth`, also the left view's labels, depth, instances and the right view's depth.
    void render_frame(int k, cv::Mat& left, cv::Mat& right, GroundTruth* truth) const;
    // One view of frame k: the left camera with its ground truth, or the right one (its depth only).
    void render_view(int k, bool right_view, cv::Mat& image, GroundTruth* truth) const;
    void render_view_at(const Pose& p, int k, bool right_view, cv::Mat& image, GroundTruth* truth) const;
    const Renderer& renderer() const { return *renderer_; }

    const Scene& scene() const { return *scene_; }
    const Intrinsics& intrinsics() const { return intrinsics_; }
    const SimOptions& options() const { return options_; }
    const Exposure& exposure() const { return exposure_; }
    // Pose of the left camera at frame k (deterministic): the start pose advanced k steps.
    Pose pose(int k) const;
    // One step of the drive: the pose of frame i + 1 from that of frame i.
    Pose advance(const Pose& p, int i) const;
    // Wheel odometry as a robot's base reports it, from frame i's pose `from` to frame i + 1's `to`:
    // `previous` moved by the step with a wheel-radius scale error (2 %) and a heading bias (1.5 degrees
    // a metre), their signs drawn from the seed, and random error on each step (1 % of its length, 0.1
    // degree). Frame 0's odometry is the origin.
    Odometry odometry_step(const Pose& from, const Pose& to, int i, const Odometry& previous) const;
    Odometry odometry(int k) const;  // frame k's, from the start (k steps)
    // Renders frame k seen from `p` (as render_frame, without recomputing the pose).
    void render_frame_at(const Pose& p, int k, cv::Mat& left, cv::Mat& right, GroundTruth* truth) const;
    // The rig's calibration as a calib.yaml would state it (rectified pinhole pair).
    StereoCalibration calibration() const;

private:
    bool clear_of_obstacles(const V3& p, double clearance) const;
    void choose_start_pose(std::uint32_t seed);

    SimOptions options_;
    std::unique_ptr<Scene> scene_;
    Intrinsics intrinsics_;
    std::unique_ptr<Renderer> renderer_;
    Pose start_;
    Exposure exposure_;
};

}  // namespace roomsense::hal::sim
