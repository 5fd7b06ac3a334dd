// Shared by the five calibration targets: the input's files written under the names the format's
// files have, read by read_calibration (which detects the format from the content, so each target's
// seeds steer it into one reader), and a calibration it accepts described and checked again.
#pragma once

#include "hal/calibration/calibration.hpp"
#include "tests/fuzz/fuzz_files.hpp"

#include <opencv2/core/utils/logger.hpp>

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace roomsense::fuzz {

inline int fuzz_calibration(const std::uint8_t* data, std::size_t size, const std::vector<std::string>& names) {
    static const bool quiet = [] {
        cv::utils::logging::setLogLevel(cv::utils::logging::LOG_LEVEL_SILENT);
        return true;
    }();
    (void)quiet;
    const std::vector<std::string> files = split_files(data, size, names.size());
    std::vector<std::string> paths;
    for (std::size_t i = 0; i < names.size(); ++i) {
        paths.push_back((scratch_dir() / names[i]).string());
        write_file(paths.back(), files[i]);
    }
    const hal::CalibrationOptions options;
    try {
        hal::StereoCalibration calib = hal::read_calibration(paths, options);
        // What start-up does with an accepted calibration: describe it, check it against the frames.
        volatile std::size_t described = hal::describe(calib).size();
        (void)described;
        hal::validate_calibration(calib, options);
        hal::check_image_size(calib, cv::Size(640, 480), "the fuzzer's frames");
    } catch (const hal::CalibrationError&) {
        // The documented answer to a bad file: one line naming it.
    }
    return 0;
}

}  // namespace roomsense::fuzz
