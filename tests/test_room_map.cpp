// The room over a sequence (RoomMap) on frames made from a known box room 4 x 5 m: one frame is its own
// room; a camera turning on the spot sees the walls in turn and the fused room gets all four and its
// dimensions; a moving camera is tracked (with and without odometry); clutter in front of a wall gives
// way to the wall; a frame whose heading disagrees is refused and changes nothing; passing through an
// open doorway begins a new room; the fixed capacities count their overflow.
#include "algo/room/room_map.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

using namespace roomsense::algo;

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kWidth = 4, kDepth = 5;

RectifiedGeometry geometry() {
    RectifiedGeometry g;
    g.image_size = cv::Size(320, 240);
    g.fx = g.fy = 160;
    g.cx = 159.5, g.cy = 119.5;
    return g;
}

// The world: x in [0, 4], y in [0, 5], z up. Wall k's inward normal and offset (n . Y + o = 0).
struct WorldWall {
    cv::Vec3d n;
    double o;
};
const WorldWall kWalls[4] = {{{1, 0, 0}, 0}, {{0, 1, 0}, 0}, {{-1, 0, 0}, kWidth}, {{0, -1, 0}, kDepth}};

struct Camera {
    cv::Vec3d position{2, 2.5, 0.4};
    double heading_rad = 0;  // optical axis, counter-clockwise from world x
    // Camera vectors to world: x right, y down, z forward.
    cv::Matx33d R() const {
        const double c = std::cos(heading_rad), s = std::sin(heading_rad);
        return cv::Matx33d(s, 0, c, -c, 0, s, 0, -1, 0);
    }
    cv::Vec3d to_camera(const cv::Vec3d& v_world) const { return R().t() * v_world; }
};

// The frame's room as the room stage would give it: the walls the camera faces (within `fov_deg`/2 of the
// optical axis, their normal against it), `offset_error_m` added to each, the floor, the Manhattan
// directions in the frame's own order (starting at world direction `first`).
RoomModel frame_room(const Camera& cam, double fov_deg = 100, double offset_error_m = 0, int first = 1) {
    RoomModel r;
    r.found = r.has_floor = r.up_measured = true;
    r.up = cam.to_camera({0, 0, 1});
    r.floor.plane = {r.up, cam.position[2]};
    r.floor.confidence = 0.8;
    const cv::Vec3d forward(std::cos(cam.heading_rad), std::sin(cam.heading_rad), 0);
    for (int k = 0; k < 4; ++k) r.directions[k] = cam.to_camera(kWalls[(k + first) % 4].n);
    for (int k = 0; k < 4; ++k) {
        const WorldWall& w = kWalls[k];
        if (-w.n.dot(forward) < std::cos(fov_deg / 2 * kPi / 180)) continue;
        RoomSurface& s = r.walls[r.wall_count];
        s.plane = {cam.to_camera(w.n), w.o + w.n.dot(cam.position) + offset_error_m};
        s.confidence = 0.7;
        r.wall_direction[r.wall_count++] = (k - first + 4) % 4;
    }
    return r;
}

struct Sequence {
    RoomMap map{FuseConfig{}};
    RoomModel fused;
    DoorList fused_doors;
    double reach[4] = {};
    std::uint64_t frame = 0;
    // `lower`: how far the frame's points reach along each of the map's directions (0: not measured).
    void step(const RoomModel& room, const DoorList& doors = DoorList{}, const OdometryPose& odo = OdometryPose{},
              const double* lower = nullptr) {
        const double none[4] = {};
        map.update(room, doors, odo, frame++);
        map.add_reach(lower != nullptr ? lower : none);
        map.write(room, doors, none, geometry(), fused, fused_doors, reach);
    }
};

// The fused wall facing like world wall k, as a plane in the camera frame, or null.
const RoomSurface* fused_wall(const RoomModel& fused, const Camera& cam, int k) {
    const cv::Vec3d n = cam.to_camera(kWalls[k].n);
    for (int i = 0; i < fused.wall_count; ++i)
        if (fused.walls[i].plane.n.dot(n) > std::cos(5 * kPi / 180)) return &fused.walls[i];
    return nullptr;
}

void expect_walls_true(const RoomModel& fused, const Camera& cam, double tol_m, double tol_deg = 1) {
    for (int k = 0; k < 4; ++k) {
        const RoomSurface* w = fused_wall(fused, cam, k);
        if (w == nullptr) continue;
        EXPECT_NEAR(w->plane.d, kWalls[k].o + kWalls[k].n.dot(cam.position), tol_m) << "wall " << k;
        EXPECT_GT(w->plane.n.dot(cam.to_camera(kWalls[k].n)), std::cos(tol_deg * kPi / 180)) << "wall " << k;
    }
}

}  // namespace

TEST(RoomMap, OneFrameIsTheFramesOwnRoom) {
    Camera cam;
    cam.heading_rad = 0.3;
    const RoomModel room = frame_room(cam);
    ASSERT_EQ(room.wall_count, 1);
    Sequence run;
    run.step(room);
    EXPECT_TRUE(run.map.pose().registered);
    EXPECT_EQ(run.map.stats().frames_fused, 1);
    ASSERT_EQ(run.fused.wall_count, 1);
    EXPECT_LT(cv::norm(run.fused.walls[0].plane.n - room.walls[0].plane.n), 1e-9);
    EXPECT_NEAR(run.fused.walls[0].plane.d, room.walls[0].plane.d, 1e-9);
    EXPECT_LT(cv::norm(run.fused.floor.plane.n - room.floor.plane.n), 1e-9);
    EXPECT_NEAR(run.fused.floor.plane.d, room.floor.plane.d, 1e-9);
    EXPECT_LT(run.fused.width_m, 0);  // one wall: no dimension
}

TEST(RoomMap, ACeilingWithoutAnyFloorIsTheFramesOwn) {
    // No floor seen yet: the map holds no ceiling height, but the frame's ceiling is reported as seen.
    Camera cam;
    cam.heading_rad = 0.3;
    RoomModel room = frame_room(cam);
    room.has_floor = false;
    room.has_ceiling = true;
    room.ceiling.plane = {-room.up, 2.1};
    room.ceiling.confidence = 0.6;
    Sequence run;
    run.step(room);
    EXPECT_FALSE(run.fused.has_floor);
    ASSERT_TRUE(run.fused.has_ceiling);
    EXPECT_NEAR(run.fused.ceiling.plane.d, 2.1, 1e-9);
    EXPECT_LT(cv::norm(run.fused.ceiling.plane.n + room.up), 1e-6);
    EXPECT_LT(run.fused.height_m, 0);  // no floor: no height
}

TEST(RoomMap, TurningOnTheSpotSeesEveryWallAndTheRoomsSize) {
    Sequence run;
    Camera cam;
    for (int i = 0; i < 40; ++i) {  // 10 degrees a frame, without odometry
        cam.heading_rad = i * 10 * kPi / 180;
        run.step(frame_room(cam, 100, 0.02 * std::sin(i * 1.7)));
        EXPECT_TRUE(run.map.pose().registered) << i << ": " << run.map.pose().reason;
        expect_walls_true(run.fused, cam, 0.05, 2);  // without odometry the heading lags the turn a little
    }
    EXPECT_EQ(run.fused.wall_count, 4);
    const double dims[2] = {run.fused.width_m, run.fused.depth_m};
    EXPECT_NEAR(std::min(dims[0], dims[1]), kWidth, 0.05);
    EXPECT_NEAR(std::max(dims[0], dims[1]), kDepth, 0.05);
    EXPECT_EQ(run.map.stats().frames_fused, 40);
    EXPECT_LE(run.map.stats().walls_kept, 4);  // each wall once: no duplicate
}

TEST(RoomMap, AMovingCameraIsTrackedByTheWallsAndTheOdometry) {
    for (const bool odometry : {false, true}) {
        Sequence run;
        Camera cam;
        cam.position = {1.0, 1.0, 0.4};
        cam.heading_rad = 0.5;
        OdometryPose odo;  // the odometry's frame: its origin and heading at the start
        for (int i = 0; i < 60; ++i) {
            if (odometry) {
                const double h = cam.heading_rad - 0.5;
                const cv::Vec3d d = cam.position - cv::Vec3d(1.0, 1.0, 0.4);
                odo = OdometryPose{true, std::cos(-0.5) * d[0] - std::sin(-0.5) * d[1],
                                   std::sin(-0.5) * d[0] + std::cos(-0.5) * d[1], h};
            }
            run.step(frame_room(cam, 120), DoorList{}, odo);
            ASSERT_TRUE(run.map.pose().registered) << i << ": " << run.map.pose().reason;
            // Without odometry an axis no wall shows is not tracked: walls seen across it drift apart.
            expect_walls_true(run.fused, cam, odometry ? 0.05 : 0.3, odometry ? 1 : 2);
            // A loop: 4 cm forward and 6 degrees left a frame.
            cam.position += 0.04 * cv::Vec3d(std::cos(cam.heading_rad), std::sin(cam.heading_rad), 0);
            cam.heading_rad += 6 * kPi / 180;
        }
        EXPECT_EQ(run.fused.wall_count, 4) << "odometry " << odometry;
    }
}

TEST(RoomMap, ClutterInFrontOfAWallGivesWayToTheWall) {
    Sequence run;
    Camera cam;
    cam.heading_rad = 0;                                              // facing the wall x = 4
    for (int i = 0; i < 6; ++i) run.step(frame_room(cam, 60, -1.0));  // a cabinet 1 m in front of it
    ASSERT_EQ(run.fused.wall_count, 1);
    EXPECT_NEAR(run.fused.walls[0].plane.d, 1.0, 1e-6);
    for (int i = 0; i < 6; ++i) run.step(frame_room(cam, 60, 0.0));  // the wall itself, seen as often
    ASSERT_EQ(run.fused.wall_count, 1);
    EXPECT_NEAR(run.fused.walls[0].plane.d, 2.0, 0.02);  // the farthest well-supported: the wall
    // A patch seen once farther still (through an opening) is not the room's wall.
    run.step(frame_room(cam, 60, 2.0));
    EXPECT_NEAR(run.fused.walls[0].plane.d, 2.0, 0.02);
}

TEST(RoomMap, AFrameWithoutAWallIsPlacedByItsOdometry) {
    Sequence run;
    Camera cam;
    cam.heading_rad = 0.1;
    OdometryPose odo{true, 0, 0, 0};
    for (int i = 0; i < 3; ++i) run.step(frame_room(cam, 100), DoorList{}, odo);
    // 20 cm forward and 12 degrees left, facing furniture: no wall in the frame.
    cam.position += 0.2 * cv::Vec3d(std::cos(cam.heading_rad), std::sin(cam.heading_rad), 0);
    cam.heading_rad += 12 * kPi / 180;
    odo = OdometryPose{true, 0.2, 0, 12 * kPi / 180};
    RoomModel blind = frame_room(cam, 100);
    blind.wall_count = 0;
    run.step(blind, DoorList{}, odo);
    EXPECT_FALSE(run.map.pose().registered);
    EXPECT_TRUE(run.map.pose().predicted);
    ASSERT_EQ(run.fused.wall_count, 1);
    expect_walls_true(run.fused, cam, 0.02, 0.5);  // the map's wall, where it now is from the camera
    EXPECT_EQ(run.map.stats().frames_fused, 3);    // placed, not merged
}

TEST(RoomMap, AFrameWhoseHeadingDisagreesIsRefusedAndChangesNothing) {
    Sequence run;
    Camera cam;
    cam.heading_rad = 0.2;
    for (int i = 0; i < 5; ++i) run.step(frame_room(cam));
    const double d = run.fused.walls[0].plane.d;
    RoomModel wrong = frame_room(cam);
    // The frame misread the room's directions by 30 degrees (its walls and directions turned about up).
    const cv::Vec3d up = wrong.up;
    auto turn = [&](const cv::Vec3d& v) {
        const double a = 30 * kPi / 180;
        return v * std::cos(a) + up.cross(v) * std::sin(a) + up * up.dot(v) * (1 - std::cos(a));
    };
    for (auto& k : wrong.directions) k = turn(k);
    for (int i = 0; i < wrong.wall_count; ++i) wrong.walls[i].plane.n = turn(wrong.walls[i].plane.n);
    run.step(wrong);
    EXPECT_FALSE(run.map.pose().registered);
    EXPECT_STRNE(run.map.pose().reason, "");
    EXPECT_EQ(run.map.stats().frames_fused, 5);
    EXPECT_EQ(run.map.stats().unregistered, 1);
    // It hands back the frame's own room (no odometry to place the map by).
    EXPECT_LT(cv::norm(run.fused.walls[0].plane.n - wrong.walls[0].plane.n), 1e-9);
    run.step(frame_room(cam));
    EXPECT_TRUE(run.map.pose().registered);
    EXPECT_NEAR(run.fused.walls[0].plane.d, d, 1e-6);
}

TEST(RoomMap, PassingThroughAnOpenDoorwayBeginsANewRoom) {
    Sequence run;
    Camera cam;
    cam.position = {2, 3.5, 0.4};
    cam.heading_rad = kPi / 2;  // facing the wall y = 5, which has a doorway x in [1.6, 2.4]
    OdometryPose odo{true, 0, 0, 0};
    for (int i = 0; i < 30; ++i) {
        RoomModel room = frame_room(cam, 60);
        DoorList doors;
        const double ahead = kDepth - cam.position[1];
        if (ahead > 0.5 && room.wall_count == 1) {  // the doorway, while the wall is ahead
            Door& d = doors.doors[doors.count++];
            d.state = DoorState::open;
            d.wall = 0;
            const cv::Vec3d bl(1.6, kDepth, 0), br(2.4, kDepth, 0);
            d.corners[0] = cam.to_camera(bl - cam.position);
            d.corners[1] = cam.to_camera(br - cam.position);
            d.corners[2] = cam.to_camera(br + cv::Vec3d(0, 0, 2) - cam.position);
            d.corners[3] = cam.to_camera(bl + cv::Vec3d(0, 0, 2) - cam.position);
            d.width_m = 0.8, d.height_m = 2, d.top_seen = true, d.confidence = 0.9;
        } else {
            room.wall_count = 0;  // through the doorway: nothing of this room's walls in the frame
        }
        run.step(room, doors, odo);
        cam.position[1] += 0.1;
        odo.x_m += 0.1;
    }
    EXPECT_GE(cam.position[1], kDepth + 0.5);
    EXPECT_EQ(run.map.stats().rooms, 2);
    EXPECT_EQ(run.map.stats().room_id, 1);
    EXPECT_EQ(run.map.stats().frames_fused, 0);  // nothing of the new room seen yet
}

TEST(RoomMap, ADoorsHeightIsItsLargestLowerBoundUntilItsHeadIsSeen) {
    // A closed door 2.05 m high in the wall y = 5, x in [1.6, 2.4]. Frames that do not see its head give
    // what they see of it (less as the camera comes nearer); one that sees the head gives the height.
    Sequence run;
    Camera cam;
    cam.heading_rad = kPi / 2;
    OdometryPose odo{true, 0, 0, 0};
    const auto door = [&](double seen_height_m, bool top_seen) {
        DoorList doors;
        Door& d = doors.doors[doors.count++];
        d.state = DoorState::closed;
        d.wall = 0;
        const cv::Vec3d bl(1.6, kDepth, 0), br(2.4, kDepth, 0), up(0, 0, seen_height_m);
        d.corners[0] = cam.to_camera(bl - cam.position);
        d.corners[1] = cam.to_camera(br - cam.position);
        d.corners[2] = cam.to_camera(br + up - cam.position);
        d.corners[3] = cam.to_camera(bl + up - cam.position);
        d.width_m = 0.8, d.height_m = seen_height_m, d.top_seen = top_seen, d.confidence = 0.8;
        return doors;
    };
    const auto fused_height = [&] {
        EXPECT_EQ(run.fused_doors.count, 1);
        return run.fused_doors.count > 0 ? run.fused_doors.doors[0].height_m : 0.0;
    };
    for (const double seen : {1.9, 1.6, 1.4}) run.step(frame_room(cam, 60), door(seen, false), odo);
    EXPECT_NEAR(fused_height(), 1.9, 1e-9) << "the largest lower bound, not their mean";
    EXPECT_FALSE(run.fused_doors.doors[0].top_seen);
    run.step(frame_room(cam, 60), door(2.05, true), odo);
    EXPECT_NEAR(fused_height(), 2.05, 1e-9);
    EXPECT_TRUE(run.fused_doors.doors[0].top_seen);
    run.step(frame_room(cam, 60), door(1.5, false), odo);
    EXPECT_NEAR(fused_height(), 2.05, 1e-9) << "a seen head is not lowered by a view that misses it";
}

// A closed door keeps what the frames measured of it: its recess (their mean, by samples), and where the
// frames had no floor, its foot where the doors stage placed it (not on a floor the map does not know).
TEST(RoomMap, AClosedDoorKeepsItsRecessAndWithoutAFloorItsFoot) {
    Sequence run;
    Camera cam;
    cam.heading_rad = kPi / 2;
    OdometryPose odo{true, 0, 0, 0};
    const double foot_m = -0.3;  // below the camera's floor height: where a floorless frame placed it
    const auto door = [&](double recess_m, int samples, double bottom_m) {
        DoorList doors;
        Door& d = doors.doors[doors.count++];
        d.state = DoorState::closed;
        d.wall = 0;
        const cv::Vec3d bl(1.6, kDepth, bottom_m), br(2.4, kDepth, bottom_m), up(0, 0, 2.1);
        d.corners[0] = cam.to_camera(bl - cam.position);
        d.corners[1] = cam.to_camera(br - cam.position);
        d.corners[2] = cam.to_camera(br + up - cam.position);
        d.corners[3] = cam.to_camera(bl + up - cam.position);
        d.width_m = 0.8, d.height_m = 2.1, d.top_seen = true, d.confidence = 0.8;
        d.recess_m = recess_m, d.recess_samples = samples;
        return doors;
    };
    run.step(frame_room(cam, 60), door(0.02, 100, 0), odo);
    run.step(frame_room(cam, 60), door(0.01, 300, 0), odo);
    run.step(frame_room(cam, 60), door(0.5, 0, 0), odo);  // no samples: says nothing
    ASSERT_EQ(run.fused_doors.count, 1);
    EXPECT_EQ(run.fused_doors.doors[0].recess_samples, 400);
    EXPECT_NEAR(run.fused_doors.doors[0].recess_m, 0.0125, 1e-9);
    // With a floor the foot is on it; without, where the frame put it.
    const cv::Vec3d foot_on_floor = cam.to_camera(cv::Vec3d(1.6, kDepth, 0) - cam.position);
    EXPECT_LT(cv::norm(run.fused_doors.doors[0].corners[0] - foot_on_floor), 1e-6);
    Sequence floorless;
    RoomModel room = frame_room(cam, 60);
    room.has_floor = false;
    floorless.step(room, door(0.02, 100, foot_m), odo);
    ASSERT_EQ(floorless.fused_doors.count, 1);
    const cv::Vec3d foot = cam.to_camera(cv::Vec3d(1.6, kDepth, foot_m) - cam.position);
    const cv::Vec3d fused_foot = floorless.fused_doors.doors[0].corners[0];
    EXPECT_LT(cv::norm(fused_foot - foot), 1e-6) << fused_foot;
}

TEST(RoomMap, ManyWallsAndDoorsFillTheMapAndAreCountedNeverOverrun) {
    Sequence run;
    Camera cam;
    cam.heading_rad = 0;
    DoorList doors;
    for (int i = 0; i < 16; ++i) {
        doors.count = 0;
        for (int k = 0; k < 4; ++k) {  // doors side by side along the wall ahead (x = 4), new ones each frame
            Door& d = doors.doors[doors.count++];
            d.state = DoorState::closed;
            d.wall = 2;
            const double y0 = -10 + 0.6 * (4 * i + k);
            d.corners[0] = cam.to_camera(cv::Vec3d(kWidth, y0, 0) - cam.position);
            d.corners[1] = cam.to_camera(cv::Vec3d(kWidth, y0 + 0.8, 0) - cam.position);
            d.width_m = 0.8, d.height_m = 2;
        }
        // All four walls each frame, 0.4 m farther every frame for eight frames: new hypotheses each time.
        run.step(frame_room(cam, 360, 0.4 * (i % 8), 0), doors);
    }
    EXPECT_EQ(run.map.stats().walls_kept, RoomMap::kMaxWalls);
    EXPECT_GT(run.map.stats().walls_dropped, 0);
    EXPECT_EQ(run.map.stats().doors_kept, RoomMap::kMaxDoors);
    EXPECT_GT(run.map.stats().doors_dropped, 0);
    EXPECT_LE(run.fused_doors.count, static_cast<int>(std::size(run.fused_doors.doors)));
}
