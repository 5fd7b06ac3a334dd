// AslRecorder: writes stereo frames as an ASL/EuRoC capture (docs/interface.md, "Capture formats"):
// cam0/data.csv + cam0/data/<t_ns>.png (left), the same under cam1 (right), calib.yaml, and
// odometry/data.csv where the frames carry odometry, so that a field capture replays exactly.
// For 'roomsense record', not for the loop: PNG writing allocates.
#pragma once

#include "hal/calibration/calibration.hpp"
#include "hal/stereo_source.hpp"

#include <cstdint>
#include <fstream>
#include <string>

namespace roomsense::hal {

class AslRecorder {
public:
    // Creates `out` (it must be new or empty; its parent must exist) with the folders and calib.yaml.
    // Throws std::runtime_error naming the path.
    AslRecorder(const std::string& out, const StereoCalibration& calibration, cv::Size image_size);

    // Writes one pair; an invalid frame is not written (counted). False with `error` set on I/O failure.
    bool write(const StereoFrame& frame, std::string& error);

    std::uint64_t written() const { return written_; }
    std::uint64_t skipped() const { return skipped_; }

private:
    std::string out_;
    std::ofstream cam0_, cam1_, odometry_;
    std::int64_t last_t_ns_ = 0;
    std::uint64_t written_ = 0, skipped_ = 0;
};

}  // namespace roomsense::hal
