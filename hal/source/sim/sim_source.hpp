// SimSource: the simulated stereo camera as a StereoSource (config `source: sim`).
// It renders each pair into buffers sized at construction; next() takes no heap memory.
#pragma once

#include "hal/source/sim/sim_camera.hpp"
#include "hal/stereo_source.hpp"

#include <string>

namespace roomsense::hal::sim {

class SimSource final : public StereoSource {
public:
    explicit SimSource(const SimOptions& options);

    const StereoCalibration& calibration() const override { return calibration_; }
    cv::Size frame_size() const override { return left_.size(); }
    int left_type() const override { return CV_8UC3; }
    int right_type() const override { return CV_8UC3; }
    const char* description() const override { return description_.c_str(); }
    NextResult next(StereoFrame& frame) override;

    const SimCamera& camera() const { return camera_; }

private:
    SimCamera camera_;
    StereoCalibration calibration_;
    cv::Mat left_, right_;
    int frame_ = 0;
    Pose pose_;          // of frame_
    Odometry odometry_;  // of frame_
    std::string description_;
};

}  // namespace roomsense::hal::sim
