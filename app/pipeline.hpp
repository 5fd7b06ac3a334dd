// Pipeline: the algo/ stages of one frame, built once from the config and the camera geometry.
// Each stage claims its memory from the arena at construction; process() only computes.
// Stages in this build: rectify, stereo, filter, reflectance, segment, texture, diffuse. Later stages are added here, in the order of DESIGN.md.
#pragma once

#include "algo/core/arena.hpp"
#include "algo/dense/diffusion.hpp"
#include "algo/dense/edge_regions.hpp"
#include "algo/depth/hysteresis_filter.hpp"
#include "algo/image/reflectance.hpp"
#include "algo/image/segmenter.hpp"
#include "algo/image/texture.hpp"
#include "algo/depth/rectifier.hpp"
#include "algo/depth/stereo_matcher.hpp"
#include "app/config.hpp"
#include "app/telemetry.hpp"
#include "hal/calibration/calibration.hpp"
#include "hal/stereo_source.hpp"

#include <opencv2/core.hpp>

namespace roomsense::app {

// Whether the views are the right way round: the pair is matched once more with the views exchanged.
// A correct pair matches far better as given (exchanged, its disparities are negative, outside the
// search). Done on the first frames until one decides.
struct PairCheck {
    bool checked = false;        // decided on this frame
    bool looks_swapped = false;  // this frame matched far better exchanged
    double matched_fraction = 0, swapped_matched_fraction = 0;
};

// What one frame produced; buffers live in the pipeline's arena and are overwritten each frame.
struct FrameResult {
    bool valid = false;
    char reason[256] = {};
    cv::Mat rectified_left;        // left view in the camera's own format (grey or BGR), rectified
    cv::Mat rectified_left_gray;   // the same in grey (an alias of rectified_left for grey cameras)
    cv::Mat rectified_right_gray;  // right view, grey, rectified
    cv::Mat disparity;             // CV_16SC1, x16, 0 = no match (matcher output)
    cv::Mat confidence;            // CV_8UC1, 0 = no match .. 255
    cv::Mat disparity_filtered;    // CV_16SC1, x16, 0 = removed (hysteresis filter output)
    cv::Mat depth_mm;              // CV_16UC1, Z of the filtered disparity, 0 = none
    bool segmented = false;        // the colour-image stages ran (segment.enabled)
    cv::Mat regions;               // CV_16UC1, the 2D segmentation's region ids (1.., 0 = none), the texture step's
    cv::Mat fine_regions;          // CV_16UC1, its fine map (segment.fine_merge_scale), the diffusion's
    cv::Mat wall_mask;             // CV_8UC1, 255 = wall-like (wall, floor or ceiling)
    algo::ReflectanceStats reflectance_stats;
    algo::SegmentStats segment_stats;
    int texture_candidates = 0, wall_regions = 0;
    double wall_fraction = 0;
    cv::Mat diffusion_regions;     // CV_16UC1, the region map the diffusion kept to (0 = none)
    cv::Mat disparity_dense;       // CV_32FC1, px, after diffusion, 0 = no estimate
    cv::Mat depth_dense_mm;        // CV_16UC1, Z of the dense disparity, 0 = no estimate
    cv::Mat depth_confidence;      // CV_8UC1, per dense pixel: 255 = measured, 1..254 = diffused (by the distance
                                   // to its nearest sample), 0 = guessed or no estimate (algo/dense/diffusion.hpp)
    bool diffused = false;         // the diffuse stage ran (diffusion.enabled)
    int disparity_pixels = 0, filtered_pixels = 0;
    algo::HysteresisStats filter_stats;
    algo::EdgeRegionsStats region_stats;
    algo::DiffusionStats diffusion_stats;
    PairCheck pair_check;
};

algo::StereoRig to_rig(const hal::StereoCalibration& calib);

class Pipeline {
public:
    // Throws algo::ArenaExhausted (memory budget) or std::invalid_argument (unsupported image type).
    Pipeline(const Config& cfg, const hal::StereoCalibration& calib, cv::Size frame_size, int left_type,
             int right_type);

    // Runs every stage on one frame; an invalid frame is passed through with its reason.
    // The result is the pipeline's own and stays valid until the next call.
    const FrameResult& process(const hal::StereoFrame& frame, Telemetry& telemetry);

    const algo::RectifiedGeometry& geometry() const { return rectifier_.geometry(); }
    const algo::Arena& arena() const { return arena_; }

private:
    algo::Arena arena_;
    algo::Rectifier rectifier_;
    algo::StereoMatcher matcher_;
    algo::HysteresisFilter filter_;
    bool filter_enabled_ = true;
    algo::ReflectanceGradients reflectance_;
    algo::Segmenter segmenter_;
    algo::WallTexture texture_;
    bool segment_enabled_ = true;
    algo::EdgeRegions regions_;
    algo::Diffusion diffusion_;
    bool diffusion_enabled_ = true;
    cv::Mat sparse_px_;  // CV_32FC1: the filtered disparity in px, the diffusion's input
    int left_type_, right_type_;
    cv::Mat right_gray_raw_;  // grey copy of a colour right image before rectification
    FrameResult result_;
    // The exchanged-views check (PairCheck), until it has decided.
    void check_pair(FrameResult& result);
    int pair_checks_left_ = 30;
    cv::Mat swapped_disparity_, swapped_confidence_;
};

}  // namespace roomsense::app
