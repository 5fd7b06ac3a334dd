// V4l2Source: stereo pairs from V4L2 cameras: two capture nodes (left and right), or one node whose
// frame holds both views side by side (2W x H, as common USB stereo cameras deliver). GREY, YUYV and
// MJPEG are turned into the loop's images (grey; the left one in colour where asked) in buffers
// sized at start-up. Left and right are paired by their buffer timestamps within max_skew; the
// driver's sequence gaps pass through as gaps in StereoFrame::sequence (the loop counts them as
// dropped frames). An error-flagged buffer, an unplugged camera (ENODEV: reopened with a growing
// backoff while the loop goes on with invalid frames, one per frame period) and a stalled one (no
// frame for stall_periods periods: StereoFrame::stalled) give invalid frames with the reason.
#pragma once

#include "hal/calibration/calibration.hpp"
#include "hal/source/v4l2/device_io.hpp"
#include "hal/source/v4l2/mjpeg_decoder.hpp"
#include "hal/source/v4l2/v4l2_camera.hpp"
#include "hal/stereo_source.hpp"

#include <cstdint>
#include <string>

namespace roomsense::hal::v4l2 {

struct V4l2Options {
    bool side_by_side = false;  // one node, left view in the left half
    CameraRequest left;         // the side-by-side node, or the left camera
    CameraRequest right;        // two nodes only; its size and format settings follow `left`
    bool colour_left = false;   // YUYV and MJPEG: the left image as BGR (for the colour segmentation)
    std::int64_t max_skew_ns = 5'000'000;
    int stall_periods = 5;
    std::int64_t reopen_backoff_ns = 250'000'000;
    std::int64_t reopen_backoff_max_ns = 4'000'000'000;
};

class V4l2Source final : public StereoSource {
public:
    // Opens and starts the camera(s); throws DeviceError with one line when a node is missing or does
    // not offer what `options` ask, hal::CalibrationError when the calibration is for another size.
    V4l2Source(DeviceIo& io, const V4l2Options& options, StereoCalibration calibration);

    const StereoCalibration& calibration() const override { return calibration_; }
    cv::Size frame_size() const override { return {image_width_, image_height_}; }
    int left_type() const override { return left_.type(); }
    int right_type() const override { return right_.type(); }
    const char* description() const override { return description_.c_str(); }
    std::string summary() const override;
    NextResult next(StereoFrame& frame) override;

    struct Counters {
        std::uint64_t pairs = 0;            // valid pairs delivered
        std::uint64_t skew_drops = 0;       // frames dropped because no partner came within max_skew
        std::uint64_t stale_drops = 0;      // frames superseded by a newer one before the loop took them
        std::uint64_t error_buffers = 0;    // V4L2_BUF_FLAG_ERROR, short or undecodable buffers
        std::uint64_t stalls = 0;           // stall reports
        std::uint64_t unplugs = 0;          // ENODEV seen
        std::uint64_t reopen_attempts = 0;  // of which reopens the ones that worked
        std::uint64_t reopens = 0;
    };
    const Counters& counters() const { return counters_; }

private:
    struct Held {
        bool full = false;
        DequeuedBuffer buffer;
    };
    int camera_count() const { return side_by_side_ ? 1 : 2; }
    V4l2Camera& camera(int i) { return i == 0 ? left_camera_ : right_camera_; }
    // Takes every ready buffer of camera i, keeping the newest. False when the node is gone or failed.
    bool drain(int i);
    void release(int i);
    // Converts the held buffer(s) into the frame; false with the frame invalidated.
    bool convert(StereoFrame& frame);
    bool to_image(int i, int x0, cv::Mat& out, char* reason, std::size_t reason_size);
    NextResult lost(StereoFrame& frame, const char* what);
    NextResult outage(StereoFrame& frame);
    void stamp_invalid(StereoFrame& frame);

    DeviceIo& io_;
    bool side_by_side_;
    bool colour_left_;
    std::int64_t max_skew_ns_;
    int stall_periods_;
    std::int64_t backoff_start_ns_, backoff_max_ns_;
    V4l2Camera left_camera_, right_camera_;
    StereoCalibration calibration_;
    int image_width_ = 0, image_height_ = 0;
    std::int64_t period_ns_ = 0;
    cv::Mat left_, right_;  // the delivered images
    cv::Mat decoded_[2];    // MJPEG: a node's whole decoded frame (left: colour or grey; right: grey)
    MjpegDecoder jpeg_;
    Held held_[2];
    bool running_ = false;
    std::int64_t reopen_at_ns_ = 0, backoff_ns_ = 0;
    std::int64_t last_frame_ns_ = 0;  // when the last pair (or the start) was had, for the stall check
    std::uint64_t sequence_base_ = 0, last_sequence_ = 0;
    bool delivered_any_ = false;
    std::uint64_t skew_drops_since_pair_ = 0;
    std::int64_t last_skew_ns_ = 0;
    char gone_reason_[320] = {};
    Counters counters_;
    std::string description_;
};

}  // namespace roomsense::hal::v4l2
