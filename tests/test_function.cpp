// The function stage's parts: seed 000's rule table on hand-made evidence (each rule, its switch, and the
// evidence too thin to say), the guesses beyond openings, and the measured points' reach on a rendered
// floor (a lower bound where no wall is seen).
#include "algo/room/room_function.hpp"

#include <gtest/gtest.h>

#include <opencv2/core.hpp>

#include <cmath>

using namespace roomsense::algo;

namespace {

RoomEvidence closed_room(double width_m, double depth_m) {
    RoomEvidence e;
    e.extent_m[0] = width_m, e.extent_m[1] = depth_m;
    e.extent_closed[0] = e.extent_closed[1] = true;
    e.area_m2 = width_m * depth_m;
    e.walls_seen = 4;
    e.floor_seen = true;
    return e;
}

// A room whose extents are lower bounds (one wall of each axis seen).
RoomEvidence open_room(double width_m, double depth_m) {
    RoomEvidence e = closed_room(width_m, depth_m);
    e.extent_closed[0] = e.extent_closed[1] = false;
    e.walls_seen = 2;
    return e;
}

Door opening(DoorState state, double width_m) {
    Door d;
    d.state = state;
    d.width_m = width_m;
    return d;
}

}  // namespace

TEST(Function, ParallelWallsCloseTogetherAreACorridor) {
    RoomEvidence e = closed_room(1.2, 5);
    e.extent_closed[1] = false;  // its ends unseen: a lower bound
    RoomFunction f = classify_room(e, FunctionConfig{});
    EXPECT_EQ(f.type, RoomType::corridor);
    EXPECT_EQ(f.rule, FunctionRule::corridor);
    e.open_doors = 2;  // openings along it add to the confidence
    EXPECT_GT(classify_room(e, FunctionConfig{}).confidence, f.confidence);
    // As wide as a room, or short: not a corridor.
    EXPECT_NE(classify_room(closed_room(3, 6), FunctionConfig{}).type, RoomType::corridor);
    EXPECT_NE(classify_room(closed_room(1.2, 1.5), FunctionConfig{}).type, RoomType::corridor);
    EXPECT_NE(classify_room(closed_room(0.5, 3), FunctionConfig{}).type, RoomType::corridor);  // too narrow to drive
    // Only one of the two walls seen: the width is not known, no corridor.
    RoomEvidence one = e;
    one.extent_closed[0] = false;
    EXPECT_NE(classify_room(one, FunctionConfig{}).type, RoomType::corridor);
    FunctionConfig off;
    off.rule_corridor = false;
    EXPECT_NE(classify_room(e, off).rule, FunctionRule::corridor);
}

TEST(Function, ALargeAreaIsAHallAndSoIsAMidSizedOneWithSeveralDoors) {
    RoomFunction f = classify_room(open_room(5, 5), FunctionConfig{});  // a lower bound is enough
    EXPECT_EQ(f.type, RoomType::hall);
    EXPECT_EQ(f.rule, FunctionRule::hall_area);
    RoomEvidence doors = closed_room(3.5, 4);
    EXPECT_NE(classify_room(doors, FunctionConfig{}).type, RoomType::hall);
    doors.open_doors = 1, doors.closed_doors = 1;
    f = classify_room(doors, FunctionConfig{});
    EXPECT_EQ(f.type, RoomType::hall);
    EXPECT_EQ(f.rule, FunctionRule::hall_doors);
    FunctionConfig off;
    off.rule_hall = false;
    EXPECT_NE(classify_room(open_room(5, 5), off).type, RoomType::hall);
}

TEST(Function, AnOpenBoundaryMakesKitchenOrDiningByItsWidth) {
    RoomEvidence e = open_room(3, 3);
    e.boundaries = 1;
    e.boundary_width_max_m = 2.4;
    EXPECT_EQ(classify_room(e, FunctionConfig{}).type, RoomType::dining);
    e.boundary_width_max_m = 1.5;
    EXPECT_EQ(classify_room(e, FunctionConfig{}).type, RoomType::kitchen);
    FunctionConfig off;
    off.rule_boundary = false;
    EXPECT_EQ(classify_room(e, off).rule, FunctionRule::none);
}

TEST(Function, ASingleDoorIsBedroomOrBathroomByAreaAndUnknownWithoutOne) {
    RoomEvidence small = closed_room(2.2, 2.5);
    small.closed_doors = 1;
    EXPECT_EQ(classify_room(small, FunctionConfig{}).type, RoomType::bathroom);
    RoomEvidence large = open_room(3, 3.5);  // its lower bound already larger than a bathroom
    large.open_doors = 1;
    EXPECT_EQ(classify_room(large, FunctionConfig{}).type, RoomType::bedroom);
    // One door and a room of unknown size: the evidence is too thin, said as unknown with the guess kept.
    RoomEvidence thin = open_room(1.5, 1.5);
    thin.open_doors = 1;
    const RoomFunction f = classify_room(thin, FunctionConfig{});
    EXPECT_EQ(f.type, RoomType::unknown);
    EXPECT_EQ(f.rule, FunctionRule::single_door);
    EXPECT_EQ(f.guess, RoomType::bedroom);
    EXPECT_LT(f.confidence, FunctionConfig{}.type_conf_min);
    FunctionConfig any;
    any.type_conf_min = 0;
    EXPECT_EQ(classify_room(thin, any).type, RoomType::bedroom);
    // A small closed room without a door seen is a bathroom; one of unknown size, nothing.
    EXPECT_EQ(classify_room(closed_room(2, 2.5), FunctionConfig{}).rule, FunctionRule::small_room);
    const RoomFunction none = classify_room(open_room(2, 2), FunctionConfig{});
    EXPECT_EQ(none.type, RoomType::unknown);
    EXPECT_EQ(none.rule, FunctionRule::none);
    EXPECT_EQ(none.confidence, 0);
}

TEST(Function, BeyondAnOpeningIsGuessedFromTheRoomAndTheDepthSeen) {
    const FunctionConfig cfg;
    EXPECT_EQ(guess_beyond(RoomType::dining, opening(DoorState::boundary, 2), -1, cfg).type, RoomType::hall);
    EXPECT_EQ(guess_beyond(RoomType::hall, opening(DoorState::boundary, 2.4), -1, cfg).type, RoomType::dining);
    EXPECT_EQ(guess_beyond(RoomType::corridor, opening(DoorState::open, 0.9), 4, cfg).type, RoomType::bedroom);
    EXPECT_EQ(guess_beyond(RoomType::hall, opening(DoorState::open, 0.9), 1.8, cfg).type, RoomType::bathroom);
    EXPECT_EQ(guess_beyond(RoomType::bedroom, opening(DoorState::open, 0.9), 4, cfg).type, RoomType::hall);
    EXPECT_EQ(guess_beyond(RoomType::hall, opening(DoorState::open, 0.9), -1, cfg).type, RoomType::unknown);
    EXPECT_EQ(guess_beyond(RoomType::hall, opening(DoorState::open, 0.9), 0.4, cfg).type, RoomType::unknown);  // cut off
    EXPECT_EQ(guess_beyond(RoomType::hall, opening(DoorState::closed, 0.9), 4, cfg).type, RoomType::unknown);
}

TEST(Function, EvidenceTakesTheWallsAndLowerBoundsAndCountsTheOpenings) {
    RoomModel room;
    room.found = room.has_floor = true;
    room.wall_count = 2;
    room.walls[0].plane = {cv::Vec3d(0, 0, -1), 3.0};
    room.wall_direction[0] = 0;
    room.walls[1].plane = {cv::Vec3d(0, 0, 1), 1.5};
    room.wall_direction[1] = 2;
    DoorList doors;
    doors.count = 3;
    doors.doors[0] = opening(DoorState::open, 0.9);
    doors.doors[1] = opening(DoorState::boundary, 2.1);
    doors.doors[2] = opening(DoorState::boundary, 1.6);
    const double lower[4] = {9, 1.0, 9, -0.5};
    const RoomEvidence e = room_evidence(room, doors, lower);
    EXPECT_DOUBLE_EQ(e.extent_m[0], 4.5);  // the two walls, not the lower bounds
    EXPECT_TRUE(e.extent_closed[0]);
    EXPECT_DOUBLE_EQ(e.extent_m[1], 1.0);  // a negative bound counts as none
    EXPECT_FALSE(e.extent_closed[1]);
    EXPECT_DOUBLE_EQ(e.area_m2, 4.5);
    EXPECT_EQ(e.open_doors, 1);
    EXPECT_EQ(e.boundaries, 2);
    EXPECT_DOUBLE_EQ(e.boundary_width_max_m, 2.1);
}

TEST(Function, TheFloorSeenGivesTheRoomsReachWhereNoWallIs) {
    RectifiedGeometry g;
    g.image_size = cv::Size(320, 240);
    g.fx = g.fy = 160;
    g.cx = 159.5, g.cy = 119.5;
    // A level camera 0.5 m above a floor that ends 4 m ahead (nothing measured farther).
    cv::Mat depth(g.image_size, CV_16UC1, cv::Scalar(0)), labels(g.image_size, CV_8UC1, cv::Scalar(kLabelFloor));
    for (int y = 0; y < depth.rows; ++y) {
        if (y <= g.cy) continue;
        const double z = 0.5 * g.fy / (y - g.cy);
        if (z < 4.0) depth.row(y).setTo(cv::Scalar(std::round(z * 1000)));
    }
    RoomModel room;
    room.found = room.has_floor = true;
    room.directions[0] = {0, 0, -1}, room.directions[1] = {-1, 0, 0};  // walls' normals: ahead, right,
    room.directions[2] = {0, 0, 1}, room.directions[3] = {1, 0, 0};    // behind, left
    FunctionGatherer gatherer;
    double reach[4];
    gatherer.reach(room, g, depth, labels, 0.98, reach);
    EXPECT_GT(reach[0], 2.5);
    EXPECT_LT(reach[0], 4.05);
    EXPECT_EQ(reach[2], 0);  // nothing behind the camera
    EXPECT_GT(reach[1], 1.0);
    EXPECT_NEAR(reach[1], reach[3], 0.05);
    // A wall seen in a direction: its distance, not a bound (room_evidence), and no histogram for it.
    room.wall_count = 1;
    room.walls[0].plane = {room.directions[0], 5.0};
    room.wall_direction[0] = 0;
    gatherer.reach(room, g, depth, labels, 0.98, reach);
    EXPECT_EQ(reach[0], 0);
    // Pixels seen through an opening are not the room's.
    labels.setTo(kLabelBeyond);
    gatherer.reach(room, g, depth, labels, 0.98, reach);
    EXPECT_EQ(reach[1], 0);
    // The space behind an opening in the wall 2 m ahead: its far side 3 m behind the wall.
    room.walls[0].plane = {room.directions[0], 2.0};
    depth.setTo(cv::Scalar(5000));
    Door d = opening(DoorState::open, 0.9);
    d.wall = 0;
    d.bbox[0] = 140, d.bbox[1] = 60, d.bbox[2] = 180, d.bbox[3] = 200;
    EXPECT_NEAR(gatherer.beyond_depth(room, d, g, depth, labels, 0.98), 3.0, 0.03);
    labels.setTo(kLabelWall);
    EXPECT_EQ(gatherer.beyond_depth(room, d, g, depth, labels, 0.98), -1);  // nothing seen through it
    d.wall = 3;  // no such wall
    EXPECT_EQ(gatherer.beyond_depth(room, d, g, depth, labels, 0.98), -1);
}
