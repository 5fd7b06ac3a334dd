#include "algo/depth/filter_stage.hpp"

namespace roomsense::algo {

FilterStage::FilterStage(const HysteresisConfig& cfg, StageSetup& setup, Arena& arena)
    : filter_(cfg, setup.geometry.image_size, arena) {
    filtered_ = arena.mat(setup.geometry.image_size, CV_16SC1, "filtered disparity");
}

void FilterStage::run(FrameContext& frame) {
    frame.filter_stats = filter_.run(frame.disparity, frame.confidence, filtered_);
    frame.disparity_filtered = filtered_;
    frame.filtered_pixels = frame.filter_stats.kept_pixels;
}

void FilterStage::fields(const FrameContext& frame, FieldSink& sink) const {
    sink.object("depth");
    sink.number("filtered_fraction", frame.filtered_pixels / static_cast<double>(frame.disparity.total()), 4);
    sink.count("filter_iterations", frame.filter_stats.iterations);
}

void FilterStage::images(const FrameContext& frame, ImageSink& sink) const {
    sink.image("disparity_filtered.png", frame.disparity_filtered, ImageKind::disparity_x16);
}

void FilterStage::facts(const FrameContext& frame, DescriptorFacts& facts) const {
    facts.depth = frame.filtered_pixels > 0;
}

}  // namespace roomsense::algo
