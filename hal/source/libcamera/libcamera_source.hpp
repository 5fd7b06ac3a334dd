// The libcamera source: stereo pairs from two libcamera cameras (e.g. two CSI sensors on a board).
// libcamera starts threads of its own, so it lives in a separate module (roomsense_libcamera.so)
// that is loaded only when the config chooses source libcamera, or for 'roomsense devices'; the
// default binary stays one thread. In the module, libcamera's request-completed signal hands each
// finished request to the loop through an eventfd that the loop polls, so every frame is still
// processed on the loop's one thread; requests and buffers are made once at start-up.
#pragma once

#include "hal/calibration/calibration.hpp"
#include "hal/stereo_source.hpp"

#include <cstdint>
#include <memory>
#include <string>

namespace roomsense::hal::libcam {

struct LibcameraOptions {
    std::string left_camera = "0", right_camera = "1";  // an index into libcamera's list, or a camera id
    int width = 640, height = 480;
    double frame_rate_hz = 20;
    int buffers = 4;
    std::int64_t max_skew_ns = 5'000'000;
    int stall_periods = 5;
    bool fixed_exposure = false;  // false: the camera's automatic exposure and gain
    int exposure_us = 10'000;
    float analogue_gain = 1.0F;
};

// The module's entry points, looked up by these names. Both throw std::runtime_error with one line.
using OpenFunction = StereoSource* (*)(const LibcameraOptions& options);
using ListFunction = std::string (*)();
inline constexpr const char* kOpenSymbol = "roomsense_libcamera_open";
inline constexpr const char* kListSymbol = "roomsense_libcamera_list";
inline constexpr const char* kModuleName = "roomsense_libcamera.so";

// roomsense_libcamera.so beside the running executable.
std::string default_module_path();

// Loads the module (`module_path`, empty = the default) and opens the cameras; the calibration is
// checked against their frames. Throws std::runtime_error (module missing, no camera, a camera
// that cannot give the size) or CalibrationError.
std::unique_ptr<StereoSource> open_libcamera_source(const std::string& module_path, const LibcameraOptions& options,
                                                    StereoCalibration calibration);

// The cameras libcamera sees, for 'roomsense devices'; a module that cannot be loaded is said in the text.
std::string list_libcamera_cameras(const std::string& module_path);

}  // namespace roomsense::hal::libcam
