// ReplaySource: replays a recorded capture as a camera would deliver it, in both capture formats
// of docs/interface.md: the ASL/EuRoC layout (cam0/ cam1/ with data.csv) and frame directories.
#pragma once

#include "hal/calibration/calibration.hpp"
#include "hal/io/png_reader.hpp"
#include "hal/stereo_source.hpp"

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

namespace roomsense::hal {

// A capture that cannot be replayed at all (start-up only), as one line naming the file and problem.
class CaptureError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

struct ReplayOptions {
    std::string capture_path;
    // Calibration files to use instead of the capture's own (one or two; empty = the capture's).
    std::vector<std::string> calibration_files;
    CalibrationOptions calibration;
    // A frame sequence without DIR/timestamps.csv: frame k gets t_ns = k * frame_period_ns.
    std::int64_t frame_period_ns = 50'000'000;
    // ASL layout: a cam1 image further than this from the cam0 image makes no pair.
    std::int64_t max_skew_ns = 2'000'000;
    // Deliver frames at the pace of their timestamps, as the camera did (false: as fast as possible).
    // A caller that falls behind gets the newest frame that has arrived, as from a camera; the ones
    // in between are lost and show as gaps in StereoFrame::sequence.
    bool realtime = false;
    // At the end, start again from the first frame, with times and sequence numbers going on (soak runs).
    bool loop = false;
};

class ReplaySource final : public StereoSource {
public:
    // Reads the index and the calibration, probes the first frame, sizes the buffers.
    // Throws CaptureError or CalibrationError.
    explicit ReplaySource(const ReplayOptions& options);

    const StereoCalibration& calibration() const override { return calibration_; }
    cv::Size frame_size() const override { return left_.size(); }
    int left_type() const override { return left_.type(); }
    int right_type() const override { return right_.type(); }
    const char* description() const override { return description_.c_str(); }
    NextResult next(StereoFrame& frame) override;

    std::size_t frame_count() const { return entries_.size(); }

    // The files a capture's own calibration is read from (calib.yaml, intrinsics.yml + extrinsics.yml,
    // or the ASL sensor.yaml pair). Throws CaptureError when there is none.
    static std::vector<std::string> capture_calibration_files(const std::string& capture_path);

private:
    struct Entry {
        std::int64_t t_ns = 0;
        std::int64_t skew_ns = 0;
        std::uint64_t sequence = 0;
        std::string left_path, right_path;
        std::string problem;       // non-empty: the pair is known to be missing (reason)
        bool beyond_skew = false;  // ASL: there is a cam1 image, but further than max_skew_ns (skew_ns says how far)
        Odometry odometry;         // from the capture's odometry/data.csv, at t_ns
    };
    // Reads `csv` (odometry/data.csv) and gives each entry its odometry, interpolated at its time.
    void index_odometry(const std::string& csv);

    void index_asl(const std::string& cam0_dir, const std::string& cam1_dir, std::int64_t max_skew_ns);
    // Returns true when the timestamps came from the capture's timestamps.csv.
    bool index_frame_directories(const std::string& root, std::int64_t frame_period_ns);
    // The start-up error of an ASL capture none of whose cam0 images pairs within max_skew_ns.
    std::string unpaired_asl_message(const std::string& path, std::int64_t max_skew_ns) const;
    std::int64_t due_ns(std::size_t index) const { return pace_origin_ns_ + (entries_[index].t_ns - first_t_ns_); }

    std::vector<Entry> entries_;
    std::size_t next_index_ = 0;
    bool realtime_ = false;
    bool loop_ = false;
    std::int64_t frame_period_ns_ = 0;
    std::int64_t loop_t_offset_ns_ = 0;
    std::uint64_t loop_sequence_offset_ = 0;
    std::int64_t pace_origin_ns_ = 0;  // monotonic time at which the first frame was delivered
    std::int64_t first_t_ns_ = 0;
    StereoCalibration calibration_;
    PngReader reader_;
    cv::Mat left_, right_;
    std::string description_;
    std::string odometry_file_;  // empty: the capture has none
};

}  // namespace roomsense::hal
