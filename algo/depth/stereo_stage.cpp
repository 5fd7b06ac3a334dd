#include "algo/depth/stereo_stage.hpp"

#include <algorithm>
#include <cstdint>

namespace roomsense::algo {

int count_disparities(const cv::Mat& disparity) {
    int n = 0;
    for (int y = 0; y < disparity.rows; ++y) {
        const auto* d = disparity.ptr<std::int16_t>(y);
        for (int x = 0; x < disparity.cols; ++x) n += d[x] > 0;
    }
    return n;
}

StereoStage::StereoStage(const StereoMatcherConfig& cfg, StageSetup& setup, Arena& arena)
    : matcher_(cfg, setup.frame_size, arena) {
    disparity_ = arena.mat(setup.frame_size, CV_16SC1, "disparity");
    confidence_ = arena.mat(setup.frame_size, CV_8UC1, "confidence");
    swapped_disparity_ = arena.mat(setup.frame_size, CV_16SC1, "pair check");
    swapped_confidence_ = arena.mat(setup.frame_size, CV_8UC1, "pair check");
}

void StereoStage::run(FrameContext& frame) {
    matcher_.compute(frame.rectified_left_gray, frame.rectified_right_gray, disparity_, confidence_);
    frame.disparity = disparity_;
    frame.confidence = confidence_;
    frame.disparity_pixels = count_disparities(disparity_);
    // Until a filter stage says otherwise, the matcher's map is the filtered one.
    frame.disparity_filtered = disparity_;
    frame.filtered_pixels = frame.disparity_pixels;
    check_pair(frame);
}

void StereoStage::check_pair(FrameContext& frame) {
    frame.pair_check = PairCheck{};
    if (pair_checks_left_ <= 0) return;
    // Exchanged, a swapped pair's negative disparities become the positive ones the matcher searches; a
    // correct pair's become negative and find few matches.
    matcher_.compute(frame.rectified_right_gray, frame.rectified_left_gray, swapped_disparity_, swapped_confidence_);
    const double pixels = static_cast<double>(disparity_.total());
    const double as_given = frame.disparity_pixels / pixels, exchanged = count_disparities(swapped_disparity_) / pixels;
    // Too few matches either way (a dark or blank frame) decides nothing: try the next frame.
    constexpr double kDecisive = 0.05;
    if (std::max(as_given, exchanged) < kDecisive) {
        --pair_checks_left_;
        return;
    }
    pair_checks_left_ = 0;
    frame.pair_check.checked = true;
    frame.pair_check.matched_fraction = as_given;
    frame.pair_check.swapped_matched_fraction = exchanged;
    // A correct pair's exchanged matches are the few repetitive patterns; a swapped one's are most of it.
    frame.pair_check.looks_swapped = exchanged > 2.0 * as_given;
}

void StereoStage::fields(const FrameContext& frame, FieldSink& sink) const {
    sink.object("depth");
    sink.number("matched_fraction", frame.disparity_pixels / static_cast<double>(frame.disparity.total()), 4);
    if (frame.pair_check.checked) {  // the frame that decided whether the views are exchanged
        sink.number("swapped_matched_fraction", frame.pair_check.swapped_matched_fraction, 4);
        sink.flag("views_look_swapped", frame.pair_check.looks_swapped);
    }
}

void StereoStage::images(const FrameContext& frame, ImageSink& sink) const {
    sink.image("disparity.png", frame.disparity, ImageKind::disparity_x16);
}

void StereoStage::facts(const FrameContext& frame, DescriptorFacts& facts) const {
    facts.depth = frame.filtered_pixels > 0;
}

}  // namespace roomsense::algo
