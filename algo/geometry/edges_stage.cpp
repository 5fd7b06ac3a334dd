#include "algo/geometry/edges_stage.hpp"

#include "algo/depth/stereo_matcher.hpp"

#include <cstdint>

namespace roomsense::algo {

EdgesStage::EdgesStage(const EdgesConfig& cfg, StageSetup& setup, Arena& arena)
    : edges_(cfg, setup.geometry.image_size, arena) {
    measured_px_ = arena.scratch_mat(setup.geometry.image_size, CV_32FC1, "edges input");
    labels_ = arena.mat(setup.geometry.image_size, CV_8UC1, "edge labels");
    regions_ = arena.mat(setup.geometry.image_size, CV_16UC1, "surface regions");
}

void EdgesStage::run(FrameContext& frame) {
    const cv::Mat* disparity = &frame.disparity_dense;
    if (!frame.diffused) {
        for (int y = 0; y < measured_px_.rows; ++y) {
            const auto* d = frame.disparity_filtered.ptr<std::int16_t>(y);
            auto* s = measured_px_.ptr<float>(y);
            for (int x = 0; x < measured_px_.cols; ++x)
                s[x] = d[x] > 0 ? static_cast<float>(d[x]) / kDisparityScale : 0.0f;
        }
        disparity = &measured_px_;
    }
    frame.edge_stats = edges_.run(*disparity, labels_, regions_);
    frame.edge_labels = labels_;
    frame.surface_regions = regions_;
    frame.edges_found = true;
}

void EdgesStage::fields(const FrameContext& frame, FieldSink& sink) const {
    const EdgeStats& s = frame.edge_stats;
    const double pixels = static_cast<double>(frame.edge_labels.total());
    sink.object("edges");
    sink.number("occluding_fraction", (s.pixels[kEdgeOccludingFront] + s.pixels[kEdgeOccludingBack]) / pixels, 4);
    sink.number("convex_fraction", s.pixels[kEdgeConvex] / pixels, 4);
    sink.number("concave_fraction", s.pixels[kEdgeConcave] / pixels, 4);
    sink.count("chains", s.chains);
    sink.count("surface_regions", s.regions);
    sink.count("region_overflow", s.region_overflow);
}

void EdgesStage::images(const FrameContext& frame, ImageSink& sink) const {
    sink.image("edges.png", frame.edge_labels, ImageKind::classes);
    sink.image("surface_regions.png", frame.surface_regions, ImageKind::region_ids);
}

}  // namespace roomsense::algo
