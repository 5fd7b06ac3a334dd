#include "algo/image/segment_stage.hpp"

namespace roomsense::algo {

SegmentStage::SegmentStage(const SegmenterConfig& cfg, StageSetup& setup, Arena& arena)
    : segmenter_(cfg, setup.geometry.image_size, arena) {
    regions_ = arena.mat(setup.geometry.image_size, CV_16UC1, "segmentation regions");
    fine_regions_ = arena.mat(setup.geometry.image_size, CV_16UC1, "segmentation regions");
}

void SegmentStage::run(FrameContext& frame) {
    frame.segment_stats =
        segmenter_.run(frame.gradient_x, frame.gradient_y, frame.chroma_r, frame.chroma_g, regions_, &fine_regions_);
    frame.regions = regions_;
    frame.fine_regions = fine_regions_;
}

void SegmentStage::fields(const FrameContext& frame, FieldSink& sink) const {
    sink.object("walls");
    sink.count("regions", frame.segment_stats.regions);
}

void SegmentStage::images(const FrameContext& frame, ImageSink& sink) const {
    sink.image("regions.png", frame.regions, ImageKind::region_ids);
}

}  // namespace roomsense::algo
