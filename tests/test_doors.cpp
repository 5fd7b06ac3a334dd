// The doors stage's parts on rendered depth and grey images of a known wall: an open doorway, an open
// boundary, a closed door (seed 003's outline), a door-like panel on a wardrobe in front of the wall
// (a hard negative), and the bad inputs (no depth, no floor, a wall seen edge-on, a door cut by the
// image border) that must give no door or a finite one, never a crash.
#include "algo/room/doors.hpp"

#include <gtest/gtest.h>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>

using namespace roomsense::algo;

namespace {

constexpr double kPi = 3.14159265358979323846;

RectifiedGeometry geometry() {
    RectifiedGeometry g;
    g.image_size = cv::Size(320, 240);
    g.fx = g.fy = 160;  // a wide view: about 90 degrees across
    g.cx = g.cx_right = 159.5;
    g.cy = 119.5;
    g.baseline_m = 0.06;
    return g;
}

// A camera `height_m` above the floor, pitched up by `pitch_deg`, facing a wall `wall_m` ahead. In the
// wall, a rectangle from `along0_m` to `along1_m` (to the camera's right) and up to `top_m`: an
// opening (the ray goes on 2 m beyond), a door (recessed `recess_m`, brighter) or a panel standing
// `proud_m` in front of the wall.
struct WallScene {
    double height_m = 0.5, pitch_deg = 5, wall_m = 3;
    double along0_m = -0.45, along1_m = 0.45, top_m = 2.05;
    enum Kind { opening, door, panel } kind = opening;
    double recess_m = 0.02, proud_m = 0.5;
    double beyond_m = 2;  // an opening: how far behind the wall the ray meets something
    double thickness_m = 0;  // an opening: the wall's thickness, its jambs' reveals (seen through it)
    bool gap_only = false;  // a door: leaf and wall alike but for the one-pixel dark gap around the leaf
    bool gap_contrast_dips = false;  // gap_only: the gap's step from the wall's grey 8-32 levels, in waves up it
    bool depth = true;

    cv::Vec3d up() const {
        const double p = pitch_deg * kPi / 180;
        return {0, -std::cos(p), std::sin(p)};
    }
    cv::Vec3d forward() const {
        const double p = pitch_deg * kPi / 180;
        return {0, std::sin(p), std::cos(p)};
    }
    RoomModel room() const {
        RoomModel r;
        r.found = r.has_floor = true;
        r.floor.plane = {up(), height_m};
        r.wall_count = 1;
        r.walls[0].plane = {-forward(), wall_m};
        r.up = up();
        r.up_measured = true;
        return r;
    }
    void render(const RectifiedGeometry& g, cv::Mat& depth_mm, cv::Mat& gray, cv::Mat& truth) const {
        depth_mm.create(g.image_size, CV_16UC1);
        gray.create(g.image_size, CV_8UC1);
        truth.create(g.image_size, CV_8UC1);
        const cv::Vec3d n = -forward(), u = up(), right(1, 0, 0);
        for (int y = 0; y < g.image_size.height; ++y)
            for (int x = 0; x < g.image_size.width; ++x) {
                const cv::Vec3d ray((x - g.cx) / g.fx, (y - g.cy) / g.fy, 1);
                double t = 1e9;
                std::uint8_t label = kLabelUnknown, grey = 0;
                const double to_floor = u.dot(ray) < 0 ? height_m / -u.dot(ray) : 1e9;
                const double to_wall = n.dot(ray) < 0 ? wall_m / -n.dot(ray) : 1e9;
                if (to_floor < to_wall) t = to_floor, label = kLabelFloor, grey = 90;
                else if (to_wall < 1e9) {
                    t = to_wall, label = kLabelWall, grey = 150;
                    const cv::Vec3d p = ray * to_wall;
                    const double along = right.dot(p), above = u.dot(p) + height_m;
                    const bool inside = along > along0_m && along < along1_m && above < top_m;
                    if (inside && kind == opening) {
                        t = (wall_m + beyond_m) / -n.dot(ray), label = kLabelBeyond, grey = 60;
                        for (double jamb : {along0_m, along1_m}) {  // a reveal: the plane along = jamb, in the wall
                            const double to_jamb = std::abs(ray[0]) > 1e-9 ? jamb / ray[0] : -1;
                            const double behind = -n.dot(ray) * to_jamb - wall_m;
                            if (to_jamb > 0 && to_jamb < t && behind >= 0 && behind <= thickness_m)
                                t = to_jamb, grey = 170;
                        }
                    }
                    if (inside && kind == door) t = (wall_m + recess_m) / -n.dot(ray), label = kLabelDoor, grey = gap_only ? 150 : 210;
                    const double half_px = 0.5 * to_wall / g.fx;  // half a pixel on the wall
                    const bool on_gap = above < top_m + half_px && along > along0_m - half_px && along < along1_m + half_px &&
                                        (std::abs(along - along0_m) < half_px || std::abs(along - along1_m) < half_px ||
                                         std::abs(above - top_m) < half_px);
                    if (kind == door && gap_only && on_gap)
                        grey = gap_contrast_dips ? static_cast<std::uint8_t>(std::lround(130 - 12 * std::cos(2 * kPi * above / 0.3)))
                                                 : 60;
                    if (kind == panel && along > along0_m - 0.1 && along < along1_m + 0.1 && above < top_m + 0.3) {
                        t = (wall_m - proud_m) / -n.dot(ray), label = kLabelClutter, grey = 120;  // the wardrobe
                        const cv::Vec3d q = ray * t;
                        const double a = right.dot(q), h = u.dot(q) + height_m;
                        if (a > along0_m && a < along1_m && h > 0.1 && h < top_m) grey = 200;  // its door-like panel
                    }
                }
                // A faint texture so the grey image is not flat.
                grey = static_cast<std::uint8_t>(std::clamp(grey + ((x * 7 + y * 13) % 5) - 2, 1, 255));
                depth_mm.at<std::uint16_t>(y, x) = depth && t < 1e8 ? static_cast<std::uint16_t>(std::lround(t * 1000)) : 0;
                gray.at<std::uint8_t>(y, x) = grey;
                truth.at<std::uint8_t>(y, x) = label;
            }
    }
};

struct Found {
    Arena arena{64u << 20, "test"};
    DoorFinder finder;
    DoorList doors;
    cv::Mat labels, wall_mask;
    Found(const DoorsConfig& cfg, const RectifiedGeometry& g) : finder(cfg, RoomConfig{}, g.image_size, arena) {}
    void run(const WallScene& scene, const RectifiedGeometry& g, const cv::Mat& depth, const cv::Mat& gray,
             const cv::Mat& room_labels) {
        const RoomModel room = scene.room();
        finder.find(room, g, depth, cv::Mat(), cv::Mat(), gray, doors);
        room_labels.copyTo(labels);
        wall_mask = cv::Mat(labels.size(), CV_8UC1, cv::Scalar(255));
        finder.label(room, g, doors, depth, labels, wall_mask);
    }
};

void expect_finite(const DoorList& doors) {
    for (int i = 0; i < doors.count; ++i) {
        const Door& d = doors.doors[i];
        EXPECT_TRUE(std::isfinite(d.width_m) && std::isfinite(d.height_m) && std::isfinite(d.confidence));
        for (int c = 0; c < 3; ++c) EXPECT_TRUE(std::isfinite(d.centre[c]));
        for (float b : d.bbox) EXPECT_TRUE(std::isfinite(b));
    }
}

// The room's labels for the scene: wall where the truth says beyond or door (the room stage knows no doors).
cv::Mat room_labels(const cv::Mat& truth) {
    cv::Mat out = truth.clone();
    out.setTo(kLabelWall, (truth == kLabelBeyond) | (truth == kLabelDoor));
    return out;
}

// A closed door 0.85 m wide in the wall, rendered.
struct ClosedDoor {
    RectifiedGeometry g = geometry();
    WallScene scene;
    cv::Mat depth, gray, truth;
    ClosedDoor() {
        scene.kind = WallScene::door;
        scene.along0_m = -0.6, scene.along1_m = 0.25;
        scene.render(g, depth, gray, truth);
    }
};

// A narrow view at 1.6 m of a closed door seen only by its gap (leaf and wall alike), the wall from 0.1 to
// 1.7 m in view: the jambs, not the head.
struct GapDoor {
    RectifiedGeometry g = geometry();
    WallScene scene;
    GapDoor() {
        g.image_size = cv::Size(640, 480);
        g.fx = g.fy = 480;
        g.cx = g.cx_right = 319.5;
        g.cy = 239.5;
        scene.kind = WallScene::door;
        scene.gap_only = true;
        scene.wall_m = 1.6;
        scene.height_m = 0.9;
        scene.pitch_deg = 0;
        scene.along0_m = -0.4, scene.along1_m = 0.4;
    }
};

}  // namespace

TEST(Doors, AnOpenDoorwayWhoseHeadIsOutOfViewIsADoorwaysUsualHeight) {
    // 1.4 m from the wall the view ends about 1.5 m up: the doorway's empty cells run on to the grid's top
    // where nothing is seen, but the door is as high as a doorway usually is, and its centre with it.
    const RectifiedGeometry g = geometry();
    WallScene scene;
    scene.height_m = 0.3;
    scene.wall_m = 1.4;
    cv::Mat depth, gray, truth;
    scene.render(g, depth, gray, truth);
    Found f(DoorsConfig{}, g);
    f.run(scene, g, depth, gray, room_labels(truth));
    ASSERT_EQ(f.doors.count, 1);
    const Door& d = f.doors.doors[0];
    EXPECT_EQ(d.state, DoorState::open);
    EXPECT_FALSE(d.top_seen);
    EXPECT_NEAR(d.height_m, DoorsConfig{}.door_height_nominal_m, 0.05);
    const cv::Vec3d centre = -scene.wall_m * scene.room().walls[0].plane.n + (1.05 - scene.height_m) * scene.up();
    EXPECT_LT(cv::norm(d.centre - centre), 0.1) << d.centre;
    expect_finite(f.doors);
}

TEST(Doors, AnOpenDoorwayIsFoundWithItsWidthAndItsPixelsSeenThrough) {
    const RectifiedGeometry g = geometry();
    WallScene scene;
    cv::Mat depth, gray, truth;
    scene.render(g, depth, gray, truth);
    Found f(DoorsConfig{}, g);
    f.run(scene, g, depth, gray, room_labels(truth));
    ASSERT_EQ(f.doors.count, 1);
    const Door& d = f.doors.doors[0];
    EXPECT_EQ(d.state, DoorState::open);
    EXPECT_EQ(d.wall, 0);
    EXPECT_NEAR(d.width_m, 0.9, 0.1);
    EXPECT_NEAR(d.height_m, 2.05, 0.1);
    EXPECT_TRUE(d.top_seen);
    const cv::Vec3d centre = -scene.wall_m * scene.room().walls[0].plane.n + (1.025 - scene.height_m) * scene.up();
    EXPECT_LT(cv::norm(d.centre - centre), 0.1) << d.centre;
    const cv::Mat beyond = truth == kLabelBeyond;
    const double seen = static_cast<double>(cv::countNonZero(beyond & (f.labels == kLabelBeyond))) / cv::countNonZero(beyond);
    EXPECT_GT(seen, 0.9);
    EXPECT_EQ(cv::countNonZero(f.wall_mask == 0), cv::countNonZero(f.labels == kLabelBeyond));  // not wall-like
    expect_finite(f.doors);
    // The room's "beyond" outside every opening (a stray patch on the wall) is wall; on by default.
    cv::Mat with_stray = room_labels(truth);
    const cv::Rect stray(20, 100, 12, 12);  // on the wall, left of the doorway
    ASSERT_EQ(cv::countNonZero(truth(stray) != kLabelWall), 0);
    with_stray(stray).setTo(kLabelBeyond);
    f.run(scene, g, depth, gray, with_stray);
    EXPECT_EQ(cv::countNonZero(f.labels(stray) != kLabelWall), 0);
    EXPECT_GT(static_cast<double>(cv::countNonZero(beyond & (f.labels == kLabelBeyond))) / cv::countNonZero(beyond), 0.9);
    DoorsConfig keep;
    keep.stray_beyond_is_wall = false;
    Found k(keep, g);
    k.run(scene, g, depth, gray, with_stray);
    EXPECT_EQ(cv::countNonZero(k.labels(stray) != kLabelBeyond), 0);
}

// Just inside an opening's right jamb the right camera sees only the wall, and the left-right check
// leaves the space beyond there without depth: a band on the wall's plane up to the baseline wide. It
// belongs to the opening; the same band inside the left jamb (where nothing hides it) does not.
TEST(Doors, TheBandWithoutDepthInsideTheRightJambBelongsToTheOpening) {
    const RectifiedGeometry g = geometry();
    WallScene scene;
    cv::Mat depth, gray, truth;
    scene.render(g, depth, gray, truth);
    auto edges_with_band = [&](bool right_side, double& along0, double& along1) {
        cv::Mat banded = depth.clone();
        for (int y = 0; y < depth.rows; ++y)
            for (int x = 0; x < depth.cols; ++x) {
                if (truth.at<std::uint8_t>(y, x) != kLabelBeyond) continue;
                const cv::Vec3d ray((x - g.cx) / g.fx, (y - g.cy) / g.fy, 1);
                const double along = (ray * (scene.wall_m / scene.forward().dot(ray)))[0];
                const bool band = right_side ? along > scene.along1_m - g.baseline_m
                                             : along < scene.along0_m + g.baseline_m;
                if (band) banded.at<std::uint16_t>(y, x) = 0;
            }
        Found f(DoorsConfig{}, g);
        f.run(scene, g, banded, gray, room_labels(truth));
        ASSERT_EQ(f.doors.count, 1);
        along0 = f.doors.doors[0].along0_m, along1 = f.doors.doors[0].along1_m;
    };
    double along0 = 0, along1 = 0;
    edges_with_band(true, along0, along1);
    EXPECT_NEAR(along1, scene.along1_m, 0.03);
    EXPECT_NEAR(along0, scene.along0_m, 0.03);
    edges_with_band(false, along0, along1);  // no rule takes the left band: the left jamb moves in
    EXPECT_GT(along0, scene.along0_m + 0.03);
}

// The wall is thick: through the opening the camera sees the reveal of the jamb on the far side from it
// (the face of the wall's thickness at right angles to the wall). The reveal's first centimetres lie
// within the depth's tolerance of the wall's plane, and the grid calls them wall; the reveal's points all
// lie at the jamb's place along the wall, which gives the side back.
TEST(Doors, AnOpeningsSideIsAtItsJambsRevealNotWhereTheRevealLeavesTheWallsTolerance) {
    const RectifiedGeometry g = geometry();
    WallScene scene;
    scene.wall_m = 2, scene.thickness_m = 0.15;
    scene.along0_m = 0.8, scene.along1_m = 1.7;  // to the camera's right: the right jamb's reveal is seen
    cv::Mat depth, gray, truth;
    scene.render(g, depth, gray, truth);
    Found f(DoorsConfig{}, g);
    f.run(scene, g, depth, gray, room_labels(truth));
    ASSERT_EQ(f.doors.count, 1);
    EXPECT_NEAR(f.doors.doors[0].along1_m, scene.along1_m, 0.025);
    EXPECT_NEAR(f.doors.doors[0].along0_m, scene.along0_m, 0.025);
    const cv::Mat beyond = truth == kLabelBeyond;
    const auto seen = [&](const cv::Mat& labels) {
        return static_cast<double>(cv::countNonZero(beyond & (labels == kLabelBeyond))) / cv::countNonZero(beyond);
    };
    EXPECT_GT(seen(f.labels), 0.97);
    DoorsConfig grid_only;
    grid_only.reveal_reach_m = 0;
    Found k(grid_only, g);
    k.run(scene, g, depth, gray, room_labels(truth));
    ASSERT_EQ(k.doors.count, 1);
    EXPECT_LT(k.doors.doors[0].along1_m, scene.along1_m - 0.04);
    EXPECT_NEAR(k.doors.doors[0].along0_m, scene.along0_m, 0.025);
    EXPECT_LT(seen(k.labels), seen(f.labels) - 0.03);
}

// An opening leads somewhere: a door-sized recess whose back is 20 cm behind the wall's face (a niche, a
// gap between cabinets against the wall) is no doorway; 2 m deep it is one.
TEST(Doors, ANicheShallowerThanAWallIsThickIsNoOpening) {
    const RectifiedGeometry g = geometry();
    WallScene scene;
    scene.beyond_m = 0.2;
    cv::Mat depth, gray, truth;
    scene.render(g, depth, gray, truth);
    Found f(DoorsConfig{}, g);
    f.run(scene, g, depth, gray, room_labels(truth));
    EXPECT_EQ(f.doors.count, 0);
    DoorsConfig any_depth;
    any_depth.seen_through_min_m = 0;
    Found all(any_depth, g);
    all.run(scene, g, depth, gray, room_labels(truth));
    EXPECT_EQ(all.doors.count, 1);
    scene.beyond_m = 2;
    scene.render(g, depth, gray, truth);
    f.run(scene, g, depth, gray, room_labels(truth));
    EXPECT_EQ(f.doors.count, 1);
}

TEST(Doors, AWideOpeningIsAnOpenBoundary) {
    const RectifiedGeometry g = geometry();
    WallScene scene;
    scene.along0_m = -1.2, scene.along1_m = 1.0, scene.top_m = 2.3;
    cv::Mat depth, gray, truth;
    scene.render(g, depth, gray, truth);
    Found f(DoorsConfig{}, g);
    f.run(scene, g, depth, gray, room_labels(truth));
    ASSERT_EQ(f.doors.count, 1);
    EXPECT_EQ(f.doors.doors[0].state, DoorState::boundary);
    EXPECT_NEAR(f.doors.doors[0].width_m, 2.2, 0.15);
}

TEST(Doors, AClosedDoorIsFoundByItsOutlineAndLabelled) {
    const ClosedDoor rendered;
    const RectifiedGeometry& g = rendered.g;
    const WallScene& scene = rendered.scene;
    const cv::Mat &depth = rendered.depth, &gray = rendered.gray, &truth = rendered.truth;
    Found f(DoorsConfig{}, g);
    f.run(scene, g, depth, gray, room_labels(truth));
    ASSERT_EQ(f.doors.count, 1);
    const Door& d = f.doors.doors[0];
    EXPECT_EQ(d.state, DoorState::closed);
    EXPECT_NEAR(d.width_m, 0.85, 0.06);
    EXPECT_NEAR(d.height_m, 2.05, 0.06);
    EXPECT_NEAR(0.5 * (d.along0_m + d.along1_m), -0.175, 0.05);
    EXPECT_GT(d.recess_samples, 0);
    EXPECT_NEAR(d.recess_m, 0.02, 0.01);
    const cv::Mat leaf = truth == kLabelDoor;
    const double labelled = static_cast<double>(cv::countNonZero(leaf & (f.labels == kLabelDoor))) / cv::countNonZero(leaf);
    EXPECT_GT(labelled, 0.9);
    // Without the outline search, no closed door.
    DoorsConfig off;
    off.closed_doors = false;
    Found none(off, g);
    none.run(scene, g, depth, gray, room_labels(truth));
    EXPECT_EQ(none.doors.count, 0);
}

// Label 5 is a closed door's leaf and frame: the band of frame_width_m around the leaf found (its jambs
// and head) is labelled door, the wall beyond it is not; with no frame only the leaf is.
TEST(Doors, AClosedDoorsFrameAroundItsLeafIsLabelledWithIt) {
    const ClosedDoor rendered;
    const RectifiedGeometry& g = rendered.g;
    const WallScene& scene = rendered.scene;
    const cv::Mat &depth = rendered.depth, &gray = rendered.gray, &truth = rendered.truth;
    auto band_shares = [&](double frame_m, double& in_band, double& past_band) {
        DoorsConfig cfg;
        cfg.frame_width_m = frame_m;
        Found f(cfg, g);
        f.run(scene, g, depth, gray, room_labels(truth));
        ASSERT_EQ(f.doors.count, 1);
        const Door& d = f.doors.doors[0];
        const double frame = DoorsConfig{}.frame_width_m, margin = 0.015;  // the default's band, less a pixel's margin
        int band = 0, band_door = 0, past = 0, past_door = 0;
        for (int y = 0; y < truth.rows; ++y)
            for (int x = 0; x < truth.cols; ++x) {
                if (truth.at<std::uint8_t>(y, x) != kLabelWall) continue;
                const cv::Vec3d ray((x - g.cx) / g.fx, (y - g.cy) / g.fy, 1);
                const cv::Vec3d p = ray * (scene.wall_m / scene.forward().dot(ray));
                const double along = p[0], above = scene.up().dot(p) + scene.height_m;
                const bool within = along > d.along0_m - frame + margin && along < d.along1_m + frame - margin &&
                                    above < d.height_m + frame - margin;
                const bool leaf =
                    along > d.along0_m - margin && along < d.along1_m + margin && above < d.height_m + margin;
                const bool beyond = along < d.along0_m - frame - 3 * margin ||
                                    along > d.along1_m + frame + 3 * margin ||
                                    above > d.height_m + frame + 3 * margin;
                const bool door = f.labels.at<std::uint8_t>(y, x) == kLabelDoor;
                if (within && !leaf) ++band, band_door += door;
                if (beyond) ++past, past_door += door;
            }
        ASSERT_GT(band, 100);
        in_band = static_cast<double>(band_door) / band;
        past_band = static_cast<double>(past_door) / past;
    };
    double in_band = 0, past_band = 1;
    band_shares(DoorsConfig{}.frame_width_m, in_band, past_band);
    EXPECT_GT(in_band, 0.95);
    EXPECT_LT(past_band, 0.005);
    band_shares(0, in_band, past_band);
    EXPECT_LT(in_band, 0.05);
}

// A closed door seen with no floor found (the floor out of view, or unmeasured): its jambs and head
// place it, door_height_nominal_m below the head; without the head it could be anywhere up the wall.
TEST(Doors, AClosedDoorIsFoundByItsJambsAndHeadWhereNoFloorIsFound) {
    const ClosedDoor rendered;
    const RectifiedGeometry& g = rendered.g;
    const WallScene& scene = rendered.scene;
    RoomModel room = scene.room();
    room.has_floor = false;  // up from the walls, as the room stage gives it without a floor
    auto found = [&](const DoorsConfig& cfg, DoorList& doors) {
        Arena arena{64u << 20, "test"};
        DoorFinder finder(cfg, RoomConfig{}, g.image_size, arena);
        finder.find(room, g, rendered.depth, cv::Mat(), cv::Mat(), rendered.gray, doors);
        cv::Mat labels = room_labels(rendered.truth), mask(labels.size(), CV_8UC1, cv::Scalar(255));
        finder.label(room, g, doors, rendered.depth, labels, mask);
        const cv::Mat leaf = rendered.truth == kLabelDoor;
        return static_cast<double>(cv::countNonZero(leaf & (labels == kLabelDoor))) / cv::countNonZero(leaf);
    };
    DoorList doors;
    const double labelled = found(DoorsConfig{}, doors);
    ASSERT_EQ(doors.count, 1);
    const Door& d = doors.doors[0];
    EXPECT_EQ(d.state, DoorState::closed);
    EXPECT_NEAR(d.width_m, 0.85, 0.06);
    // The truth's centre: half its 2.05 m up from the floor, in the middle of its width.
    const cv::Vec3d centre = -scene.wall_m * room.walls[0].plane.n + (1.025 - scene.height_m) * scene.up() +
                             cv::Vec3d(0.5 * (scene.along0_m + scene.along1_m), 0, 0);
    EXPECT_LT(cv::norm(d.centre - centre), 0.15) << d.centre << " " << centre;
    EXPECT_GT(labelled, 0.85);
    expect_finite(doors);
    DoorsConfig off;
    off.closed_without_floor = false;
    DoorList none;
    found(off, none);
    EXPECT_EQ(none.count, 0);
}

// The room's labels may call marks on a door clutter (a patch set in the wall); measured on the door's
// plane, or not measured, they are the door; measured in front of it they stay clutter (a chair).
TEST(Doors, ClutterOnAClosedDoorsPlaneIsTheDoorAndClutterInFrontOfItIsNot) {
    const ClosedDoor rendered;
    const RectifiedGeometry& g = rendered.g;
    const WallScene& scene = rendered.scene;
    const cv::Mat &depth = rendered.depth, &gray = rendered.gray, &truth = rendered.truth;
    Found f(DoorsConfig{}, g);
    f.run(scene, g, depth, gray, room_labels(truth));
    ASSERT_EQ(f.doors.count, 1);
    const cv::Rect leaf = cv::boundingRect(truth == kLabelDoor);
    const cv::Point c(leaf.x + leaf.width / 2, leaf.y + leaf.height / 2);
    const cv::Rect on_plane(c.x - 8, c.y - 30, 16, 12), unmeasured(c.x - 8, c.y - 10, 16, 12),
        in_front(c.x - 8, c.y + 10, 16, 12);
    cv::Mat labels = room_labels(truth), marked_depth = depth.clone();
    for (const cv::Rect& r : {on_plane, unmeasured, in_front}) {
        ASSERT_EQ(cv::countNonZero(truth(r) != kLabelDoor), 0);
        labels(r).setTo(kLabelClutter);
    }
    marked_depth(unmeasured).setTo(0);
    marked_depth(in_front) -= 500;
    cv::Mat mask(labels.size(), CV_8UC1, cv::Scalar(255));
    f.finder.label(scene.room(), g, f.doors, marked_depth, labels, mask);
    EXPECT_EQ(cv::countNonZero(labels(on_plane) != kLabelDoor), 0);
    EXPECT_EQ(cv::countNonZero(labels(unmeasured) != kLabelDoor), 0);
    EXPECT_EQ(cv::countNonZero(labels(in_front) != kLabelClutter), 0);
}

TEST(Doors, MoreDoorsThanMaxDoorsAreCountedAsOverflow) {
    const RectifiedGeometry g = geometry();
    WallScene scene;  // an open doorway, and a closed door drawn beside it
    cv::Mat depth, gray, truth;
    scene.render(g, depth, gray, truth);
    WallScene door = scene;
    door.kind = WallScene::door;
    door.along0_m = 0.9, door.along1_m = 1.75;
    cv::Mat depth2, gray2, truth2;
    door.render(g, depth2, gray2, truth2);
    const cv::Mat leaf = truth2 == kLabelDoor;
    depth2.copyTo(depth, leaf);
    gray2.copyTo(gray, leaf | ((gray2 != gray) & (truth == kLabelWall)));
    truth2.copyTo(truth, leaf);
    Found all(DoorsConfig{}, g);
    all.run(scene, g, depth, gray, room_labels(truth));
    ASSERT_EQ(all.doors.count, 2);
    EXPECT_EQ(all.doors.overflow, 0);
    DoorsConfig one;
    one.max_doors = 1;
    Found f(one, g);
    f.run(scene, g, depth, gray, room_labels(truth));
    ASSERT_EQ(f.doors.count, 1);
    EXPECT_EQ(f.doors.overflow, 1);
    EXPECT_EQ(f.doors.doors[0].state, DoorState::open);  // the openings come first
    expect_finite(f.doors);
}

TEST(Doors, AClosedDoorSeenOnlyByItsGapFromCloseIsFound) {
    // At 1.6 m a 2 cm ortho pixel covers six image pixels and the gap one of them, so the votes are the
    // image's own differences over the footprint, not a sample of it.
    GapDoor door;
    const RectifiedGeometry& g = door.g;
    const WallScene& scene = door.scene;
    cv::Mat depth, gray, truth;
    scene.render(g, depth, gray, truth);
    Found f(DoorsConfig{}, g);
    f.run(scene, g, depth, gray, room_labels(truth));
    ASSERT_EQ(f.doors.count, 1);
    EXPECT_EQ(f.doors.doors[0].state, DoorState::closed);
    EXPECT_NEAR(f.doors.doors[0].width_m, 0.8, 0.06);
}

// A jamb is a thin line whose contrast dips along it: here the gap's step from the wall's grey rises and
// falls in waves up it, over edge_min on less than outline_support_min of its height. The weaker steps vote
// where they run on along the jamb into strong ones (Canny's hysteresis); without them, no door.
TEST(Doors, AClosedDoorsJambsWhoseContrastDipsAlongThemStillVote) {
    GapDoor door;
    door.scene.gap_contrast_dips = true;  // per pixel 4-16 levels: over edge_min on 39 % of its height, edge_weak_min on 77 %
    const RectifiedGeometry& g = door.g;
    const WallScene& scene = door.scene;
    cv::Mat depth, gray, truth;
    scene.render(g, depth, gray, truth);
    Found f(DoorsConfig{}, g);
    f.run(scene, g, depth, gray, room_labels(truth));
    ASSERT_EQ(f.doors.count, 1);
    EXPECT_EQ(f.doors.doors[0].state, DoorState::closed);
    EXPECT_NEAR(f.doors.doors[0].width_m, 0.8, 0.06);
    DoorsConfig strong_only;
    strong_only.edge_weak_min = strong_only.edge_min;
    Found k(strong_only, g);
    k.run(scene, g, depth, gray, room_labels(truth));
    EXPECT_EQ(k.doors.count, 0);
}

TEST(Doors, ADoorLikePanelOnAWardrobeInFrontOfTheWallIsNoDoor) {
    const RectifiedGeometry g = geometry();
    WallScene scene;
    scene.kind = WallScene::panel;
    scene.top_m = 2.0;
    cv::Mat depth, gray, truth;
    scene.render(g, depth, gray, truth);
    Found f(DoorsConfig{}, g);
    f.run(scene, g, depth, gray, room_labels(truth));
    EXPECT_EQ(f.doors.count, 0);
}

TEST(Doors, AMirrorOrAWindowAboveTheWallsFootIsNoOpening) {
    // Depth beyond the wall in a rectangle from 0.9 to 1.9 m (a mirror shows the room behind the camera,
    // farther than the wall; a window the outside): not standing on the floor line, no opening.
    const RectifiedGeometry g = geometry();
    WallScene scene;
    scene.along0_m = -0.4, scene.along1_m = 0.4, scene.top_m = 1.9;
    cv::Mat depth, gray, truth;
    scene.render(g, depth, gray, truth);
    const cv::Vec3d n = -scene.forward(), u = scene.up();
    for (int y = 0; y < g.image_size.height; ++y)
        for (int x = 0; x < g.image_size.width; ++x) {
            if (truth.at<std::uint8_t>(y, x) != kLabelBeyond) continue;
            const cv::Vec3d ray((x - g.cx) / g.fx, (y - g.cy) / g.fy, 1);
            const double above = u.dot(ray * (scene.wall_m / -n.dot(ray))) + scene.height_m;
            if (above < 0.9) {  // below the mirror: the wall
                depth.at<std::uint16_t>(y, x) = static_cast<std::uint16_t>(std::lround(scene.wall_m / -n.dot(ray) * 1000));
                truth.at<std::uint8_t>(y, x) = kLabelWall;
            }
        }
    Found f(DoorsConfig{}, g);
    f.run(scene, g, depth, gray, room_labels(truth));
    for (int i = 0; i < f.doors.count; ++i) EXPECT_EQ(f.doors.doors[i].state, DoorState::closed) << "an opening in a mirror";
    // A glass door standing on the floor (the depth sees through it): a finite opening, no crash.
    WallScene glass;
    glass.along0_m = -0.4, glass.along1_m = 0.4;
    glass.render(g, depth, gray, truth);
    Found h(DoorsConfig{}, g);
    h.run(glass, g, depth, gray, room_labels(truth));
    expect_finite(h.doors);
}

TEST(DoorsBadInput, NoDepthNoFloorOrAnEdgeOnWallGiveNoDoorAndNoCrash) {
    const RectifiedGeometry g = geometry();
    WallScene scene;
    cv::Mat depth, gray, truth;
    scene.render(g, depth, gray, truth);
    Found f(DoorsConfig{}, g);
    // No depth at all.
    const cv::Mat zeros = cv::Mat::zeros(g.image_size, CV_16UC1);
    f.finder.find(scene.room(), g, zeros, cv::Mat(), cv::Mat(), gray, f.doors);
    EXPECT_EQ(f.doors.count, 0);
    // No floor: nothing to stand a door on.
    RoomModel no_floor = scene.room();
    no_floor.has_floor = false;
    f.finder.find(no_floor, g, depth, cv::Mat(), cv::Mat(), gray, f.doors);
    EXPECT_EQ(f.doors.count, 0);
    // A wall seen edge-on (its plane through the camera's side) and one that is not vertical.
    RoomModel edge_on = scene.room();
    edge_on.walls[0].plane = {cv::Vec3d(1, 0, 0), 1e-3};
    f.finder.find(edge_on, g, depth, cv::Mat(), cv::Mat(), gray, f.doors);
    expect_finite(f.doors);
    RoomModel tilted = scene.room();
    tilted.walls[0].plane = {scene.up(), 2.0};
    f.finder.find(tilted, g, depth, cv::Mat(), cv::Mat(), gray, f.doors);
    EXPECT_EQ(f.doors.count, 0);
    // An empty image: no closed doors looked for, the rest as ever.
    f.finder.find(scene.room(), g, depth, cv::Mat(), cv::Mat(), cv::Mat(), f.doors);
    EXPECT_EQ(f.doors.count, 1);
}

TEST(DoorsBadInput, ADoorCutByTheImageBorderGivesAFiniteDoorOrNone) {
    const RectifiedGeometry g = geometry();
    for (double along0 : {1.6, 2.2, 2.8}) {  // the image's right edge meets the wall about 2.9 m right
        WallScene scene;
        scene.along0_m = along0, scene.along1_m = along0 + 0.9;
        for (auto kind : {WallScene::opening, WallScene::door}) {
            scene.kind = kind;
            cv::Mat depth, gray, truth;
            scene.render(g, depth, gray, truth);
            Found f(DoorsConfig{}, g);
            f.run(scene, g, depth, gray, room_labels(truth));
            expect_finite(f.doors);
            for (int i = 0; i < f.doors.count; ++i) EXPECT_GT(f.doors.doors[i].along1_m, along0 - 0.2);
        }
    }
}
