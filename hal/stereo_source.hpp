// StereoSource: where stereo pairs come from (a replayed capture, a simulated camera, V4L2, libcamera).
// A source sizes its frame buffers at construction; next() fills them and never allocates.
#pragma once

#include "hal/calibration/calibration.hpp"

#include <opencv2/core.hpp>

#include <cstdarg>
#include <cstdint>
#include <cstdio>
#include <string>

namespace roomsense::hal {

// Planar wheel odometry of the robot at a frame's capture time: its pose in the odometry's own frame
// (x, y on the floor, yaw counter-clockwise seen from above; the origin wherever the odometry started).
// It drifts; only the motion between frames is used.
struct Odometry {
    bool valid = false;
    double x_m = 0, y_m = 0, yaw_rad = 0;
};

struct StereoFrame {
    cv::Mat left, right;         // raw images as the cameras give them, owned by the source, valid until next()
    std::int64_t t_ns = 0;       // capture time of the left image (source's clock, see the source)
    std::int64_t skew_ns = 0;    // right capture time minus left capture time
    std::uint64_t sequence = 0;  // the source's own frame number (e.g. capture row); gaps mean lost frames
    bool valid = false;          // false: the pair could not be had; `reason` says why
    bool stalled = false;        // a camera delivered nothing for several frame periods (the frame is invalid)
    char reason[256] = {};
    Odometry odometry;           // where the source has it (the simulator; a capture's odometry/data.csv)

    // Marks the pair invalid with a printf-style reason.
    __attribute__((format(printf, 2, 3))) void invalidate(const char* format, ...) {
        valid = false;
        std::va_list args;
        va_start(args, format);
        std::vsnprintf(reason, sizeof reason, format, args);
        va_end(args);
    }
};

enum class NextResult { Frame, EndOfStream };

class StereoSource {
public:
    virtual ~StereoSource() = default;

    // The calibration of the pair, checked against the frames' size.
    virtual const StereoCalibration& calibration() const = 0;
    // Size and OpenCV type of the images next() delivers (left and right may differ in type).
    virtual cv::Size frame_size() const = 0;
    virtual int left_type() const = 0;
    virtual int right_type() const = 0;
    // One line for people: what the source reads.
    virtual const char* description() const = 0;

    // What happened at the source over the run, for the end-of-run summary (empty: nothing to say).
    virtual std::string summary() const { return {}; }

    // Fills `frame` with the next pair. A pair that could not be read still counts as a frame and
    // comes back with valid = false and a reason; EndOfStream only when the source has no more.
    virtual NextResult next(StereoFrame& frame) = 0;
};

}  // namespace roomsense::hal
