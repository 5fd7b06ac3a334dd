// DoorFinder: the room's doors and openings, on its walls (RoomModel).
// - Each wall gets a grid in its own plane (along the wall x height above the floor). Every pixel whose
//   ray meets the wall first votes in its cell: on the wall, beyond it, in front of it (clutter, which
//   hides the wall: unknown, not empty, seed 001) or no depth.
// - Open doorways and open boundaries (seeds 000 and 001): the pixels beyond the wall ("not conforming
//   to the concave room hypothesis") make empty cells. An opening is a large, scored empty rectangle
//   of the grid standing on the floor line and framed by the wall. A doorway is 0.6-1.3 m wide and at
//   least 1.8 m high; an open boundary is at least 1.4 m wide.
// - Closed doors (seed 003): the wall's ortho-image (a fixed cm per pixel) takes the left grey image's
//   edges with their orientation, and they vote in a generalized Hough transform for a door outline:
//   two jambs and a head standing on the floor line, 70-120 cm by 200-240 cm. A candidate must lie in
//   the wall's plane (a wardrobe stands in front of it); the depth's recess inside the outline is
//   reported as a confirmation.
// docs/method.md says how, step by step.
// Then the pixel labels: seen through an opening (4) and closed door (5). No allocation, no I/O.
#pragma once

#include "algo/core/arena.hpp"
#include "algo/core/keys.hpp"
#include "algo/room/room_model.hpp"

#include <opencv2/core.hpp>

#include <cmath>
#include <cstdint>

namespace roomsense::algo {

struct DoorsConfig {
    double cell_m = 0.05;
    double wall_length_max_m = 16;
    double wall_height_max_m = 3.2;
    double door_width_min_m = 0.6;
    double door_width_max_m = 1.3;
    double door_height_min_m = 1.8;
    double door_height_nominal_m = 2.1;
    double boundary_width_min_m = 1.4;
    double seen_height_min_m = 1.0;
    double open_share_min = 0.35;
    double floor_gap_max_m = 0.3;
    int max_doors = 8;
    bool closed_doors = true;
    double ortho_cell_m = 0.02;
    double closed_width_min_m = 0.7;
    double closed_width_max_m = 1.2;
    double closed_height_min_m = 2.0;
    double closed_height_max_m = 2.4;
    double edge_min = 12;
    double outline_support_min = 0.55;
    double edge_weak_min = 6;
    double on_wall_share_min = 0.5;
    bool closed_without_floor = true;
    double frame_width_m = 0.07;
    double seen_through_min_m = 0.3;
    double reveal_reach_m = 0.3;
    bool stray_beyond_is_wall = true;
};

template <class V>
void describe(DoorsConfig& c, V& v) {
    v("cell_m", c.cell_m, Range{.min = 0.01, .max = 0.5}, "m",
      "Cell of the grid in a wall's plane (seed 001's projection of the depth onto the wall).");
    v("wall_length_max_m", c.wall_length_max_m, Range{.min = 1, .max = 100}, "m",
      "The grid covers this much of a wall along it, centred on the camera (memory: length x height / cell^2).");
    v("wall_height_max_m", c.wall_height_max_m, Range{.min = 1, .max = 20}, "m",
      "The grid covers the wall from the floor up to this height.");
    v("door_width_min_m", c.door_width_min_m, Range{.min = 0.1, .max = 5}, "m",
      "A doorway is at least this wide (seed 001: 0.6-1.3 m).");
    v("door_width_max_m", c.door_width_max_m, Range{.min = 0.1, .max = 5}, "m",
      "A doorway is at most this wide; between it and boundary_width_min_m the nearer one is taken.");
    v("door_height_min_m", c.door_height_min_m, Range{.min = 0.1, .max = 5}, "m",
      "An opening whose top is seen is at least this high (seed 001: doorways 1.8-2.4 m).");
    v("door_height_nominal_m", c.door_height_nominal_m, Range{.min = 0.1, .max = 5}, "m",
      "An opening whose top is out of the image is this high where less of it is seen (the middle of seed 001's "
      "1.8-2.4 m); more where more is seen.");
    v("boundary_width_min_m", c.boundary_width_min_m, Range{.min = 0.1, .max = 20}, "m",
      "An open boundary (seed 000: a kitchen or dining area joined to a hall) is at least this wide.");
    v("seen_height_min_m", c.seen_height_min_m, Range{.min = 0.1, .max = 5}, "m",
      "An opening whose top is out of the image is taken when at least this much of it is seen.");
    v("open_share_min", c.open_share_min, Range{.min = 0, .max = 1}, "",
      "Least share of an opening's cells that see beyond the wall (the rest hidden by clutter or without depth).");
    v("floor_gap_max_m", c.floor_gap_max_m, Range{.min = 0, .max = 2}, "m",
      "An opening stands on the floor line: its lowest seen empty cell is at most this high.");
    v("max_doors", c.max_doors, Range{.min = 0, .max = 32}, "",
      "Doors and openings kept per frame (the largest); more are counted in `overflow`.");
    v("closed_doors", c.closed_doors, "Look for closed doors in the walls' ortho-images (seed 003's Hough transform).");
    v("ortho_cell_m", c.ortho_cell_m, Range{.min = 0.005, .max = 0.2}, "m",
      "Pixel of a wall's ortho-image (seed 003: the wall rendered to a fixed scale).");
    v("closed_width_min_m", c.closed_width_min_m, Range{.min = 0.1, .max = 5}, "m",
      "A closed door's outline is at least this wide (seed 003: 70-120 cm).");
    v("closed_width_max_m", c.closed_width_max_m, Range{.min = 0.1, .max = 5}, "m", "A closed door's outline is at most this wide.");
    v("closed_height_min_m", c.closed_height_min_m, Range{.min = 0.1, .max = 5}, "m",
      "A closed door's outline is at least this high (seed 003: 200-240 cm).");
    v("closed_height_max_m", c.closed_height_max_m, Range{.min = 0.1, .max = 5}, "m", "A closed door's outline is at most this high.");
    v("edge_min", c.edge_min, Range{.min = 0, .max = 180}, "grey levels",
      "Least grey-level step across an ortho-image edge for it to vote (per pixel, Sobel scaled to one level).");
    v("outline_support_min", c.outline_support_min, Range{.min = 0, .max = 1}, "",
      "Least share of each side of a door outline (jambs and head) covered by voting edges.");
    v("edge_weak_min", c.edge_weak_min, Range{.min = 0, .max = 180}, "grey levels",
      "A weaker step (at least this, under edge_min) votes too where it runs on along its own direction into one of "
      "edge_min (Canny's hysteresis, its low threshold half the high): a door's jamb is a thin line whose contrast "
      "dips along it (edge_min: no weak votes).");
    v("on_wall_share_min", c.on_wall_share_min, Range{.min = 0, .max = 1}, "",
      "Least share of a closed door's cells with depth that lie on the wall's plane (not clutter in front).");
    v("closed_without_floor", c.closed_without_floor,
      "Where no floor is found (a door seen from near, the floor out of view), look for closed doors by their jambs "
      "and head alone: heights are then taken from a floor just below the view, the door's head must be seen, and "
      "the door is door_height_nominal_m high below it.");
    v("frame_width_m", c.frame_width_m, Range{.min = 0, .max = 0.5}, "m",
      "A closed door's frame (its architrave, around the leaf on the jambs and the head) is labelled door with "
      "the leaf (label 5 is leaf and frame); door casings are about 6-9 cm. The door's width stays its leaf's.");
    v("seen_through_min_m", c.seen_through_min_m, Range{.min = 0, .max = 10}, "m",
      "An opening leads somewhere: the farthest of what is seen through it (the 90th percentile of its pixels' "
      "distance behind the wall's plane) lies farther than a wall is thick. Shallower is a niche, a gap between "
      "cabinets, or a wall placed in front of the true one.");
    v("reveal_reach_m", c.reveal_reach_m, Range{.min = 0, .max = 2}, "m",
      "An opening's side moves out by up to this to its jamb's reveal (the face of the wall's thickness, seen "
      "through the opening at its far side): the reveal's first centimetres lie within the depth's tolerance of "
      "the wall, so the grid calls them wall and the opening narrower by about the tolerance times the view's "
      "obliquity (0: the grid's edge).");
    v("stray_beyond_is_wall", c.stray_beyond_is_wall,
      "Pixels the room stage saw beyond a wall (label 4) outside every opening found are labelled wall: a wall "
      "placed a little in front of its plane, or stereo noise, more often than an opening missed.");
}

enum class DoorState : std::uint8_t { open, closed, boundary };

struct Door {
    DoorState state = DoorState::open;
    int wall = 0;           // index into RoomModel::walls
    cv::Vec3d centre;       // camera frame, m: the middle of the opening on the wall's plane
    cv::Vec3d corners[4];   // bottom-left, bottom-right, top-right, top-left as seen from the room
    double width_m = 0, height_m = 0;
    bool top_seen = false;  // the head (or the opening's top) is in the image; else height_m is what is seen
    double confidence = 0;  // 0..1
    double along0_m = 0, along1_m = 0;  // its extent along the wall's grid axis
    float bbox[4] = {};     // x0, y0, x1, y1 in the image, clipped to it
    double recess_m = 0;    // closed doors: median depth behind the wall's plane inside the outline (> 0: recessed)
    int recess_samples = 0;
    bool in_view = true;    // some of it projects into the image (a fused room's door may be out of view)
};

// The image box (bbox) of the door's rectangle from its corners, clipped to the image; false (and a zero
// box) when none of it is in view.
bool set_image_box(Door& d, const RectifiedGeometry& g);

struct DoorList {
    int count = 0;
    int overflow = 0;
    Door doors[32];
    int candidates = 0;  // outlines and rectangles looked at
};

class DoorFinder {
public:
    DoorFinder(const DoorsConfig& cfg, const RoomConfig& room_cfg, cv::Size size, Arena& arena);

    // `depth_mm`: measured depth (CV_16UC1, 0 = none); `dense_mm`, `confidence`: the diffused depth and its
    // confidence (or empty), used where nothing was measured as the room's labels do; `gray`: the
    // rectified left image (CV_8UC1, or empty: no closed doors).
    void find(const RoomModel& room, const RectifiedGeometry& g, const cv::Mat& depth_mm, const cv::Mat& dense_mm,
              const cv::Mat& confidence, const cv::Mat& gray, DoorList& out);

    // Relabels `labels` (the room's, CV_8UC1) in place: pixels whose ray crosses an opening's rectangle
    // and that are not in front of the wall are seen through it (4); those on a closed door and its frame
    // (frame_width_m around the leaf) are 5 (clutter
    // too unless `depth_mm`, CV_16UC1 or empty, measured it off the door's plane: a mark on the door, not
    // an object before it); with stray_beyond_is_wall, the room's other 4s are wall.
    // `wall_mask` (CV_8UC1, or empty): the same pixels are cleared in it (they are not wall-like).
    void label(const RoomModel& room, const RectifiedGeometry& g, const DoorList& doors, const cv::Mat& depth_mm,
               cv::Mat& labels, cv::Mat& wall_mask) const;

    // The last find()'s grid of wall `k` (CV_8UC1, Cell values, row 0 at the floor), for people.
    enum Cell : std::uint8_t { kNotSeen = 0, kOnWall = 1, kBeyond = 2, kHidden = 3, kNoDepth = 4 };
    cv::Mat grid(int k) const { return k >= 0 && k < kMaxRoomWalls ? state_[k] : cv::Mat(); }
    double cell_m() const { return cfg_.cell_m; }
    int column_of(double along_m) const { return static_cast<int>(std::floor(along_m / cfg_.cell_m)) + cols_ / 2; }

private:
    struct WallFrame {
        cv::Vec3d n, along, rise, origin;  // X = origin + a along + c rise, on the wall plane
        double height_per_rise = 1, height_per_along = 0, height_at_origin = 0;  // height above the floor
        bool ok = false;
    };
    WallFrame frame_of(const RoomModel& room, int k) const;
    cv::Vec3d point_at(const WallFrame& f, double along_m, double height_m) const;
    void fill_grids(const RoomModel& room, const RectifiedGeometry& g, const cv::Mat& depth_mm, const cv::Mat& dense_mm,
                    const cv::Mat& confidence);
    void find_openings(const RoomModel& room, const RectifiedGeometry& g, int k, const cv::Mat& depth_mm,
                       const cv::Mat& dense_mm, const cv::Mat& confidence, DoorList& out);
    double seen_through_m(const RoomModel& room, const RectifiedGeometry& g, const Door& d, const cv::Mat& depth_mm,
                          const cv::Mat& dense_mm, const cv::Mat& confidence) const;
    template <class Visit>
    void visit_wall_pixels(const RoomModel& room, const RectifiedGeometry& g, int k, int x0, int y0, int x1, int y1,
                           const cv::Mat& depth_mm, const cv::Mat& dense_mm, const cv::Mat& confidence,
                           Visit&& visit) const;
    // Where the opening `d`'s side (0: along0_m, 1: along1_m) is by its jamb's reveal, or the side as it is.
    double reveal_side_m(const RoomModel& room, const RectifiedGeometry& g, const Door& d, int side,
                         const cv::Mat& depth_mm, const cv::Mat& dense_mm, const cv::Mat& confidence);
    void find_closed(const RoomModel& room, const RectifiedGeometry& g, int k, const cv::Mat& gray,
                     const cv::Mat& depth_mm, DoorList& out);
    bool add(const RectifiedGeometry& g, int k, DoorState state, double a0, double a1, double bottom_m, double top_m,
             bool top_seen, double confidence, DoorList& out) const;
    double along_m(int column) const { return (column - cols_ / 2) * cfg_.cell_m; }

    // Heights are above this plane: the room's floor, or where it has none, a floor just below the view
    // (closed_without_floor; a datum only, it hides nothing).
    const CameraPlane& floor_of(const RoomModel& room) const { return room.has_floor ? room.floor.plane : datum_; }
    bool provisional_floor(const RoomModel& room, const RectifiedGeometry& g);

    DoorsConfig cfg_;
    CameraPlane datum_;
    bool floorless_ = false;  // the last find() looked for doors above datum_
    double tolerance_m_, tolerance_rel_;
    int dense_confidence_min_;
    cv::Size size_;
    int cols_ = 0, rows_ = 0;
    WallFrame frames_[kMaxRoomWalls];
    cv::Mat counts_[kMaxRoomWalls];  // CV_16UC4: on, beyond, hidden, no depth per cell
    cv::Mat state_[kMaxRoomWalls];   // CV_8UC1 Cell
    int *beyond_sum_ = nullptr, *on_sum_ = nullptr, *none_sum_ = nullptr;  // per column, from the floor up
    int* seen_through_bins_ = nullptr;  // seen_through_m()'s histogram, and reveal_side_m()'s
    struct Candidate {
        int c0, c1, top, score, beyond, evidence;
    };
    static constexpr int kMaxCandidates = 4096;
    Candidate* candidates_ = nullptr;
    int ortho_cols_ = 0, ortho_rows_ = 0;
    cv::Mat ortho_, grad_x_, grad_y_;  // the wall's ortho-image (sampled or not) and its gradients
    cv::Mat edge_class_;               // CV_8UC1 per ortho pixel: its jamb and head votes, strong and weak
    cv::Mat vertical_, horizontal_;    // CV_32SC1 column- and row-wise running sums of the voting edges
    cv::Mat sampled_vertical_, sampled_horizontal_;
    float *ortho_u_ = nullptr, *ortho_v_ = nullptr;
    bool* jamb_ok_ = nullptr;  // per ortho column, at the height being searched  // two rows of the ortho pixels' image positions  // ... and of the pixels sampled (in the image, on the wall)
};

}  // namespace roomsense::algo
