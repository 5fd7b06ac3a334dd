#include "algo/room/doors_stage.hpp"

#include <opencv2/imgproc.hpp>

namespace roomsense::algo {
namespace {

const char* state_name(DoorState s) {
    switch (s) {
        case DoorState::open: return "open";
        case DoorState::closed: return "closed";
        case DoorState::boundary: return "boundary";
    }
    return "open";
}

void door_fields(FieldSink& sink, const Door& d, bool with_state, const RoomFunction* beyond, double beyond_depth_m) {
    sink.begin_element();
    sink.count("wall", d.wall);
    if (with_state) sink.text("state", state_name(d.state));
    const double centre[3] = {d.centre[0], d.centre[1], d.centre[2]};
    sink.numbers("center", centre, 3, 3);
    sink.number("width_m", d.width_m, 3);
    sink.number("height_m", d.height_m, 3);
    sink.flag("top_seen", d.top_seen);
    sink.flag("in_view", d.in_view);
    sink.number("conf", d.confidence, 2);
    const double bbox[4] = {d.bbox[0], d.bbox[1], d.bbox[2], d.bbox[3]};
    sink.numbers("bbox", bbox, 4, 1);
    if (d.state == DoorState::closed) {
        if (d.recess_samples > 0) sink.number("recess_m", d.recess_m, 3);
        else
            sink.null("recess_m");
    }
    // The function stage's guess for the space seen through it (issue: seed 000's labels beyond doorways).
    if (beyond != nullptr && d.state != DoorState::closed) {
        sink.begin_object("beyond");
        sink.text("type", room_type_name(beyond->type));
        sink.number("conf", beyond->confidence, 2);
        if (beyond_depth_m >= 0) sink.number("depth_m", beyond_depth_m, 2);
        else
            sink.null("depth_m");
        sink.end();
    }
    sink.end();
}

}  // namespace

DoorsStage::DoorsStage(const RoomConfig& room_cfg, const DoorsConfig& cfg, StageSetup& setup, Arena& arena)
    : finder_(cfg, room_cfg, setup.geometry.image_size, arena), geometry_(setup.geometry) {
    labels_ = arena.mat(setup.geometry.image_size, CV_8UC1, "pixel labels with doors");
    wall_mask_ = arena.mat(setup.geometry.image_size, CV_8UC1, "wall-like mask less doors");
    const cv::Mat one = finder_.grid(0);
    // Scratch: drawn in images() and written out at once.
    grids_ = arena.scratch_mat(cv::Size(one.cols, one.rows * kMaxRoomWalls), CV_8UC3, "door grids for --dump");
}

void DoorsStage::run(FrameContext& frame) {
    frame.doors.count = 0;
    found_.count = 0;
    frame.wall_mask_doors = cv::Mat();
    if (!frame.room_built) return;
    finder_.find(frame.room, geometry_, frame.depth_mm, frame.diffused ? frame.depth_dense_mm : cv::Mat(),
                 frame.diffused ? frame.depth_confidence : cv::Mat(), frame.rectified_left_gray, frame.doors);
    found_ = frame.doors;
    // Copies into the stage's own buffers only from images of their size (copyTo would reallocate).
    if (frame.labels.size() != labels_.size() || frame.labels.type() != labels_.type()) return;
    frame.labels.copyTo(labels_);
    const bool mask = frame.segmented && frame.wall_mask.size() == wall_mask_.size() && frame.wall_mask.type() == wall_mask_.type();
    cv::Mat no_mask;
    if (mask) frame.wall_mask.copyTo(wall_mask_);
    finder_.label(frame.room, geometry_, frame.doors, frame.depth_mm, labels_, mask ? wall_mask_ : no_mask);
    frame.labels = labels_;
    if (mask) frame.wall_mask_doors = wall_mask_;
}

void DoorsStage::fields(const FrameContext& frame, FieldSink& sink) const {
    // CONTRACT's doors (open and closed) and openings (open boundaries), in the room object.
    auto door = [&](int i, bool with_state) {
        door_fields(sink, frame.doors.doors[i], with_state, frame.function_ran ? &frame.beyond[i] : nullptr,
                    frame.beyond_depth_m[i]);
    };
    sink.object("room");
    sink.begin_array("doors");
    for (int i = 0; i < frame.doors.count; ++i)
        if (frame.doors.doors[i].state != DoorState::boundary) door(i, true);
    sink.end();
    sink.begin_array("openings");
    for (int i = 0; i < frame.doors.count; ++i)
        if (frame.doors.doors[i].state == DoorState::boundary) door(i, false);
    sink.end();
    sink.object("doors");
    sink.count("found", frame.doors.count);
    sink.count("candidates", frame.doors.candidates);
    sink.count("overflow", frame.doors.overflow);
}

void DoorsStage::images(const FrameContext& frame, ImageSink& sink) const {
    // For people: each wall's grid (floor at the bottom; one wall under the other), what each cell saw:
    // black not seen, light grey on the wall, red beyond it, green hidden by clutter, dark grey no depth;
    // the doors and openings found outlined in white.
    static const cv::Vec3b kColours[] = {{0, 0, 0}, {200, 200, 200}, {0, 0, 255}, {0, 190, 0}, {70, 70, 70}};
    cv::Mat view = grids_;  // dump-only drawing into the stage's own buffer
    const int rows = finder_.grid(0).rows;
    for (int k = 0; k < kMaxRoomWalls; ++k) {
        const cv::Mat g = finder_.grid(k);
        for (int r = 0; r < g.rows; ++r) {
            const auto* cell = g.ptr<std::uint8_t>(r);
            auto* out = view.ptr<cv::Vec3b>(k * rows + rows - 1 - r);
            for (int c = 0; c < g.cols; ++c) out[c] = kColours[cell[c] < 5 ? cell[c] : 0];
        }
        view.row(k * rows).setTo(cv::Scalar(255, 128, 0));  // the walls' separator
    }
    const double cell = finder_.cell_m();
    for (int i = 0; i < found_.count; ++i) {
        const Door& d = found_.doors[i];
        const int c0 = finder_.column_of(d.along0_m), c1 = finder_.column_of(d.along1_m);
        const int top = static_cast<int>(d.height_m / cell);
        const int base = d.wall * rows + rows - 1;
        cv::rectangle(view, cv::Point(c0, base - top), cv::Point(c1, base), cv::Scalar(255, 255, 255), 1);
    }
    sink.image("door_grids.png", view, ImageKind::picture);
    if (!frame.wall_mask_doors.empty()) sink.image("wall_mask_doors.png", frame.wall_mask_doors, ImageKind::mask);
}

void DoorsStage::facts(const FrameContext& frame, DescriptorFacts& facts) const { facts.doors = &frame.doors; }

}  // namespace roomsense::algo
