#include "app/session.hpp"
#include "hal/format.hpp"

#include "hal/source/replay/replay_source.hpp"
#include "hal/source/sim/sim_source.hpp"

#include <opencv2/core/utility.hpp>

#include <cstdio>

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

namespace {

std::unique_ptr<hal::StereoSource> make_source(const Config& cfg, const std::string& capture_path) {
    if (cfg.source == "sim" && capture_path.empty()) return std::make_unique<hal::sim::SimSource>(sim_options(cfg));
    hal::ReplayOptions opt;
    opt.capture_path = capture_path.empty() ? cfg.replay.path : capture_path;
    if (opt.capture_path.empty())
        throw ConfigError(
            "config key 'replay.path' is empty: source 'replay' needs a capture directory "
            "(--set replay.path=DIR, or 'roomsense replay DIR')");
    if (!cfg.calibration.path.empty()) opt.calibration_files.push_back(cfg.calibration.path);
    if (!cfg.calibration.extrinsics_path.empty()) {
        if (cfg.calibration.path.empty())
            throw ConfigError("config key 'calibration.extrinsics_path' is set but 'calibration.path' is empty");
        opt.calibration_files.push_back(cfg.calibration.extrinsics_path);
    }
    opt.calibration.translation_scale_to_m = cfg.calibration.translation_scale_to_m;
    opt.calibration.min_baseline_m = cfg.calibration.min_baseline_m;
    opt.calibration.max_baseline_m = cfg.calibration.max_baseline_m;
    opt.frame_period_ns = static_cast<std::int64_t>(cfg.replay.frame_period_ms * 1e6);
    opt.max_skew_ns = static_cast<std::int64_t>(cfg.replay.max_skew_ms * 1e6);
    opt.realtime = cfg.replay.realtime;
    return std::make_unique<hal::ReplaySource>(opt);
}

}  // namespace

Session::Session(const Config& cfg, const std::string& capture_path) : source_(make_source(cfg, capture_path)) {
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
        static_cast<double>(pipeline_->arena().capacity_bytes()) / (1 << 20));
}

void use_one_thread() { cv::setNumThreads(0); }

LoopOptions loop_options(const Config& cfg, std::uint64_t max_frames) {
    LoopOptions o;
    o.max_frames = max_frames;
    o.budget_ms = cfg.budget_ms;
    o.warmup_frames = cfg.telemetry.warmup_frames;
    return o;
}

}  // namespace roomsense::app
