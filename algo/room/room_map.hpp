// RoomMap: the room over a sequence (seed 000: "multi-frame processing"), in the room's own Manhattan
// frame: z up from the floor, x and y along the walls' directions, fixed by the first frame that
// registers. Each frame's room model (camera frame) is registered against the map: the rotation from its
// up and Manhattan directions (the one nearest the prediction, mod 90 degrees), the translation from
// its walls matched to the map's (one axis per wall direction) and its floor (the camera's height), and
// where the source has odometry, the motion between frames predicts both. A registered frame's walls,
// floor, ceiling and doors are merged: each wall direction keeps a few offsets seen (hypotheses, weighted
// by the frames that saw them); the room's wall is the farthest one seen in enough frames (seed 000's
// convexity assumption over the sequence: what stands in front of a wall is clutter). The fused room is
// handed back in the current camera frame, as a RoomModel and a DoorList. Passing through an open doorway
// begins a new room. Fixed memory: bounded walls, doors and rooms, the overflow counted.
#pragma once

#include "algo/core/keys.hpp"
#include "algo/room/doors.hpp"
#include "algo/room/room_model.hpp"

#include <cstdint>

namespace roomsense::algo {

struct FuseConfig {
    bool enabled = true;
    double match_m = 0.35;
    double merge_m = 0.12;
    double turn_max_deg = 25;
    double heading_sigma_deg = 3;
    double odometry_turn_sigma_deg = 0.5;
    double turn_sigma_deg = 8;
    double wall_sigma_m = 0.05;
    double wall_sigma_rel = 0.02;
    double odometry_step_sigma_m = 0.01;
    double odometry_step_sigma_rel = 0.05;
    double motion_sigma_m = 0.05;
    int wall_frames_min = 3;
    double wall_support_ratio = 0.5;
    int restart_after_frames = 5;
    double door_match_m = 0.5;
    double new_room_past_door_m = 0.3;
    double outside_wall_m = 0.3;
    bool use_odometry = true;
};

template <class V>
void describe(FuseConfig& c, V& v) {
    v("enabled", c.enabled,
      "Fuse the frames into one room (each frame's JSON and descriptor carry the fused room); false = each frame's own.");
    v("match_m", c.match_m, Range{.min = 0.01, .max = 5}, "m",
      "A frame's wall is the map's wall of its direction when their offsets differ by less than this (after the "
      "predicted motion).");
    v("merge_m", c.merge_m, Range{.min = 0.0, .max = 2}, "m",
      "Two walls of one direction in the map closer than this are one (no wall is kept twice).");
    v("turn_max_deg", c.turn_max_deg, Range{.min = 1, .max = 44}, "deg",
      "A frame registers only if its Manhattan frame is within this of the predicted heading (mod 90 degrees), and "
      "within three sigmas of the prediction and the frame together.");
    v("heading_sigma_deg", c.heading_sigma_deg, Range{.min = 0.01, .max = 45}, "deg",
      "A frame's Manhattan heading is this uncertain (1 sigma): the heading kept is the prediction and the frame's, "
      "each weighted by its certainty (a scalar Kalman filter).");
    v("odometry_turn_sigma_deg", c.odometry_turn_sigma_deg, Range{.min = 0.001, .max = 45}, "deg",
      "The odometry's turn between two frames is this uncertain (1 sigma).");
    v("turn_sigma_deg", c.turn_sigma_deg, Range{.min = 0.001, .max = 90}, "deg",
      "Without odometry (predicted to turn on as in the last steps), the robot may have turned this much otherwise "
      "between two frames (1 sigma).");
    v("wall_sigma_m", c.wall_sigma_m, Range{.min = 0.001, .max = 5}, "m",
      "A frame's wall offset is this uncertain (1 sigma), plus wall_sigma_rel of its distance: the camera's position is "
      "the prediction corrected by the walls matched, each weighted by its certainty (a Kalman filter per axis).");
    v("wall_sigma_rel", c.wall_sigma_rel, Range{.min = 0, .max = 1}, "", "See wall_sigma_m (stereo depth error grows with distance).");
    v("odometry_step_sigma_m", c.odometry_step_sigma_m, Range{.min = 0.0001, .max = 5}, "m",
      "The odometry's motion between two frames is this uncertain (1 sigma), plus odometry_step_sigma_rel of its length.");
    v("odometry_step_sigma_rel", c.odometry_step_sigma_rel, Range{.min = 0, .max = 1}, "", "See odometry_step_sigma_m.");
    v("motion_sigma_m", c.motion_sigma_m, Range{.min = 0.0001, .max = 5}, "m",
      "Without odometry, the camera may have moved this much between two frames (1 sigma).");
    v("wall_frames_min", c.wall_frames_min, Range{.min = 1, .max = 1000}, "",
      "A wall hypothesis is the room's after this many frames saw it (before that, only where nothing else is).");
    v("wall_support_ratio", c.wall_support_ratio, Range{.min = 0, .max = 1}, "",
      "The farthest wall of a direction is the room's if it was seen in at least this share of the frames of the "
      "most-seen one (seed 000's convexity over the sequence; a patch seen once through an opening is not).");
    v("restart_after_frames", c.restart_after_frames, Range{.min = 1, .max = 100000}, "",
      "This many frames in a row whose walls agree with each other but not with the map's heading (and at least "
      "half as many as the map holds) restart the room's map from them: its first frame's heading was wrong.");
    v("door_match_m", c.door_match_m, Range{.min = 0.01, .max = 5}, "m",
      "A frame's door is the map's door on the same wall when their centres along it differ by less than this.");
    v("new_room_past_door_m", c.new_room_past_door_m, Range{.min = 0, .max = 5}, "m",
      "The camera this far beyond an open doorway's or open boundary's plane, within its width, is in a new room.");
    v("outside_wall_m", c.outside_wall_m, Range{.min = 0, .max = 5}, "m",
      "A wall hypothesis the camera stands this far behind (not through a doorway) was not the room's: dropped.");
    v("use_odometry", c.use_odometry, "Predict the motion between frames from the source's odometry where it has one.");
}

// Planar wheel odometry at the frame (the source's, where it has one): the robot's pose in the
// odometry's own frame, yaw counter-clockwise seen from above. Only its change between frames is used.
struct OdometryPose {
    bool valid = false;
    double x_m = 0, y_m = 0, yaw_rad = 0;
};

// Where the camera is in the map, and whether this frame registered.
struct MapPose {
    bool registered = false;     // this frame's room was registered and merged
    bool predicted = false;      // not registered, but placed by odometry
    const char* reason = "";     // why not registered
    cv::Matx33d R = cv::Matx33d::eye();  // camera vectors to map vectors
    cv::Vec3d position{0, 0, 0};         // the camera in the map (m); z = height above the floor
    double heading_rad = 0;              // the optical axis's heading in the map (counter-clockwise from x)
    double heading_var_rad2 = 0;         // its variance
    double innovation_rad = 0;           // the frame's heading less the predicted one (registered frames)
    double position_var_m2[2] = {0, 0};  // of x and y
    int walls_matched = 0;               // the frame's walls that corrected the position
    double refused_heading_rad = 0;      // refused for its heading: the frame's own (else 0)
};

struct MapStats {
    int rooms = 0;             // rooms begun (the current one included)
    int room_id = 0;           // the current room's number (0..)
    int frames_fused = 0;      // frames merged into the current room
    int walls_kept = 0;        // wall hypotheses of the current room
    int doors_kept = 0;
    int walls_dropped = 0, doors_dropped = 0;  // overflow and walls the camera passed behind (counted over the run)
    int unregistered = 0;      // frames that did not register (over the run)
    int restarts = 0;          // maps restarted after their heading was found wrong (over the run)
};

class RoomMap {
public:
    static constexpr int kMaxWalls = 24;  // hypotheses, all directions
    static constexpr int kMaxDoors = 24;
    static constexpr int kPathLength = 512;  // camera positions kept (a ring)

    explicit RoomMap(const FuseConfig& cfg) : cfg_(cfg) {}

    // A frame in three steps. update(): registers the frame's room and merges it (or places the frame by
    // odometry alone). add_reach(): where the frame was placed, how far its points reach along each of the
    // map's directions (seen in this frame: direction_in_camera(j)); a lower bound of the room there.
    // write(): the fused room in this frame's camera frame, and its reach along the fused directions where
    // no wall is known; where the frame was not placed, the frame's own room (and `own_reach_m`).
    void update(const RoomModel& room, const DoorList& doors, const OdometryPose& odometry, std::uint64_t frame_index);
    bool placed() const { return placed_; }
    bool hands_back_fused() const { return placed_ && stats_.frames_fused > 0; }  // else write() gives the frame's own
    cv::Vec3d direction_in_camera(int j) const;
    void add_reach(const double reach_m[4]);
    void write(const RoomModel& room, const DoorList& doors, const double own_reach_m[4], const RectifiedGeometry& g,
               RoomModel& fused, DoorList& fused_doors, double fused_reach_m[4]) const;

    const MapPose& pose() const { return pose_; }
    const MapStats& stats() const { return stats_; }
    // The camera's path in the map, oldest first: positions i = 0 .. path_count() - 1.
    int path_count() const { return path_count_; }
    cv::Vec3d path(int i) const { return path_[(path_start_ + i) % kPathLength]; }
    // The current room's start in the path (positions before it were in earlier rooms), -1: before the ring.
    int room_path_start() const;

private:
    struct Wall {
        int direction = 0;       // 0..3: inward normal a_j = (1,0,0), (0,1,0), (-1,0,0), (0,-1,0)
        double offset_m = 0;     // a_j . Y + offset = 0
        double weight = 0;       // frames that saw it, capped (so that it can still move)
        int frames = 0;
        double confidence = 0;   // mean of the frames' confidences
        std::uint64_t last_frame = 0;
    };
    struct MapDoor {
        int direction = 0;
        double offset_m = 0;     // its wall's offset when seen
        double along0_m = 0, along1_m = 0, height_m = 0;  // along a_(j+1), from the floor
        double bottom_m = 0;     // its foot's height: 0 on the floor; a door seen with no floor, where it was placed
        double recess_m = 0;     // closed: the frames' recesses, weighted by their samples
        int recess_samples = 0;
        int votes[3] = {};       // frames it was seen open, closed, boundary
        double confidence = 0;
        int frames = 0;
        bool top_seen = false;
        std::uint64_t last_frame = 0;
    };

    bool register_frame(const RoomModel& room, const OdometryPose& odometry, MapPose& out) const;
    void merge(const RoomModel& room, const DoorList& doors, std::uint64_t frame_index);
    void merge_wall(int direction, double offset_m, double confidence, std::uint64_t frame_index);
    int chosen_wall(int direction) const;  // index into walls_, -1: none
    bool passed_through_opening() const;
    void drop_walls_behind_camera();
    void begin_room();
    void write_fused(const RoomModel& room, const RectifiedGeometry& g, RoomModel& fused, DoorList& fused_doors,
                     double fused_reach_m[4]) const;

    FuseConfig cfg_;
    MapPose pose_;
    MapStats stats_;
    bool have_pose_ = false;  // a frame has registered since the run began
    bool placed_ = false;     // this frame was registered or placed by odometry
    double turn_rad_ = 0;              // without odometry: the recent turn per frame, carried on
    int heading_failures_ = 0;         // frames in a row refused for their heading
    double failed_heading_rad_ = 0;    // the last refused frame's heading, moved by the odometry since
    OdometryPose last_odometry_;
    Wall walls_[kMaxWalls];
    int wall_count_ = 0;
    MapDoor doors_[kMaxDoors];
    int door_count_ = 0;
    bool has_floor_ = false;
    double ceiling_height_m_ = 0;
    int ceiling_frames_ = 0;
    double reach_bound_m_[4] = {};  // per direction: the room's offset is at least this (from the points)
    cv::Vec3d path_[kPathLength];
    int path_start_ = 0, path_count_ = 0;
    long room_begin_ = 0, path_total_ = 0;  // path positions: where the current room began, all so far
};

}  // namespace roomsense::algo
