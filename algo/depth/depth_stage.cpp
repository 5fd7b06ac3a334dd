#include "algo/depth/depth_stage.hpp"

#include "algo/depth/stereo_matcher.hpp"

namespace roomsense::algo {

DepthStage::DepthStage(StageSetup& setup, Arena& arena) : geometry_(setup.geometry) {
    depth_mm_ = arena.mat(setup.geometry.image_size, CV_16UC1, "depth");
}

void DepthStage::run(FrameContext& frame) {
    disparity_to_depth_mm(frame.disparity_filtered, geometry_.fx, geometry_.baseline_m, depth_mm_,
                          geometry_.disparity_offset_px());
    frame.depth_mm = depth_mm_;
}

}  // namespace roomsense::algo
