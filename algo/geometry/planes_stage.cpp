#include "algo/geometry/planes_stage.hpp"

namespace roomsense::algo {

PlanesStage::PlanesStage(const PlanesConfig& cfg, StageSetup& setup, Arena& arena)
    : segmentation_(cfg, setup.geometry, setup.geometry.image_size, arena) {
    // Scratch: filled in images() and written out at once.
    plane_ids_ = arena.scratch_mat(setup.geometry.image_size, CV_16UC1, "plane ids");
}

void PlanesStage::run(FrameContext& frame) {
    const bool dense = frame.diffused;
    frame.plane_stats = segmentation_.run(frame.disparity_filtered, dense ? frame.disparity_dense : cv::Mat(),
                                          dense ? frame.depth_confidence : cv::Mat());
    frame.planes = segmentation_.planes();
    frame.plane_count = segmentation_.plane_count();
    frame.plane_cells = segmentation_.cell_planes();
    frame.plane_cell_px = segmentation_.cell_px();
}

void PlanesStage::fields(const FrameContext& frame, FieldSink& sink) const {
    sink.object("planes");
    sink.count("planes", frame.plane_stats.planes);
    sink.count("cells_with_depth", frame.plane_stats.cells_with_depth);
    sink.count("planar_cells", frame.plane_stats.planar_cells);
    sink.count("cells_in_planes", frame.plane_stats.cells_in_planes);
    sink.count("merges", frame.plane_stats.merges);
    sink.count("strips", frame.plane_stats.strips);
    sink.count("fits_failed", frame.plane_stats.fits_failed);
    sink.count("overflow", frame.plane_stats.overflow);
    // The largest surfaces (at most 12, to keep the line short), for people and tools.
    sink.begin_array("largest");
    for (int i = 0; i < frame.plane_count && i < 12; ++i) {
        const Plane& p = frame.planes[i];
        sink.begin_element();
        const double n[3] = {p.camera.n[0], p.camera.n[1], p.camera.n[2]};
        sink.numbers("n", n, 3, 3);
        sink.number("d", p.camera.d, 3);
        sink.count("cells", p.cells);
        sink.number("rms_px", p.rms_px, 3);
        sink.end();
    }
    sink.end();
}

void PlanesStage::images(const FrameContext& frame, ImageSink& sink) const {
    // Dump-only: each pixel gets its cell's plane id (1.., 0 = none).
    cv::Mat ids = plane_ids_;  // a header over the same buffer
    const int s = frame.plane_cell_px;
    for (int y = 0; y < ids.rows; ++y) {
        auto* out = ids.ptr<std::uint16_t>(y);
        const auto* cells = frame.plane_cells.ptr<std::uint8_t>(y / s);
        for (int x = 0; x < ids.cols; ++x) out[x] = cells[x / s];
    }
    sink.image("planes.png", ids, ImageKind::region_ids);
}

}  // namespace roomsense::algo
