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

namespace {

cv::Size half_of(cv::Size size) { return {std::max(1, size.width / 2), std::max(1, size.height / 2)}; }

// The mean of each 2x2 block (an odd last row or column is dropped). Written out rather than
// cv::resize(INTER_AREA), whose exact-halving path takes heap memory for its offset tables at these widths.
void halve(const cv::Mat& in, cv::Mat& out) {
    for (int y = 0; y < out.rows; ++y) {
        const auto* a = in.ptr<std::uint8_t>(std::min(2 * y, in.rows - 1));
        const auto* b = in.ptr<std::uint8_t>(std::min(2 * y + 1, in.rows - 1));
        auto* o = out.ptr<std::uint8_t>(y);
        for (int x = 0; x < out.cols; ++x) {
            const int x0 = std::min(2 * x, in.cols - 1), x1 = std::min(2 * x + 1, in.cols - 1);
            o[x] = static_cast<std::uint8_t>((a[x0] + a[x1] + b[x0] + b[x1] + 2) / 4);
        }
    }
}

// The half-size matcher searches half the range (at least one step of 16).
StereoMatcherConfig half_config(StereoMatcherConfig cfg) {
    cfg.num_disparities = std::max(16, (cfg.num_disparities / 2 + 15) / 16 * 16);
    cfg.min_disparity /= 2;
    cfg.speckle_window /= 4;
    return cfg;
}

}  // namespace

StereoStage::StereoStage(const StereoMatcherConfig& cfg, StageSetup& setup, Arena& arena)
    : matcher_(cfg, setup.geometry.image_size, arena),
      half_matcher_(half_config(cfg), half_of(setup.geometry.image_size), arena) {
    const cv::Size half = half_of(setup.geometry.image_size);
    half_left_ = arena.scratch_mat(half, CV_8UC1, "half-size left");
    half_right_ = arena.scratch_mat(half, CV_8UC1, "half-size right");
    half_disparity_ = arena.scratch_mat(half, CV_16SC1, "half-size disparity");
    half_confidence_ = arena.scratch_mat(half, CV_8UC1, "half-size confidence");
    disparity_ = arena.mat(setup.geometry.image_size, CV_16SC1, "disparity");
    confidence_ = arena.mat(setup.geometry.image_size, CV_8UC1, "confidence");
    swapped_disparity_ = arena.scratch_mat(setup.geometry.image_size, CV_16SC1, "pair check");
    swapped_confidence_ = arena.scratch_mat(setup.geometry.image_size, CV_8UC1, "pair check");
}

void StereoStage::match_at_half_size(FrameContext& frame) {
    halve(frame.rectified_left_gray, half_left_);
    halve(frame.rectified_right_gray, half_right_);
    half_matcher_.compute(half_left_, half_right_, half_disparity_, half_confidence_);
    const int last_x = half_disparity_.cols - 1, last_y = half_disparity_.rows - 1;
    for (int y = 0; y < disparity_.rows; ++y) {
        const int hy = std::min(y / 2, last_y);
        const auto* hd = half_disparity_.ptr<std::int16_t>(hy);
        const auto* hc = half_confidence_.ptr<std::uint8_t>(hy);
        auto* d = disparity_.ptr<std::int16_t>(y);
        auto* c = confidence_.ptr<std::uint8_t>(y);
        for (int x = 0; x < disparity_.cols; ++x) {
            const int hx = std::min(x / 2, last_x);
            d[x] = static_cast<std::int16_t>(hd[hx] > 0 ? 2 * hd[hx] : hd[hx]);  // a half-size pixel is two
            c[x] = hc[hx];
        }
    }
}

void StereoStage::run(FrameContext& frame) {
    if (frame.degradation.half_resolution_matching) match_at_half_size(frame);
    else
        matcher_.compute(frame.rectified_left_gray, frame.rectified_right_gray, disparity_, confidence_);
    frame.disparity = disparity_;
    frame.confidence = confidence_;
    frame.disparity_pixels = count_disparities(disparity_);
    // Until a filter stage says otherwise, the matcher's map is the filtered one.
    frame.disparity_filtered = disparity_;
    frame.filtered_pixels = frame.disparity_pixels;
    if (!frame.degradation.half_resolution_matching) check_pair(frame);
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
