#include "algo/image/reflectance_stage.hpp"

namespace roomsense::algo {

ReflectanceStage::ReflectanceStage(const ReflectanceConfig& cfg, StageSetup& setup, Arena& arena)
    : reflectance_(cfg, setup.geometry.image_size, arena) {}

void ReflectanceStage::run(FrameContext& frame) {
    // The rectified left image is on the disparity's pixel grid (the left view): no registration needed.
    frame.reflectance_stats = reflectance_.run(frame.rectified_left);
    frame.gradient_x = reflectance_.gradient_x();
    frame.gradient_y = reflectance_.gradient_y();
    frame.chroma_r = reflectance_.chroma_r();
    frame.chroma_g = reflectance_.chroma_g();
    frame.smoothed_gray = reflectance_.smoothed_gray();
    frame.segmented = true;
}

void ReflectanceStage::fields(const FrameContext& frame, FieldSink& sink) const {
    sink.object("walls");
    sink.number("reflectance_fraction", frame.reflectance_stats.reflectance_fraction, 3);
    sink.flag("colour", frame.reflectance_stats.colour);
}

}  // namespace roomsense::algo
