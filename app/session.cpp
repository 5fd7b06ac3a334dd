#include "app/session.hpp"
#include "hal/format.hpp"

#include "hal/source/libcamera/libcamera_source.hpp"
#include "hal/source/replay/replay_source.hpp"
#include "hal/source/sim/sim_source.hpp"
#include "hal/source/v4l2/v4l2_source.hpp"

#include <opencv2/core/utility.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

namespace roomsense::app {

hal::sim::SimOptions sim_options(const Config& cfg) {
    hal::sim::SimOptions o;
    o.scene.seed = static_cast<std::uint32_t>(cfg.sim.seed);
    o.scene.kind = cfg.sim.kind;
    o.scene.lighting = cfg.sim.lighting;
    o.scene.doors = cfg.sim.doors;
    o.width = cfg.sim.width;
    o.height = cfg.sim.height;
    o.hfov_deg = cfg.sim.hfov_deg;
    o.baseline_m = cfg.sim.baseline_m;
    o.trajectory = cfg.sim.motion == "trajectory";
    o.rectification_error_deg = cfg.sim.rectification_error_deg;
    o.odometry = cfg.sim.odometry;
    o.frame_period_ns = static_cast<std::int64_t>(cfg.sim.frame_period_ms * 1e6);
    return o;
}

hal::v4l2::V4l2Options v4l2_options(const Config& cfg) {
    const auto& c = cfg.v4l2;
    const auto mode = [](const std::string& m) {
        return m == "fixed"   ? hal::v4l2::ControlMode::Fixed
               : m == "leave" ? hal::v4l2::ControlMode::Leave
                              : hal::v4l2::ControlMode::Auto;
    };
    hal::v4l2::V4l2Options o;
    o.side_by_side = c.layout == "side_by_side";
    o.left.path = c.left_device;
    o.left.width = o.side_by_side ? 2 * c.width : c.width;
    o.left.height = c.height;
    o.left.format = c.pixel_format == "grey"    ? hal::v4l2::PixelFormat::Grey
                    : c.pixel_format == "yuyv"  ? hal::v4l2::PixelFormat::Yuyv
                    : c.pixel_format == "mjpeg" ? hal::v4l2::PixelFormat::Mjpeg
                                                : hal::v4l2::PixelFormat::Auto;
    o.left.frame_rate_hz = c.frame_rate_hz;
    o.left.buffers = c.buffers;
    o.left.exposure_mode = mode(c.exposure);
    o.left.exposure_100us = static_cast<int>(std::lround(c.exposure_ms * 10));
    o.left.gain_mode = mode(c.gain);
    o.left.gain_value = c.gain_value;
    o.right.path = c.right_device;
    o.colour_left = c.colour;
    o.max_skew_ns = static_cast<std::int64_t>(c.max_skew_ms * 1e6);
    o.stall_periods = c.stall_periods;
    o.reopen_backoff_ns = static_cast<std::int64_t>(c.reopen_backoff_ms) * 1'000'000;
    o.reopen_backoff_max_ns = static_cast<std::int64_t>(c.reopen_backoff_max_ms) * 1'000'000;
    return o;
}

namespace {

hal::libcam::LibcameraOptions libcamera_options(const Config& cfg) {
    const auto& c = cfg.libcamera;
    hal::libcam::LibcameraOptions o;
    o.left_camera = c.left_camera;
    o.right_camera = c.right_camera;
    o.width = c.width;
    o.height = c.height;
    o.frame_rate_hz = c.frame_rate_hz;
    o.buffers = c.buffers;
    o.max_skew_ns = static_cast<std::int64_t>(c.max_skew_ms * 1e6);
    o.stall_periods = c.stall_periods;
    o.fixed_exposure = c.exposure == "fixed";
    o.exposure_us = static_cast<int>(std::lround(c.exposure_ms * 1000));
    o.analogue_gain = static_cast<float>(c.analogue_gain);
    return o;
}

hal::CalibrationOptions calibration_options(const Config& cfg) {
    hal::CalibrationOptions o;
    o.translation_scale_to_m = cfg.calibration.translation_scale_to_m;
    o.min_baseline_m = cfg.calibration.min_baseline_m;
    o.max_baseline_m = cfg.calibration.max_baseline_m;
    return o;
}

std::vector<std::string> calibration_files(const Config& cfg) {
    std::vector<std::string> files;
    if (!cfg.calibration.path.empty()) files.push_back(cfg.calibration.path);
    if (!cfg.calibration.extrinsics_path.empty()) {
        if (cfg.calibration.path.empty())
            throw ConfigError("config key 'calibration.extrinsics_path' is set but 'calibration.path' is empty");
        files.push_back(cfg.calibration.extrinsics_path);
    }
    return files;
}

}  // namespace

std::unique_ptr<hal::StereoSource> make_source(const Config& cfg, const std::string& capture_path,
                                               hal::v4l2::DeviceIo* device_io) {
    if (cfg.source == "sim" && capture_path.empty()) return std::make_unique<hal::sim::SimSource>(sim_options(cfg));
    if ((cfg.source == "v4l2" || cfg.source == "libcamera") && capture_path.empty()) {
        const auto files = calibration_files(cfg);
        if (files.empty())
            throw ConfigError("config key 'calibration.path' is empty: source '" + cfg.source +
                              "' needs the cameras' stereo calibration (a calib.yaml; 'roomsense calib FILE' checks "
                              "one)");
        hal::StereoCalibration calibration = hal::read_calibration(files, calibration_options(cfg));
        if (cfg.source == "libcamera")
            return hal::libcam::open_libcamera_source(cfg.libcamera.module, libcamera_options(cfg),
                                                      std::move(calibration));
        return std::make_unique<hal::v4l2::V4l2Source>(device_io ? *device_io : hal::v4l2::system_device_io(),
                                                       v4l2_options(cfg), std::move(calibration));
    }
    hal::ReplayOptions opt;
    opt.capture_path = capture_path.empty() ? cfg.replay.path : capture_path;
    if (opt.capture_path.empty())
        throw ConfigError(
            "config key 'replay.path' is empty: source 'replay' needs a capture directory "
            "(--set replay.path=DIR, or 'roomsense replay DIR')");
    opt.calibration_files = calibration_files(cfg);
    opt.calibration = calibration_options(cfg);
    opt.frame_period_ns = static_cast<std::int64_t>(cfg.replay.frame_period_ms * 1e6);
    opt.max_skew_ns = static_cast<std::int64_t>(cfg.replay.max_skew_ms * 1e6);
    opt.realtime = cfg.replay.realtime;
    opt.loop = cfg.replay.loop;
    return std::make_unique<hal::ReplaySource>(opt);
}

Session::Session(const Config& cfg, const std::string& capture_path, hal::v4l2::DeviceIo* device_io)
    : source_(make_source(cfg, capture_path, device_io)) {
    pipeline_ = std::make_unique<Pipeline>(cfg, source_->calibration(), source_->frame_size(), source_->left_type(),
                                           source_->right_type());
}

void Session::run(const LoopOptions& options, LoopOutputs& outputs) {
    run_frame_loop(*source_, *pipeline_, options, outputs, telemetry_);
}

std::string Session::startup_report() const {
    const auto& g = pipeline_->geometry();
    return hal::format_text(
        "roomsense: source: %s\n"
        "roomsense: calibration: %s\n"
        "roomsense: rectified: %dx%d, fx %.2f fy %.2f cx %.2f cy %.2f, baseline %.4f m%s\n"
        "roomsense: memory: arena %.1f of %.1f MiB used\n",
        source_->description(), hal::describe(source_->calibration()).c_str(), g.image_size.width, g.image_size.height,
        g.fx, g.fy, g.cx, g.cy, g.baseline_m, g.identity ? " (input already rectified: remap skipped)" : "",
        static_cast<double>(pipeline_->arena().used_bytes()) / (1 << 20),
        static_cast<double>(pipeline_->arena().capacity_bytes()) / (1 << 20)) +
           memory_report(pipeline_->arena());
}

std::string memory_report(const algo::Arena& arena) {
    // The largest claims by name, the biggest first: what to shrink when the arena is too large.
    const algo::Arena::Claim* claims = arena.claims();
    std::vector<const algo::Arena::Claim*> order;
    for (int i = 0; i < arena.claim_names(); ++i) order.push_back(claims + i);
    std::stable_sort(order.begin(), order.end(), [](auto* a, auto* b) { return a->bytes > b->bytes; });
    std::string text = "roomsense: memory: largest claims:";
    for (std::size_t i = 0; i < order.size() && i < 8; ++i)
        text += hal::format_text("%s %s%s %.1f MiB", i == 0 ? "" : ",", order[i]->what,
                                 order[i]->scratch ? " (scratch)" : "",
                                 static_cast<double>(order[i]->bytes) / (1 << 20));
    text += "\n";
    if (arena.scratch_bytes() > 0)
        text += hal::format_text("roomsense: memory: scratch shared by the stages %.1f MiB (the largest stage's)\n",
                                 static_cast<double>(arena.scratch_bytes()) / (1 << 20));
    return text;
}

void use_one_thread() { cv::setNumThreads(0); }

LoopOptions loop_options(const Config& cfg, std::uint64_t max_frames, bool replaying) {
    LoopOptions o;
    o.max_frames = max_frames;
    o.budget_ms = cfg.budget_ms;
    const bool camera = !replaying && (cfg.source == "v4l2" || cfg.source == "libcamera");
    o.degrade.enabled = cfg.degrade.mode == "on" || (cfg.degrade.mode == "auto" && camera);
    o.degrade.budget_ms = cfg.budget_ms;
    o.degrade.recover_ratio = cfg.degrade.recover_ratio;
    o.degrade.recover_frames = cfg.degrade.recover_frames;
    o.degrade.max_level = cfg.degrade.max_level;
    o.degrade.min_level = cfg.degrade.min_level;
    o.warmup_frames = cfg.telemetry.warmup_frames;
    return o;
}

}  // namespace roomsense::app
