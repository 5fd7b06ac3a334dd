#include "algo/image/texture_stage.hpp"

namespace roomsense::algo {

TextureStage::TextureStage(const TextureConfig& cfg, StageSetup& setup, Arena& arena)
    : texture_(cfg, setup.geometry.image_size, arena) {
    wall_mask_ = arena.mat(setup.geometry.image_size, CV_8UC1, "wall mask");
}

void TextureStage::run(FrameContext& frame) {
    const int candidates = texture_.run(frame.smoothed_gray, frame.regions, frame.segment_stats.regions, wall_mask_);
    frame.wall_mask = wall_mask_;
    // The mask is the union of the wall-like candidates: their areas give its share, no pass over it.
    frame.wall_regions = 0;
    int wall = 0;
    for (int i = 0; i < candidates; ++i) {
        const auto& c = texture_.candidates()[i];
        frame.wall_regions += c.wall_like;
        if (c.wall_like) wall += c.area;
    }
    frame.wall_fraction = static_cast<double>(wall) / static_cast<double>(wall_mask_.total());
}

void TextureStage::fields(const FrameContext& frame, FieldSink& sink) const {
    sink.object("walls");
    sink.count("wall_regions", frame.wall_regions);
    sink.number("wall_fraction", frame.wall_fraction, 4);
}

void TextureStage::images(const FrameContext& frame, ImageSink& sink) const {
    sink.image("wall_mask.png", frame.wall_mask, ImageKind::mask);
}

void TextureStage::facts(const FrameContext& frame, DescriptorFacts& facts) const {
    facts.wall_fraction = frame.wall_fraction;
}

}  // namespace roomsense::algo
