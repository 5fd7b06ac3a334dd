#include "algo/dense/diffuse_stage.hpp"

#include "algo/depth/stereo_matcher.hpp"

#include <cstdint>

namespace roomsense::algo {

DiffuseStage::DiffuseStage(const EdgeRegionsConfig& regions_cfg, const DiffusionConfig& cfg, StageSetup& setup,
                           Arena& arena)
    : regions_(regions_cfg, setup.geometry.image_size, arena),
      diffusion_(cfg, setup.geometry.image_size, arena),
      geometry_(setup.geometry) {
    const cv::Size size = setup.geometry.image_size;
    region_map_ = arena.mat(size, CV_16UC1, "diffusion regions");
    dense_px_ = arena.mat(size, CV_32FC1, "dense disparity");
    dense_mm_ = arena.mat(size, CV_16UC1, "dense depth");
    confidence_ = arena.mat(size, CV_8UC1, "dense confidence");
    sparse_px_ = arena.scratch_mat(size, CV_32FC1, "diffusion input");
}

void DiffuseStage::run(FrameContext& frame) {
    frame.region_stats = regions_.run(frame.rectified_left_gray, frame.disparity_filtered, region_map_,
                                      frame.segmented ? &frame.fine_regions : nullptr);
    for (int y = 0; y < sparse_px_.rows; ++y) {
        const auto* d = frame.disparity_filtered.ptr<std::int16_t>(y);
        auto* s = sparse_px_.ptr<float>(y);
        for (int x = 0; x < sparse_px_.cols; ++x) s[x] = d[x] > 0 ? static_cast<float>(d[x]) / kDisparityScale : 0.0f;
    }
    frame.diffusion_stats =
        diffusion_.run(sparse_px_, region_map_, dense_px_, &confidence_,
                       frame.degradation.fewer_iterations ? diffusion_.config().degraded_max_iterations : 0);
    disparity_px_to_depth_mm(dense_px_, geometry_.fx, geometry_.baseline_m, dense_mm_, geometry_.disparity_offset_px());
    frame.diffusion_regions = region_map_;
    frame.disparity_dense = dense_px_;
    frame.depth_dense_mm = dense_mm_;
    frame.depth_confidence = confidence_;
    frame.diffused = true;
}

void DiffuseStage::fields(const FrameContext& frame, FieldSink& sink) const {
    // The diffusion: share of the image with a dense estimate, and how far its solve got.
    const double pixels = static_cast<double>(frame.disparity.total());
    sink.object("depth");
    sink.number("dense_fraction", frame.diffusion_stats.solved_pixels / pixels, 4);
    sink.number("dense_confident_fraction", frame.diffusion_stats.confident_pixels / pixels, 4);
    sink.number("diffusion_residual_px", frame.diffusion_stats.max_residual_px, 4);
    sink.flag("diffusion_converged", frame.diffusion_stats.converged);
    sink.count("diffusion_regions", frame.region_stats.regions);
}

void DiffuseStage::images(const FrameContext& frame, ImageSink& sink) const {
    sink.image("depth_dense.png", frame.depth_dense_mm, ImageKind::depth_mm);
    sink.image("depth_confidence.png", frame.depth_confidence, ImageKind::mask);
}

void DiffuseStage::facts(const FrameContext& frame, DescriptorFacts& facts) const {
    facts.dense_fraction = frame.diffusion_stats.solved_pixels / static_cast<double>(frame.disparity.total());
}

}  // namespace roomsense::algo
