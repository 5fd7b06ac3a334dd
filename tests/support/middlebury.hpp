// The Middlebury pairs of the shared data and what the tests and evaluation tools run on them: the
// product's own pipeline (app::Pipeline, from rectification to the dense disparity of the diffusion)
// and StereoSGBM as OpenCV's stereo_match sample configures it.
#pragma once

#include "app/config.hpp"
#include "app/pipeline.hpp"
#include "app/telemetry.hpp"
#include "hal/calibration/calibration.hpp"

#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <filesystem>
#include <string>

namespace roomsense::testing {

struct MiddleburyPair {
    std::string name;
    std::filesystem::path dir;
    cv::Mat left, right;  // as stored (BGR)
    cv::Mat left_gray, right_gray;
    cv::Mat gt16;         // CV_16UC1, disparity x16, 0 = unknown
    cv::Mat nonocc, all;  // CV_8UC1 evaluation masks (255 = evaluated)
};

inline bool load_middlebury(const std::filesystem::path& dir, MiddleburyPair& p) {
    p.name = dir.filename().string();
    p.dir = dir;
    p.left = cv::imread((dir / "left.png").string(), cv::IMREAD_COLOR);
    p.right = cv::imread((dir / "right.png").string(), cv::IMREAD_COLOR);
    p.gt16 = cv::imread((dir / "gt_disparity.png").string(), cv::IMREAD_UNCHANGED);
    p.nonocc = cv::imread((dir / "mask_nonocc.png").string(), cv::IMREAD_GRAYSCALE);
    p.all = cv::imread((dir / "mask_all.png").string(), cv::IMREAD_GRAYSCALE);
    if (p.left.empty() || p.right.empty() || p.gt16.empty() || p.nonocc.empty() || p.all.empty()) return false;
    cv::cvtColor(p.left, p.left_gray, cv::COLOR_BGR2GRAY);
    cv::cvtColor(p.right, p.right_gray, cv::COLOR_BGR2GRAY);
    return true;
}

// The product's pipeline on one pair (its nominal calibration); the result stays valid as long as the
// pipeline does.
struct PipelineRun {
    std::unique_ptr<app::Pipeline> pipeline;
    app::Telemetry telemetry;
    const app::FrameContext* result = nullptr;
};

inline void run_pipeline(const app::Config& cfg, const MiddleburyPair& p, PipelineRun& run) {
    const auto calib = hal::read_calibration({(p.dir / "calib.yaml").string()}, {});
    run.pipeline = std::make_unique<app::Pipeline>(cfg, calib, p.left.size(), p.left.type(), p.right.type());
    hal::StereoFrame frame;
    frame.left = p.left;
    frame.right = p.right;
    frame.valid = true;
    run.result = &run.pipeline->process(frame, run.telemetry);
}

// x16 fixed-point disparity of a CV_32FC1 map in px (<= 0: none), for score_disparity.
inline cv::Mat to_x16(const cv::Mat& disparity_px) {
    cv::Mat out;
    disparity_px.convertTo(out, CV_16S, 16.0);
    return out;
}

// StereoSGBM as OpenCV's stereo_match sample sets it up (block 3, P1 = 8*9, P2 = 32*9, uniqueness 10,
// speckles 100 px / 2 px, 3-way), same disparity range.
inline cv::Mat sgbm_sample_disparity(const cv::Mat& left_gray, const cv::Mat& right_gray, int num_disparities) {
    cv::Mat out;
    cv::StereoSGBM::create(0, num_disparities, 3, 72, 288, 1, 63, 10, 100, 32, cv::StereoSGBM::MODE_SGBM_3WAY)
        ->compute(left_gray, right_gray, out);
    return out;
}

}  // namespace roomsense::testing
