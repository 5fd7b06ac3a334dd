#include "algo/room/room_stage.hpp"

#include <cmath>

namespace roomsense::algo {
namespace {

void plane_fields(FieldSink& sink, const CameraPlane& p) {
    const double n[3] = {p.n[0], p.n[1], p.n[2]};
    sink.numbers("n", n, 3, 4);
    sink.number("d", p.d, 3);
}

void surface_or_null(FieldSink& sink, const char* key, bool present, const RoomSurface& s) {
    if (!present) {
        sink.null(key);
        return;
    }
    sink.begin_object(key);
    plane_fields(sink, s.plane);
    sink.number("conf", s.confidence, 2);
    sink.end();
}

void metres_or_null(FieldSink& sink, const char* key, double m) {
    if (m > 0) sink.number(key, m, 3);
    else
        sink.null(key);
}

}  // namespace

RoomStage::RoomStage(const RoomConfig& cfg, StageSetup& setup, Arena& arena)
    : builder_(cfg, setup.geometry.image_size, arena), geometry_(setup.geometry) {
    labels_ = arena.mat(setup.geometry.image_size, CV_8UC1, "pixel labels");
}

void RoomStage::run(FrameContext& frame) {
    frame.room = builder_.build(frame.planes, frame.plane_count, frame.plane_cells, frame.plane_cell_px, frame.depth_mm,
                                frame.segmented ? frame.wall_mask : cv::Mat(), geometry_, frame.rectified_left_gray);
    builder_.label(frame.room, geometry_, frame.depth_mm, frame.diffused ? frame.depth_dense_mm : cv::Mat(),
                   frame.diffused ? frame.depth_confidence : cv::Mat(), labels_,
                   frame.segmented ? frame.regions : cv::Mat(), frame.segmented ? frame.wall_mask : cv::Mat());
    frame.labels = labels_;
    frame.room_built = true;
}

void RoomStage::fields(const FrameContext& frame, FieldSink& sink) const {
    // CONTRACT's room object; its type comes with the function stage, its doors with theirs.
    const RoomModel& r = frame.room;
    sink.object("room");
    surface_or_null(sink, "floor", r.has_floor, r.floor);
    surface_or_null(sink, "ceiling", r.has_ceiling, r.ceiling);
    sink.begin_array("walls");
    for (int i = 0; i < r.wall_count; ++i) {
        sink.begin_element();
        sink.count("id", i);
        plane_fields(sink, r.walls[i].plane);
        sink.number("conf", r.walls[i].confidence, 2);
        sink.end();
    }
    sink.end();
    sink.begin_object("dims_m");
    metres_or_null(sink, "width", r.width_m);
    metres_or_null(sink, "depth", r.depth_m);
    metres_or_null(sink, "height", r.height_m);
    sink.end();
    // The camera against the room (radians; the summary says degrees).
    sink.begin_object("camera");
    metres_or_null(sink, "height_m", r.camera_height_m);
    if (r.has_floor) {
        sink.number("pitch_rad", r.pitch_deg * 3.14159265358979323846 / 180.0, 4);
        sink.number("roll_rad", r.roll_deg * 3.14159265358979323846 / 180.0, 4);
    } else {
        sink.null("pitch_rad");
        sink.null("roll_rad");
    }
    sink.end();
}

void RoomStage::images(const FrameContext& frame, ImageSink& sink) const {
    sink.image("labels.png", frame.labels, ImageKind::labels);
}

void RoomStage::facts(const FrameContext& frame, DescriptorFacts& facts) const { facts.room = &frame.room; }

}  // namespace roomsense::algo
