// The diffuse stage: seed 000's piecewise isotropic diffusion. The region map (EdgeRegions: the depth
// edges of the filtered disparity joined with the segmentation's fine borders, or strong image edges
// without it), then the filtered disparity made dense inside each region (Diffusion), its Z in mm and
// a per-pixel confidence.
#pragma once

#include "algo/core/stage.hpp"
#include "algo/dense/diffusion.hpp"
#include "algo/dense/edge_regions.hpp"

namespace roomsense::algo {

class DiffuseStage final : public Stage {
public:
    DiffuseStage(const EdgeRegionsConfig& regions_cfg, const DiffusionConfig& cfg, StageSetup& setup, Arena& arena);
    void run(FrameContext& frame) override;
    void fields(const FrameContext& frame, FieldSink& sink) const override;
    void images(const FrameContext& frame, ImageSink& sink) const override;
    void facts(const FrameContext& frame, DescriptorFacts& facts) const override;

private:
    EdgeRegions regions_;
    Diffusion diffusion_;
    RectifiedGeometry geometry_;
    cv::Mat sparse_px_, region_map_, dense_px_, dense_mm_, confidence_;
};

}  // namespace roomsense::algo
