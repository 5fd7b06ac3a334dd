#include "app/pipeline.hpp"

#include "app/config.hpp"

#include "hal/clock.hpp"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cstring>
#include <stdexcept>

namespace roomsense::app {
namespace {

// Times one stage into the telemetry registry.
class StageTimer {
public:
    StageTimer(Telemetry& t, Stage s) : telemetry_(t), stage_(s), start_ns_(hal::monotonic_ns()) {}
    ~StageTimer() { telemetry_.record(stage_, hal::monotonic_ns() - start_ns_); }
    StageTimer(const StageTimer&) = delete;
    StageTimer& operator=(const StageTimer&) = delete;

private:
    Telemetry& telemetry_;
    Stage stage_;
    std::int64_t start_ns_;
};



int count_valid(const cv::Mat& disparity) {
    int n = 0;
    for (int y = 0; y < disparity.rows; ++y) {
        const auto* d = disparity.ptr<std::int16_t>(y);
        for (int x = 0; x < disparity.cols; ++x) n += d[x] > 0;
    }
    return n;
}

void check_type(int type, const char* which) {
    if (type != CV_8UC1 && type != CV_8UC3)
        throw std::invalid_argument(std::string(which) + " images must be 8-bit grey or BGR");
}

}  // namespace

algo::StereoRig to_rig(const hal::StereoCalibration& c) {
    algo::StereoRig rig;
    rig.image_size = c.image_size;
    rig.K_left = c.M1;
    rig.K_right = c.M2;
    rig.dist_left = c.D1;
    rig.dist_right = c.D2;
    rig.R = c.R;
    rig.T = c.T;
    rig.has_rectification = c.has_rectification;
    rig.R1 = c.R1;
    rig.R2 = c.R2;
    rig.P1 = c.P1;
    rig.P2 = c.P2;
    return rig;
}

Pipeline::Pipeline(const Config& cfg, const hal::StereoCalibration& calib, cv::Size frame_size, int left_type,
                   int right_type)
    : arena_(static_cast<std::size_t>(cfg.memory.arena_mb) << 20, "memory.arena_mb"),
      rectifier_(cfg.rectify, to_rig(calib), arena_),
      matcher_(cfg.stereo, frame_size, arena_),
      filter_(cfg.filter, frame_size, arena_),
      filter_enabled_(cfg.filter.enabled),
      reflectance_(cfg.reflectance, frame_size, arena_),
      segmenter_(cfg.segment, frame_size, arena_),
      texture_(cfg.texture, frame_size, arena_),
      segment_enabled_(cfg.segment.enabled),
      regions_(cfg.regions, frame_size, arena_),
      diffusion_(cfg.diffusion, frame_size, arena_),
      diffusion_enabled_(cfg.diffusion.enabled),
      left_type_(left_type),
      right_type_(right_type) {
    check_type(left_type, "left");
    check_type(right_type, "right");
    if (calib.image_size != frame_size) throw std::invalid_argument("calibration and frames differ in size");
    if (right_type == CV_8UC3) right_gray_raw_ = arena_.mat(frame_size, CV_8UC1, "right grey conversion");
    result_.rectified_left = arena_.mat(frame_size, left_type_, "rectified left");
    result_.rectified_left_gray =
        left_type_ == CV_8UC1 ? result_.rectified_left : arena_.mat(frame_size, CV_8UC1, "rectified left grey");
    result_.rectified_right_gray = arena_.mat(frame_size, CV_8UC1, "rectified right");
    result_.disparity = arena_.mat(frame_size, CV_16SC1, "disparity");
    result_.confidence = arena_.mat(frame_size, CV_8UC1, "confidence");
    result_.disparity_filtered = arena_.mat(frame_size, CV_16SC1, "filtered disparity");
    result_.depth_mm = arena_.mat(frame_size, CV_16UC1, "depth");
    result_.regions = arena_.mat(frame_size, CV_16UC1, "segmentation regions");
    result_.fine_regions = arena_.mat(frame_size, CV_16UC1, "segmentation regions");
    result_.wall_mask = arena_.mat(frame_size, CV_8UC1, "wall mask");
    result_.diffusion_regions = arena_.mat(frame_size, CV_16UC1, "diffusion regions");
    result_.disparity_dense = arena_.mat(frame_size, CV_32FC1, "dense disparity");
    result_.depth_dense_mm = arena_.mat(frame_size, CV_16UC1, "dense depth");
    result_.depth_confidence = arena_.mat(frame_size, CV_8UC1, "dense confidence");
    sparse_px_ = arena_.mat(frame_size, CV_32FC1, "diffusion input");
    swapped_disparity_ = arena_.mat(frame_size, CV_16SC1, "pair check");
    swapped_confidence_ = arena_.mat(frame_size, CV_8UC1, "pair check");
    arena_.touch_used();  // the first frame's page faults, taken here
}

void Pipeline::check_pair(FrameResult& result) {
    result.pair_check = PairCheck{};
    if (pair_checks_left_ <= 0) return;
    // Exchanged, a swapped pair's negative disparities become the positive ones the matcher searches; a
    // correct pair's become negative and find few matches.
    matcher_.compute(result.rectified_right_gray, result.rectified_left_gray, swapped_disparity_, swapped_confidence_);
    const double pixels = static_cast<double>(result.disparity.total());
    const double as_given = count_valid(result.disparity) / pixels, exchanged = count_valid(swapped_disparity_) / pixels;
    // Too few matches either way (a dark or blank frame) decides nothing: try the next frame.
    constexpr double kDecisive = 0.05;
    if (std::max(as_given, exchanged) < kDecisive) {
        --pair_checks_left_;
        return;
    }
    pair_checks_left_ = 0;
    result.pair_check.checked = true;
    result.pair_check.matched_fraction = as_given;
    result.pair_check.swapped_matched_fraction = exchanged;
    // A correct pair's exchanged matches are the few repetitive patterns; a swapped one's are most of it.
    result.pair_check.looks_swapped = exchanged > 2.0 * as_given;
}

const FrameResult& Pipeline::process(const hal::StereoFrame& frame, Telemetry& telemetry) {
    FrameResult& result = result_;
    result.valid = frame.valid;
    std::memcpy(result.reason, frame.reason, sizeof result.reason);
    if (!frame.valid) return result;
    {
        StageTimer timer(telemetry, Stage::rectify);
        rectifier_.rectify_left(frame.left, result.rectified_left);
        if (left_type_ == CV_8UC3) cv::cvtColor(result.rectified_left, result.rectified_left_gray, cv::COLOR_BGR2GRAY);
        if (right_type_ == CV_8UC3) {
            cv::cvtColor(frame.right, right_gray_raw_, cv::COLOR_BGR2GRAY);
            rectifier_.rectify_right(right_gray_raw_, result.rectified_right_gray);
        } else {
            rectifier_.rectify_right(frame.right, result.rectified_right_gray);
        }
    }
    {
        StageTimer timer(telemetry, Stage::stereo);
        matcher_.compute(result.rectified_left_gray, result.rectified_right_gray, result.disparity, result.confidence);
        check_pair(result);
    }
    {
        StageTimer timer(telemetry, Stage::filter);
        if (filter_enabled_) {
            result.filter_stats = filter_.run(result.disparity, result.confidence, result.disparity_filtered);
        } else {
            result.disparity.copyTo(result.disparity_filtered);
        }
        const auto& g = geometry();
        algo::disparity_to_depth_mm(result.disparity_filtered, g.fx, g.baseline_m, result.depth_mm);
    }
    // The filter counts its input and output already; without it both maps are the same.
    if (filter_enabled_) {
        result.disparity_pixels = result.filter_stats.input_pixels;
        result.filtered_pixels = result.filter_stats.kept_pixels;
    } else {
        result.disparity_pixels = result.filtered_pixels = count_valid(result.disparity);
    }
    result.segmented = segment_enabled_;
    if (segment_enabled_) {
        // Seed 000's colour-image processing on the rectified left image: it is on the same pixel grid
        // as the disparity (the left view), so no further registration is needed.
        {
            StageTimer timer(telemetry, Stage::reflectance);
            result.reflectance_stats = reflectance_.run(result.rectified_left);
        }
        {
            StageTimer timer(telemetry, Stage::segment);
            result.segment_stats = segmenter_.run(reflectance_.gradient_x(), reflectance_.gradient_y(), reflectance_.chroma_r(),
                                                  reflectance_.chroma_g(), result.regions,
                                                  diffusion_enabled_ ? &result.fine_regions : nullptr);  // the fine map is the diffusion's
        }
        {
            StageTimer timer(telemetry, Stage::texture);
            result.texture_candidates =
                texture_.run(reflectance_.smoothed_gray(), result.regions, result.segment_stats.regions, result.wall_mask);
            // The mask is the union of the wall-like candidates: their areas give its share, no pass over it.
            result.wall_regions = 0;
            int wall = 0;
            for (int i = 0; i < result.texture_candidates; ++i) {
                const auto& c = texture_.candidates()[i];
                result.wall_regions += c.wall_like;
                if (c.wall_like) wall += c.area;
            }
            result.wall_fraction = static_cast<double>(wall) / static_cast<double>(result.wall_mask.total());
        }
    }
    result.diffused = diffusion_enabled_;
    if (diffusion_enabled_) {
        // The diffusion's region map: the depth edges of the filtered disparity joined with the borders
        // of the 2D segmentation's fine map (or, with segment.enabled false, with strong image edges);
        // algo/dense/edge_regions.hpp. Its time counts to this stage.
        StageTimer timer(telemetry, Stage::diffuse);
        result.region_stats = regions_.run(result.rectified_left_gray, result.disparity_filtered, result.diffusion_regions,
                                           segment_enabled_ ? &result.fine_regions : nullptr);
        for (int y = 0; y < sparse_px_.rows; ++y) {
            const auto* d = result.disparity_filtered.ptr<std::int16_t>(y);
            auto* s = sparse_px_.ptr<float>(y);
            for (int x = 0; x < sparse_px_.cols; ++x) s[x] = d[x] > 0 ? static_cast<float>(d[x]) / algo::kDisparityScale : 0.0f;
        }
        result.diffusion_stats = diffusion_.run(sparse_px_, result.diffusion_regions, result.disparity_dense, &result.depth_confidence);
        const auto& g = geometry();
        algo::disparity_px_to_depth_mm(result.disparity_dense, g.fx, g.baseline_m, result.depth_dense_mm);
    }
    return result;
}

}  // namespace roomsense::app
