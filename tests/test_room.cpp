// The planes and room stages' parts on rendered disparity of a known cuboid room: the surfaces, the
// Manhattan cuboid, the camera's height and pitch, the pixel labels, and the bad inputs (no depth, a
// wall at 20 cm, only floor, samples along one line) that must give a room without NaN or a crash.
#include "algo/geometry/plane_segmentation.hpp"
#include "algo/room/room_model.hpp"

#include <gtest/gtest.h>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <vector>

using namespace roomsense::algo;

namespace {

constexpr double kPi = 3.14159265358979323846;

RectifiedGeometry geometry() {
    RectifiedGeometry g;
    g.image_size = cv::Size(320, 240);
    g.fx = g.fy = 300;
    g.cx = g.cx_right = 159.5;
    g.cy = 119.5;
    g.baseline_m = 0.06;
    return g;
}

struct Surface {
    cv::Vec3d n;
    double d;
    std::uint8_t label;
};

// A cuboid room around a camera `height_m` above the floor, pitched up by `pitch_deg`, the room turned
// by `yaw_deg`; walls at `wall_m` ahead, right, behind, left.
struct CuboidRoom {
    cv::Vec3d up, forward, right;
    std::vector<Surface> surfaces;
    double height_m = 2.5;

    CuboidRoom(double camera_height_m, double pitch_deg, double yaw_deg, const double wall_m[4], double roll_deg = 0) {
        const double p = pitch_deg * kPi / 180;
        up = cv::Vec3d(0, -std::cos(p), std::sin(p));
        forward = cv::Vec3d(0, std::sin(p), std::cos(p));
        right = cv::Vec3d(1, 0, 0);
        const double r = roll_deg * kPi / 180;  // the camera turned about its optical axis
        for (cv::Vec3d* v : {&up, &forward, &right})
            *v = cv::Vec3d(std::cos(r) * (*v)[0] - std::sin(r) * (*v)[1], std::sin(r) * (*v)[0] + std::cos(r) * (*v)[1], (*v)[2]);
        surfaces.push_back({up, camera_height_m, kLabelFloor});
        surfaces.push_back({-up, height_m - camera_height_m, kLabelCeiling});
        for (int k = 0; k < 4; ++k) {
            const double a = (yaw_deg + 90.0 * k) * kPi / 180;
            surfaces.push_back({-(std::cos(a) * forward + std::sin(a) * right), wall_m[k], kLabelWall});
        }
    }

    // Renders x16 disparity, depth in mm and labels: the first surface along each pixel's ray.
    void render(const RectifiedGeometry& g, cv::Mat& disparity_x16, cv::Mat& depth_mm, cv::Mat& labels,
                double noise_px = 0.05) const {
        disparity_x16.create(g.image_size, CV_16SC1);
        depth_mm.create(g.image_size, CV_16UC1);
        labels.create(g.image_size, CV_8UC1);
        cv::RNG rng(7);
        for (int y = 0; y < g.image_size.height; ++y)
            for (int x = 0; x < g.image_size.width; ++x) {
                const cv::Vec3d ray((x - g.cx) / g.fx, (y - g.cy) / g.fy, 1);
                double z = 1e9;
                std::uint8_t label = 0;
                for (const Surface& s : surfaces) {
                    const double facing = s.n.dot(ray);
                    if (facing >= 0) continue;
                    const double t = -s.d / facing;
                    if (t < z) z = t, label = s.label;
                }
                const double disparity = g.fx * g.baseline_m / z + rng.gaussian(noise_px);
                disparity_x16.at<std::int16_t>(y, x) = static_cast<std::int16_t>(std::lround(disparity * 16));
                depth_mm.at<std::uint16_t>(y, x) = static_cast<std::uint16_t>(std::lround(z * 1000));
                labels.at<std::uint8_t>(y, x) = label;
            }
    }
};

// A surface measured at pixel (x, y), `t` metres along the optical axis: its disparity and depth.
void measure(const RectifiedGeometry& g, cv::Mat& disparity_x16, cv::Mat& depth_mm, int y, int x, double t) {
    disparity_x16.at<std::int16_t>(y, x) = static_cast<std::int16_t>(std::lround(g.fx * g.baseline_m / t * 16));
    depth_mm.at<std::uint16_t>(y, x) = static_cast<std::uint16_t>(std::lround(t * 1000));
}

// A cabinet front 1 m nearer than the wall ahead (2 m off), 0.8 m high, in image columns 110..209: measured
// into `disparity` and `depth`, clutter in `truth`; returns its pixels.
cv::Mat add_cabinet(const CuboidRoom& scene, const RectifiedGeometry& g, cv::Mat& disparity, cv::Mat& depth, cv::Mat& truth) {
    const Surface cabinet{scene.surfaces[2].n, 2.0, kLabelClutter};
    const double camera_height_m = scene.surfaces[0].d;
    cv::Mat pixels(g.image_size, CV_8UC1, cv::Scalar(0));
    for (int y = 0; y < g.image_size.height; ++y)
        for (int x = 110; x < 210; ++x) {
            const cv::Vec3d ray((x - g.cx) / g.fx, (y - g.cy) / g.fy, 1);
            const double t = -cabinet.d / cabinet.n.dot(ray);
            const double above_floor = scene.up.dot(ray * t) + camera_height_m;
            if (t > 0 && t < depth.at<std::uint16_t>(y, x) * 1e-3 && above_floor > 0 && above_floor < 0.8) {
                measure(g, disparity, depth, y, x, t);
                truth.at<std::uint8_t>(y, x) = kLabelClutter;
                pixels.at<std::uint8_t>(y, x) = 255;
            }
        }
    return pixels;
}

double angle_deg(const cv::Vec3d& a, const cv::Vec3d& b) {
    return std::acos(std::clamp(a.dot(b) / (cv::norm(a) * cv::norm(b)), -1.0, 1.0)) * 180 / kPi;
}

struct Built {
    Arena arena{64u << 20, "test"};
    PlaneSegmentation planes;
    RoomBuilder builder;
    RoomModel room;
    cv::Mat labels;
    Built(const PlanesConfig& pc, const RoomConfig& rc, const RectifiedGeometry& g)
        : planes(pc, g, g.image_size, arena), builder(rc, g.image_size, arena) {}

    void run(const cv::Mat& disparity_x16, const cv::Mat& depth_mm, const RectifiedGeometry& g) {
        planes.run(disparity_x16, cv::Mat(), cv::Mat());
        room = builder.build(planes.planes(), planes.plane_count(), planes.cell_planes(), planes.cell_px(), depth_mm, cv::Mat(), g);
        labels.create(g.image_size, CV_8UC1);
        builder.label(room, g, depth_mm, cv::Mat(), cv::Mat(), labels);
    }
};

// The room from the depth alone (no planes): the sweeps and their tests on the measured points.
RoomModel room_from_depth(const RoomConfig& rc, const RectifiedGeometry& g, const cv::Mat& depth_mm) {
    Arena arena(16u << 20, "test");
    RoomBuilder builder(rc, g.image_size, arena);
    return builder.build(nullptr, 0, cv::Mat(), 16, depth_mm, cv::Mat(), g);
}

// The share of the pixels `where` (a mask) that `labels` gives `label`.
double share(const cv::Mat& labels, const cv::Mat& where, std::uint8_t label) {
    return static_cast<double>(cv::countNonZero(where & (labels == label))) / cv::countNonZero(where);
}

void expect_finite(const RoomModel& room) {
    EXPECT_TRUE(std::isfinite(room.floor.plane.d) && std::isfinite(room.ceiling.plane.d));
    for (int i = 0; i < room.wall_count; ++i) {
        EXPECT_TRUE(std::isfinite(room.walls[i].plane.d));
        EXPECT_NEAR(cv::norm(room.walls[i].plane.n), 1.0, 1e-6);
    }
    EXPECT_TRUE(std::isfinite(room.pitch_deg) && std::isfinite(room.roll_deg) && std::isfinite(room.yaw_deg));
}

class RoomOfACuboid : public ::testing::TestWithParam<const char*> {};

TEST_P(RoomOfACuboid, FloorWallsCeilingHeightAndLabels) {
    const RectifiedGeometry g = geometry();
    const double walls[4] = {3.0, 1.5, 2.0, 1.2};
    RectifiedGeometry wide = g;  // a wide view: floor, ceiling and three walls
    wide.fx = wide.fy = 200;
    const CuboidRoom truth(1.0, 5, 25, walls);
    cv::Mat disparity, depth, truth_labels;
    truth.render(wide, disparity, depth, truth_labels);
    PlanesConfig pc;
    pc.fitter = GetParam();
    Built b(pc, RoomConfig{}, wide);
    b.run(disparity, depth, wide);
    const RoomModel& r = b.room;
    ASSERT_TRUE(r.found);
    ASSERT_TRUE(r.has_floor);
    EXPECT_LT(angle_deg(r.floor.plane.n, truth.up), 1.0);
    EXPECT_NEAR(r.floor.plane.d, 1.0, 0.02);
    EXPECT_NEAR(r.camera_height_m, 1.0, 0.02);
    EXPECT_NEAR(r.pitch_deg, 5, 1.0);
    EXPECT_NEAR(r.roll_deg, 0, 1.0);
    ASSERT_TRUE(r.has_ceiling);
    EXPECT_NEAR(r.height_m, truth.height_m, 0.03 * truth.height_m);
    // The walls seen (ahead and left: the room's turn hides the right one), each within 2 degrees and
    // 5 cm; none that is not there.
    int matched = 0;
    for (int i = 0; i < r.wall_count; ++i) {
        bool found = false;
        for (int k = 2; k < 6; ++k)
            if (angle_deg(r.walls[i].plane.n, truth.surfaces[k].n) < 2 &&
                std::abs(r.walls[i].plane.d - truth.surfaces[k].d) < 0.05)
                found = true;
        EXPECT_TRUE(found) << "wall " << i << " n " << r.walls[i].plane.n << " d " << r.walls[i].plane.d;
        matched += found;
    }
    EXPECT_EQ(matched, 2);
    EXPECT_LT(r.width_m, 0);  // the right wall is not seen: no width
    EXPECT_LT(r.depth_m, 0);
    expect_finite(r);
    // Every pixel but the creases' neighbours labelled as the truth.
    const double wrong = static_cast<double>(cv::countNonZero(b.labels != truth_labels)) / static_cast<double>(truth_labels.total());
    EXPECT_LT(wrong, 0.02);
}

INSTANTIATE_TEST_SUITE_P(Fitters, RoomOfACuboid, ::testing::Values("irls", "ransac"));

TEST(RoomOfACuboid, ClutterInFrontOfAWallIsLabelledClutterAndIsNotTheWall) {
    const RectifiedGeometry g = geometry();
    const double walls[4] = {3.0, 1.5, 2.0, 1.2};
    CuboidRoom scene(0.3, 10, 0, walls);
    cv::Mat disparity, depth, truth_labels;
    scene.render(g, disparity, depth, truth_labels);
    add_cabinet(scene, g, disparity, depth, truth_labels);  // in the middle of the image
    Built b(PlanesConfig{}, RoomConfig{}, g);
    b.run(disparity, depth, g);
    bool wall_ahead = false;
    for (int i = 0; i < b.room.wall_count; ++i) {
        EXPECT_GT(std::abs(b.room.walls[i].plane.d - 2.0), 0.2) << "the cabinet became a wall";
        wall_ahead |= angle_deg(b.room.walls[i].plane.n, scene.surfaces[2].n) < 2 &&
                      std::abs(b.room.walls[i].plane.d - 3.0) < 0.05;
    }
    EXPECT_TRUE(wall_ahead);
    const cv::Mat clutter = truth_labels == kLabelClutter;
    const double found = static_cast<double>(cv::countNonZero(clutter & (b.labels == kLabelClutter))) /
                         cv::countNonZero(clutter);
    EXPECT_GT(found, 0.95);
}

// A plain cabinet front gives stereo depth only along its edges; its colour region and texture say the
// rest of it is the same object. A plain wall's hole and a textured wall's patch stay wall.
TEST(RoomOfACuboid, APlainCabinetMeasuredOnlyAtItsEdgesIsClutterThroughItsColourRegion) {
    const RectifiedGeometry g = geometry();
    const double walls[4] = {3.0, 1.5, 2.0, 1.2};
    CuboidRoom scene(0.3, 10, 0, walls);
    cv::Mat disparity, depth, truth_labels;
    scene.render(g, disparity, depth, truth_labels);
    cv::Mat regions(g.image_size, CV_16UC1, cv::Scalar(1));  // 1: the room's surfaces
    cv::Mat wall_mask(g.image_size, CV_8UC1, cv::Scalar(255));
    const cv::Mat cabinet = add_cabinet(scene, g, disparity, depth, truth_labels);
    regions.setTo(2, cabinet);
    wall_mask.setTo(0, cabinet);
    // A textured band of the wall ahead (not wall-like, its own region) above the cabinet, running out of
    // view at the top (a patch set in the wall would be an object on it: a picture).
    const cv::Rect patch(130, 0, 60, 40);
    regions(patch).setTo(3);
    wall_mask(patch).setTo(0);
    Built b(PlanesConfig{}, RoomConfig{}, g);
    b.run(disparity, depth, g);
    ASSERT_TRUE(b.room.found);
    // The depth the matcher would give: the cabinet's and the patch's 3-pixel rims, and a hole in the wall.
    cv::Mat rimmed = depth.clone();
    for (const std::uint16_t id : {std::uint16_t{2}, std::uint16_t{3}}) {
        cv::Mat inside = regions == id, core;
        cv::erode(inside, core, cv::Mat(), cv::Point(-1, -1), 3);
        rimmed.setTo(0, core);
    }
    const cv::Rect hole(20, 20, 40, 40);
    rimmed(hole).setTo(0);
    ASSERT_EQ(cv::countNonZero(truth_labels(hole) != kLabelWall), 0);
    cv::Mat cabinet_core;
    cv::erode(regions == 2, cabinet_core, cv::Mat(), cv::Point(-1, -1), 3);
    cv::Mat labels(g.image_size, CV_8UC1);
    b.builder.label(b.room, g, rimmed, cv::Mat(), cv::Mat(), labels, regions, wall_mask);
    EXPECT_GT(share(labels, cabinet_core, kLabelClutter), 0.99);
    EXPECT_GT(share(labels, regions == 3, kLabelWall), 0.99) << "a textured wall is not clutter";
    EXPECT_GT(share(labels(hole), cv::Mat(hole.size(), CV_8UC1, cv::Scalar(255)), kLabelWall), 0.99);
    // Without the regions' votes the box alone labels the cabinet's unmeasured inside: wall and floor.
    RoomConfig off;
    off.label_region_votes_min = 0;
    Built without(PlanesConfig{}, off, g);
    without.run(disparity, depth, g);
    without.builder.label(without.room, g, rimmed, cv::Mat(), cv::Mat(), labels, regions, wall_mask);
    EXPECT_LT(share(labels, cabinet_core, kLabelClutter), 0.01);
}

// A repeated pattern (a striped panelling) fools the matcher here and there: pixels scattered over the
// wall ahead measured 40 % nearer. Their colour region is the wall's, whose measured pixels mostly lie on
// it: they are the wall. A cabinet, its own region, all of it in front, stays clutter.
TEST(RoomOfACuboid, StrayMismatchesInAWallsColourRegionAreTheWallAndACabinetStaysClutter) {
    const RectifiedGeometry g = geometry();
    const double walls[4] = {3.0, 1.5, 2.0, 1.2};
    CuboidRoom scene(0.3, 10, 0, walls);
    cv::Mat disparity, depth, truth_labels;
    scene.render(g, disparity, depth, truth_labels);
    cv::Mat regions(g.image_size, CV_16UC1, cv::Scalar(1));
    const cv::Mat wall_mask(g.image_size, CV_8UC1, cv::Scalar(255));
    regions.setTo(2, add_cabinet(scene, g, disparity, depth, truth_labels));
    Built b(PlanesConfig{}, RoomConfig{}, g);
    b.run(disparity, depth, g);
    ASSERT_TRUE(b.room.found);
    cv::Mat fooled = depth.clone(), stray(g.image_size, CV_8UC1, cv::Scalar(0));
    cv::RNG rng(3);
    for (int y = 0; y < g.image_size.height; y += 2)
        for (int x = 0; x < g.image_size.width; x += 2)
            if (truth_labels.at<std::uint8_t>(y, x) == kLabelWall && rng.uniform(0.0, 1.0) < 0.15) {
                fooled.at<std::uint16_t>(y, x) = static_cast<std::uint16_t>(depth.at<std::uint16_t>(y, x) * 0.6);
                stray.at<std::uint8_t>(y, x) = 255;
            }
    ASSERT_GT(cv::countNonZero(stray), 500);
    const cv::Mat is_cabinet = truth_labels == kLabelClutter;
    cv::Mat labels(g.image_size, CV_8UC1);
    b.builder.label(b.room, g, fooled, cv::Mat(), cv::Mat(), labels, regions, wall_mask);
    EXPECT_GT(share(labels, stray, kLabelWall), 0.99);
    EXPECT_GT(share(labels, is_cabinet, kLabelClutter), 0.95);  // (its foot is within the floor's tolerance)
    RoomConfig off;
    off.label_region_outlier_share = 0;
    Built without(PlanesConfig{}, off, g);
    without.run(disparity, depth, g);
    without.builder.label(without.room, g, fooled, cv::Mat(), cv::Mat(), labels, regions, wall_mask);
    EXPECT_LT(share(labels, stray, kLabelWall), 0.01);
    EXPECT_GT(share(labels, is_cabinet, kLabelClutter), 0.95);
}

// A picture hangs on the wall ahead, within the depth's tolerance of it: its frame is not wall-like (the
// texture stage), its canvas is, inside the frame. The patch is set in the wall: clutter. A plain
// region that stands on the floor (a door's leaf) is not set in the wall and stays wall.
TEST(RoomOfACuboid, APictureOnTheWallIsClutterAndAPlainPatchOnTheFloorIsNot) {
    const RectifiedGeometry g = geometry();
    const double walls[4] = {3.0, 1.5, 2.0, 1.2};
    CuboidRoom scene(0.3, 10, 0, walls);
    cv::Mat disparity, depth, truth_labels;
    scene.render(g, disparity, depth, truth_labels);
    cv::Mat regions(g.image_size, CV_16UC1, cv::Scalar(1));  // 1: the walls
    regions.setTo(4, truth_labels == kLabelFloor);
    cv::Mat wall_mask(g.image_size, CV_8UC1, cv::Scalar(255));
    const cv::Rect picture(120, 30, 80, 50), canvas(126, 36, 68, 38);
    ASSERT_EQ(cv::countNonZero(truth_labels(picture) != kLabelWall), 0);
    regions(picture).setTo(2);
    wall_mask(picture).setTo(0);
    regions(canvas).setTo(3);
    wall_mask(canvas).setTo(255);
    // The leaf: from 60 rows down to the floor, where its region meets the floor's.
    cv::Mat leaf = cv::Mat::zeros(g.image_size, CV_8UC1);
    leaf(cv::Rect(230, 60, 40, g.image_size.height - 60)).setTo(255);
    leaf &= truth_labels == kLabelWall;
    regions.setTo(5, leaf);
    wall_mask.setTo(0, leaf);
    Built b(PlanesConfig{}, RoomConfig{}, g);
    b.run(disparity, depth, g);
    ASSERT_TRUE(b.room.found);
    cv::Mat labels(g.image_size, CV_8UC1);
    b.builder.label(b.room, g, depth, cv::Mat(), cv::Mat(), labels, regions, wall_mask);
    EXPECT_GT(share(labels, regions == 2, kLabelClutter), 0.99) << "the frame";
    EXPECT_GT(share(labels, regions == 3, kLabelClutter), 0.99) << "the canvas";
    EXPECT_GT(share(labels, leaf, kLabelWall), 0.95) << "a plain patch standing on the floor";
    const double wall_share = share(labels, regions == 1, kLabelWall);
    RoomConfig off;
    off.label_on_wall_border_min = 0;
    Built without(PlanesConfig{}, off, g);
    without.run(disparity, depth, g);
    without.builder.label(without.room, g, depth, cv::Mat(), cv::Mat(), labels, regions, wall_mask);
    EXPECT_GT(share(labels, regions == 3, kLabelWall), 0.99) << "without the rule the box says wall";
    EXPECT_NEAR(share(labels, regions == 1, kLabelWall), wall_share, 1e-9) << "the walls' own region is unchanged";
}

// Stereo's depth error grows with the square of the depth: on a far wall, a patch whose disparity is
// off by 0.4 px lies in front of the wall by more than 4 % of its depth, and is still the wall.
TEST(RoomOfACuboid, AFarWallsDepthNoiseOfAFewTenthsOfAPixelIsStillTheWall) {
    const RectifiedGeometry g = geometry();
    const double walls[4] = {5.0, 1.5, 2.0, 1.2};
    CuboidRoom scene(0.3, 10, 0, walls);
    cv::Mat disparity, depth, truth_labels;
    scene.render(g, disparity, depth, truth_labels);
    Built b(PlanesConfig{}, RoomConfig{}, g);
    b.run(disparity, depth, g);
    ASSERT_TRUE(b.room.found);
    // A patch of the far wall, 5 m ahead (4.5 m and more along the ray).
    cv::Mat in_patch = cv::Mat::zeros(g.image_size, CV_8UC1);
    in_patch(cv::Rect(100, 20, 120, 80)).setTo(255);
    in_patch &= (truth_labels == kLabelWall) & (depth >= 4500);
    ASSERT_GT(cv::countNonZero(in_patch), 1000);
    cv::Mat noisy = depth.clone();
    const double fb = g.fx * g.baseline_m;
    for (int y = 0; y < g.image_size.height; ++y)
        for (int x = 0; x < g.image_size.width; ++x) {
            if (in_patch.at<std::uint8_t>(y, x) == 0) continue;
            auto& z = noisy.at<std::uint16_t>(y, x);
            z = static_cast<std::uint16_t>(std::lround(1000 * fb / (fb / (z * 1e-3) + 0.4)));
        }
    cv::Mat labels(g.image_size, CV_8UC1);
    b.builder.label(b.room, g, noisy, cv::Mat(), cv::Mat(), labels, cv::Mat(), cv::Mat());
    EXPECT_GT(share(labels, in_patch, kLabelWall), 0.99);
    RoomConfig linear;
    linear.label_tolerance_px = 0;
    Built without(PlanesConfig{}, linear, g);
    without.run(disparity, depth, g);
    without.builder.label(without.room, g, noisy, cv::Mat(), cv::Mat(), labels, cv::Mat(), cv::Mat());
    EXPECT_GT(share(labels, in_patch, kLabelClutter), 0.99) << "with the linear tolerance alone it is clutter";
}

// A wide cabinet, 1 m high, before a matte wall that gives no depth: the farthest plane ahead is the
// cabinet's front. The side wall's points that cross that plane reach the ceiling, but they are a few
// of the plane's: the cabinet does not stand tall and is no wall.
TEST(RoomOfACuboid, ACabinetBeforeAMatteWallIsNoWallForTheFewTallPointsCrossingItsPlane) {
    const RectifiedGeometry g = geometry();
    const double walls[4] = {3.0, 0.9, 2.0, 1.2};
    CuboidRoom scene(0.3, 10, 0, walls);
    cv::Mat disparity, depth, truth_labels;
    scene.render(g, disparity, depth, truth_labels);
    const Surface cabinet{scene.surfaces[2].n, 2.0, kLabelClutter};
    int tall_crossing = 0;
    for (int y = 0; y < g.image_size.height; ++y)
        for (int x = 0; x < g.image_size.width; ++x) {
            const cv::Vec3d ray((x - g.cx) / g.fx, (y - g.cy) / g.fy, 1);
            const cv::Vec3d on_surface = ray * (depth.at<std::uint16_t>(y, x) * 1e-3);
            if (std::abs(scene.forward.dot(on_surface) - 3.0) < 0.01) {  // the matte wall ahead
                disparity.at<std::int16_t>(y, x) = 0;
                depth.at<std::uint16_t>(y, x) = 0;
                continue;
            }
            tall_crossing += std::abs(scene.forward.dot(on_surface) - 2.0) < 0.05 &&
                             scene.up.dot(on_surface) + 0.3 > 1.5;
            if (x >= 240) continue;
            const double t = -cabinet.d / cabinet.n.dot(ray);
            const double above_floor = scene.up.dot(ray * t) + 0.3;
            if (t > 0 && t < depth.at<std::uint16_t>(y, x) * 1e-3 && above_floor > 0 && above_floor < 1.0) {
                measure(g, disparity, depth, y, x, t);
            }
        }
    ASSERT_GT(tall_crossing, 0) << "the side wall crosses the cabinet's plane in view";
    const auto cabinet_is_a_wall = [&](const RoomModel& room) {
        for (int i = 0; i < room.wall_count; ++i)
            if (angle_deg(room.walls[i].plane.n, cabinet.n) < 3 && std::abs(room.walls[i].plane.d - 2.0) < 0.15)
                return true;
        return false;
    };
    Built b(PlanesConfig{}, RoomConfig{}, g);
    b.run(disparity, depth, g);
    ASSERT_TRUE(b.room.found);
    EXPECT_FALSE(cabinet_is_a_wall(b.room));
    bool side_wall = false;
    for (int i = 0; i < b.room.wall_count; ++i)
        side_wall |= angle_deg(b.room.walls[i].plane.n, scene.surfaces[3].n) < 3 &&
                     std::abs(b.room.walls[i].plane.d - 0.9) < 0.05;
    EXPECT_TRUE(side_wall);
    RoomConfig one_point;  // the old test: a single tall point in the plane's window was enough
    one_point.wall_tall_share_min = 0;
    Built old(PlanesConfig{}, one_point, g);
    old.run(disparity, depth, g);
    EXPECT_TRUE(cabinet_is_a_wall(old.room));
}

TEST(RoomOfACuboid, AFloorSeenOnlyAlongItsGroutLinesGivesUpAndTheCameraHeight) {
    // No plane at all (a dark floor measured only along its grout lines), the camera pitched and rolled
    // away from the nominal up: up is where the low points gather, not the nominal one.
    const RectifiedGeometry g = geometry();
    const double walls[4] = {3.0, 2.5, 2.0, 2.5};
    const CuboidRoom scene(0.3, 10, 0, walls, 6);
    cv::Mat disparity, depth, labels;
    scene.render(g, disparity, depth, labels);
    for (int y = 0; y < g.image_size.height; ++y)
        for (int x = 0; x < g.image_size.width; ++x) {
            const double z = depth.at<std::uint16_t>(y, x) * 1e-3;
            const cv::Vec3d p((x - g.cx) / g.fx * z, (y - g.cy) / g.fy * z, z);
            const double a = std::fmod(p.dot(scene.forward) + 10, 0.25), b = std::fmod(p.dot(scene.right) + 10, 0.25);
            if (labels.at<std::uint8_t>(y, x) != kLabelFloor || (a > 0.01 && b > 0.01)) depth.at<std::uint16_t>(y, x) = 0;
        }
    ASSERT_GT(cv::countNonZero(depth), 500);
    const RoomModel room = room_from_depth(RoomConfig{}, g, depth);
    ASSERT_TRUE(room.has_floor);
    EXPECT_LT(angle_deg(room.floor.plane.n, scene.up), 1.0);
    EXPECT_NEAR(room.camera_height_m, 0.3, 0.03);
    expect_finite(room);
}

// Matte walls give no depth; only the floor is measured, up to the walls' feet. The texture stage calls
// the walls wall-like from the image's top down to their feet: they stand tall there, and the contact
// line places them. Without that, no wall stands tall.
TEST(RoomOfACuboid, MatteWallsMeasuredOnlyAtTheirFeetAreFoundUnderAWallLikeSurface) {
    const RectifiedGeometry g = geometry();
    const double walls[4] = {3.0, 1.5, 2.0, 1.2};
    CuboidRoom scene(0.3, 10, 0, walls);
    cv::Mat disparity, depth, truth_labels;
    scene.render(g, disparity, depth, truth_labels);
    const cv::Mat on_walls = truth_labels == kLabelWall;
    depth.setTo(0, on_walls);
    disparity.setTo(0, on_walls);
    cv::Mat wall_mask = on_walls.clone();
    Arena arena(64u << 20, "test");
    PlaneSegmentation planes(PlanesConfig{}, g, g.image_size, arena);
    planes.run(disparity, cv::Mat(), cv::Mat());
    const auto build = [&](const RoomConfig& rc) {
        Arena a(16u << 20, "test");
        RoomBuilder builder(rc, g.image_size, a);
        return builder.build(planes.planes(), planes.plane_count(), planes.cell_planes(), planes.cell_px(), depth,
                             wall_mask, g);
    };
    const RoomModel room = build(RoomConfig{});
    ASSERT_TRUE(room.has_floor);
    int found = 0;
    for (const int k : {2, 3, 5}) {  // ahead, right, left: in view
        const Surface& truth = scene.surfaces[k];
        for (int i = 0; i < room.wall_count; ++i)
            found += angle_deg(room.walls[i].plane.n, truth.n) < 2 && std::abs(room.walls[i].plane.d - truth.d) < 0.1;
    }
    EXPECT_GE(found, 2);
    for (int i = 0; i < room.wall_count; ++i) {
        bool true_wall = false;
        for (int k = 2; k < 6; ++k)
            true_wall |= angle_deg(room.walls[i].plane.n, scene.surfaces[k].n) < 2 &&
                         std::abs(room.walls[i].plane.d - scene.surfaces[k].d) < 0.1;
        EXPECT_TRUE(true_wall) << "wall " << i << " at " << room.walls[i].plane.d;
    }
    RoomConfig measured_only;
    measured_only.wall_foot_max_m = 0;
    EXPECT_EQ(build(measured_only).wall_count, 0);
    // Where the texture stage calls nothing wall-like, the feet alone make no wall.
    wall_mask.setTo(0);
    EXPECT_EQ(build(RoomConfig{}).wall_count, 0) << "no wall-like surface above the feet";
}

TEST(RoomOfACuboid, AVerticalPoleIsNoWall) {
    // A pillar's face 10 cm wide to the right, from floor to ceiling, before a matte wall ahead (no depth
    // of its own), where the right wall is out of view: it faces the right wall's direction and stands
    // tall, but it is a line, not a wall.
    const RectifiedGeometry g = geometry();
    const double walls[4] = {3.0, 2.5, 2.0, 2.5};
    const CuboidRoom scene(0.5, 5, 0, walls);
    cv::Mat disparity, depth, labels;
    scene.render(g, disparity, depth, labels);
    for (int y = 0; y < g.image_size.height; ++y)
        for (int x = 0; x < g.image_size.width; ++x) {
            const cv::Vec3d ray((x - g.cx) / g.fx, (y - g.cy) / g.fy, 1);
            if (std::abs(ray.dot(scene.forward) * depth.at<std::uint16_t>(y, x) * 1e-3 - 3.0) < 0.01) {
                disparity.at<std::int16_t>(y, x) = 0;  // the matte wall ahead
                depth.at<std::uint16_t>(y, x) = 0;
            }
            const double t = 2.0 / ray.dot(scene.forward);
            const cv::Vec3d p = ray * t;
            const double above_floor = scene.up.dot(p) + 0.5;
            if (std::abs(p.dot(scene.right) - 0.9) > 0.05 || above_floor < 0 || above_floor > scene.height_m) continue;
            measure(g, disparity, depth, y, x, t);
        }
    auto pole_is_a_wall = [&](double min_width_m) {
        RoomConfig rc;
        rc.min_span = 0.01;  // the pole's few columns pass the span test: the width test is what is left
        rc.wall_min_width_m = min_width_m;
        Built b(PlanesConfig{}, rc, g);
        b.run(disparity, depth, g);
        EXPECT_TRUE(b.room.has_floor);
        bool pole = false;
        for (int i = 0; i < b.room.wall_count; ++i)
            pole |= angle_deg(b.room.walls[i].plane.n, -scene.right) < 3 && std::abs(b.room.walls[i].plane.d - 0.9) < 0.1;
        expect_finite(b.room);
        return pole;
    };
    EXPECT_TRUE(pole_is_a_wall(0)) << "without the width test the pole is taken (the scene tests the rule)";
    EXPECT_FALSE(pole_is_a_wall(RoomConfig{}.wall_min_width_m));
}

TEST(RoomOfACuboid, ATallUnitsSideIsNoWallWhereTheWallBehindItIsSeenPastItsNearEnd) {
    // A tall unit 0.6 m wide and deep against the wall ahead, to the left: its side facing the camera
    // stands 0.6 m to the left, tall and wide, where the left wall is out of view. The wall ahead is seen
    // on both sides of the side's plane: right of the unit and left of it, past the side's near end,
    // which a wall's corner with the wall ahead cannot be.
    const RectifiedGeometry g = geometry();
    const double walls[4] = {3.0, 1.5, 2.0, 2.0};
    const CuboidRoom scene(0.5, 5, 0, walls);
    cv::Mat disparity, depth, labels;
    scene.render(g, disparity, depth, labels);
    for (int y = 0; y < g.image_size.height; ++y)
        for (int x = 0; x < g.image_size.width; ++x) {
            const cv::Vec3d ray((x - g.cx) / g.fx, (y - g.cy) / g.fy, 1);
            double nearest = depth.at<std::uint16_t>(y, x) * 1e-3;
            bool hit = false;
            auto face = [&](const cv::Vec3d& n, double d, auto inside) {
                const double t = -d / n.dot(ray);
                const cv::Vec3d p = ray * t;
                const double above_floor = scene.up.dot(p) + 0.5;
                if (t > 0 && t < nearest && above_floor > 0 && above_floor < 2.2 && inside(p)) nearest = t, hit = true;
            };
            face(-scene.forward, 2.4, [&](const cv::Vec3d& p) {  // the front, 2.4 m ahead
                const double lateral = p.dot(scene.right);
                return lateral > -1.2 && lateral < -0.6;
            });
            face(scene.right, 0.6, [&](const cv::Vec3d& p) {  // the side, 0.6 m to the left
                const double ahead = p.dot(scene.forward);
                return ahead > 2.4 && ahead < 3.0;
            });
            if (!hit) continue;
            measure(g, disparity, depth, y, x, nearest);
        }
    auto side_is_a_wall = [&](double corner_margin_m) {
        RoomConfig rc;
        rc.corner_margin_m = corner_margin_m;
        Built b(PlanesConfig{}, rc, g);
        b.run(disparity, depth, g);
        bool side = false, ahead = false;
        for (int i = 0; i < b.room.wall_count; ++i) {
            const RoomSurface& w = b.room.walls[i];
            side |= angle_deg(w.plane.n, scene.right) < 3 && std::abs(w.plane.d - 0.6) < 0.1;
            ahead |= angle_deg(w.plane.n, -scene.forward) < 3 && std::abs(w.plane.d - 3.0) < 0.1;
        }
        EXPECT_TRUE(ahead);
        expect_finite(b.room);
        return side;
    };
    EXPECT_TRUE(side_is_a_wall(0)) << "without the corner test the side is taken (the scene tests the rule)";
    EXPECT_FALSE(side_is_a_wall(RoomConfig{}.corner_margin_m));
}

TEST(RoomOfACuboid, AMatteCeilingIsPlacedByTheWallsTopEdgesThroughTheDepthsNoise) {
    // A matte ceiling (no depth of its own) over far walls, the depth from disparity with a quarter
    // pixel of noise: at 4-5 m the creases' points scatter by a few decimetres, some above the ceiling.
    RectifiedGeometry g = geometry();
    g.fx = g.fy = 200;
    const double walls[4] = {4.5, 3.0, 4.0, 3.0};
    const CuboidRoom scene(0.4, 10, 20, walls);
    cv::Mat disparity, depth, labels;
    scene.render(g, disparity, depth, labels, 0.25);
    for (int y = 0; y < g.image_size.height; ++y)
        for (int x = 0; x < g.image_size.width; ++x) {
            const double d_px = disparity.at<std::int16_t>(y, x) / 16.0;
            const bool ceiling = labels.at<std::uint8_t>(y, x) == kLabelCeiling;
            if (ceiling) disparity.at<std::int16_t>(y, x) = 0;
            depth.at<std::uint16_t>(y, x) =
                ceiling || d_px <= 0 ? 0 : static_cast<std::uint16_t>(std::lround(1000 * g.fx * g.baseline_m / d_px));
        }
    // The depth alone, no planes: the sweeps and their tests on the points.
    const RoomModel room = room_from_depth(RoomConfig{}, g, depth);
    ASSERT_TRUE(room.has_floor);
    ASSERT_TRUE(room.has_ceiling);
    EXPECT_NEAR(room.height_m, scene.height_m, 0.03 * scene.height_m);
    expect_finite(room);
    // The noise does put points above the ceiling: with none allowed it is refused.
    RoomConfig strict;
    strict.beyond_share_max = 0;
    EXPECT_FALSE(room_from_depth(strict, g, depth).has_ceiling);
}

TEST(RoomOfACuboid, ACeilingSeenAtItsCreasesGivesUpWhereNoFloorIsSeen) {
    // The floor hidden (no depth), the walls matte but for the creases under the ceiling, the camera
    // pitched up 12 degrees against a nominal 0: down is where the points above the camera gather.
    RectifiedGeometry g = geometry();
    g.fx = g.fy = 200;
    const double walls[4] = {3.0, 2.0, 2.5, 2.0};
    const CuboidRoom scene(0.4, 12, 20, walls, 2);
    cv::Mat disparity, depth, labels;
    scene.render(g, disparity, depth, labels);
    for (int y = 0; y < g.image_size.height; ++y)
        for (int x = 0; x < g.image_size.width; ++x) {
            const cv::Vec3d ray((x - g.cx) / g.fx, (y - g.cy) / g.fy, 1);
            const double above_floor = scene.up.dot(ray * (depth.at<std::uint16_t>(y, x) * 1e-3)) + 0.4;
            if (labels.at<std::uint8_t>(y, x) != kLabelWall || above_floor < scene.height_m - 0.1)
                depth.at<std::uint16_t>(y, x) = 0;
        }
    ASSERT_GT(cv::countNonZero(depth), 500);
    const RoomModel room = room_from_depth(RoomConfig{}, g, depth);
    expect_finite(room);
    EXPECT_FALSE(room.has_floor);
    ASSERT_TRUE(room.has_ceiling);
    EXPECT_LT(angle_deg(room.ceiling.plane.n, -scene.up), 1.5);
    EXPECT_NEAR(room.ceiling.plane.d, scene.height_m - 0.4, 0.05);
    EXPECT_LT(angle_deg(room.up, scene.up), 1.5);
}

TEST(RoomOfACuboid, AWallThatRunsOutOfViewAtTheTopGivesNoCeiling) {
    // A camera 0.95 m from a wall it looks at: the wall fills the image's top, no ceiling is in view. The
    // matcher's border leaves the first rows without depth; the wall's highest points there are where the
    // view ends, not a crease (and they are on the wall's plane: no ceiling is made of them either).
    const RectifiedGeometry g = geometry();
    const double walls[4] = {0.95, 2.0, 3.0, 2.0};
    const CuboidRoom scene(0.2, 0, 0, walls);
    cv::Mat disparity, depth, labels;
    scene.render(g, disparity, depth, labels);
    ASSERT_EQ(cv::countNonZero(labels.rowRange(0, 5) == kLabelCeiling), 0);
    disparity.rowRange(0, 4).setTo(0);
    depth.rowRange(0, 4).setTo(0);
    Built b(PlanesConfig{}, RoomConfig{}, g);
    b.run(disparity, depth, g);
    ASSERT_TRUE(b.room.has_floor);
    EXPECT_FALSE(b.room.has_ceiling) << "a ceiling " << b.room.ceiling.plane.d << " m above the camera";
    expect_finite(b.room);
}

TEST(RoomOfACuboid, ALevelSurfaceLowerThanARoomIsNoCeiling) {
    // A box 1.4 m high around the camera: its top is seen as a ceiling would be, but no room is that low
    // (a shelf's or a cabinet's top, seen from under it); allowed lower, it is the ceiling.
    RectifiedGeometry g = geometry();
    g.fx = g.fy = 200;
    const double walls[4] = {3.0, 1.5, 2.0, 1.2};
    CuboidRoom scene(0.5, 5, 25, walls);
    scene.height_m = 1.4;
    scene.surfaces[1].d = scene.height_m - 0.5;
    cv::Mat disparity, depth, labels;
    scene.render(g, disparity, depth, labels);
    Built b(PlanesConfig{}, RoomConfig{}, g);
    b.run(disparity, depth, g);
    ASSERT_TRUE(b.room.has_floor);
    EXPECT_FALSE(b.room.has_ceiling);
    RoomConfig low;
    low.room_height_min_m = 1.0;
    Built allowed(PlanesConfig{}, low, g);
    allowed.run(disparity, depth, g);
    ASSERT_TRUE(allowed.room.has_ceiling);
    EXPECT_NEAR(allowed.room.height_m, 1.4, 0.05);
}

TEST(RoomOfACuboid, ATableStandingAskewDoesNotTurnTheRoom) {
    // Matte walls, measured only along their skirting and below the ceiling, and a table 0.7 m x 0.5 m
    // turned 40 degrees, near, its sides textured (the frame's largest vertical planes), its top measured
    // along its edges: the room's structure and contact lines gather along the walls.
    RectifiedGeometry g = geometry();
    g.fx = g.fy = 200;
    const double walls[4] = {3.0, 2.0, 2.5, 2.0};
    const CuboidRoom scene(0.4, 8, 0, walls);
    cv::Mat disparity, depth, labels;
    scene.render(g, disparity, depth, labels);
    const double turn = 40 * kPi / 180;
    const cv::Vec3d axis[3] = {std::cos(turn) * scene.forward + std::sin(turn) * scene.right,
                               -std::sin(turn) * scene.forward + std::cos(turn) * scene.right, scene.up};
    const double half[3] = {0.35, 0.25, 0.375};
    const cv::Vec3d centre = 1.6 * scene.forward + 0.3 * scene.right + (0.375 - 0.4) * scene.up;
    for (int y = 0; y < g.image_size.height; ++y)
        for (int x = 0; x < g.image_size.width; ++x) {
            const cv::Vec3d ray((x - g.cx) / g.fx, (y - g.cy) / g.fy, 1);
            auto put = [&](double t) {
                measure(g, disparity, depth, y, x, t);
            };
            double t0 = 0, t1 = 1e9;  // the ray against the table's three slabs
            for (int k = 0; k < 3; ++k) {
                const double o = -centre.dot(axis[k]), dk = ray.dot(axis[k]);
                if (std::abs(dk) < 1e-12) {
                    if (std::abs(o) > half[k]) t0 = 1e9;
                    continue;
                }
                double a = (-half[k] - o) / dk, b = (half[k] - o) / dk;
                if (a > b) std::swap(a, b);
                t0 = std::max(t0, a), t1 = std::min(t1, b);
            }
            if (t0 < t1 && t0 > 0) {  // its sides textured, its top measured only along its edges
                const cv::Vec3d q = ray * t0 - centre;
                int on_sides = 0;
                for (int k = 0; k < 3; ++k) on_sides += std::abs(q.dot(axis[k])) > half[k] - 0.03;
                if (on_sides >= 2 || q.dot(axis[2]) < half[2] - 0.03) put(t0);
                else {
                    disparity.at<std::int16_t>(y, x) = 0;
                    depth.at<std::uint16_t>(y, x) = 0;
                }
                continue;
            }
            const double z = depth.at<std::uint16_t>(y, x) * 1e-3;
            const double above_floor = scene.up.dot(ray * z) + 0.4;
            const std::uint8_t label = labels.at<std::uint8_t>(y, x);
            if (label == kLabelCeiling || (label == kLabelWall && above_floor > 0.3 && above_floor < scene.height_m - 0.3)) {
                disparity.at<std::int16_t>(y, x) = 0;
                depth.at<std::uint16_t>(y, x) = 0;
            }
        }
    Built b(PlanesConfig{}, RoomConfig{}, g);
    b.run(disparity, depth, g);
    ASSERT_TRUE(b.room.has_floor);
    ASSERT_GE(b.room.wall_count, 1);
    for (int i = 0; i < b.room.wall_count; ++i) {
        double best = 180;
        for (int k = 2; k < 6; ++k) best = std::min(best, angle_deg(b.room.walls[i].plane.n, scene.surfaces[k].n));
        EXPECT_LT(best, 3) << "wall " << i << " n " << b.room.walls[i].plane.n;
    }
    expect_finite(b.room);
}

// A row's runs of one surface are what nearest() says pixel by pixel, in rooms turned and rolled every way.
TEST(RoomBoxRow, RunsOfOneSurfaceAreTheNearestSurfacePixelByPixel) {
    const RectifiedGeometry g = geometry();
    cv::RNG rng(3);
    int rows = 0;
    for (int trial = 0; trial < 40; ++trial) {
        RoomModel room;
        const double pitch = rng.uniform(-30.0, 30.0) * kPi / 180, roll = rng.uniform(-20.0, 20.0) * kPi / 180;
        const cv::Vec3d up(std::sin(roll), -std::cos(roll) * std::cos(pitch), std::cos(roll) * std::sin(pitch));
        room.has_floor = trial % 5 != 0;
        room.floor.plane = CameraPlane{up, rng.uniform(0.1, 1.5)};
        room.has_ceiling = trial % 3 != 0;
        room.ceiling.plane = CameraPlane{-up, rng.uniform(0.5, 2.5)};
        const cv::Vec3d side = cv::normalize(up.cross(cv::Vec3d(0, 0, 1)));
        const cv::Vec3d ahead = side.cross(up);
        const double yaw = rng.uniform(0.0, 2 * kPi);
        room.wall_count = trial % 4 + 1;
        for (int k = 0; k < room.wall_count; ++k) {
            const double a = yaw + k * kPi / 2;
            room.walls[k].plane = CameraPlane{-(std::cos(a) * ahead + std::sin(a) * side), rng.uniform(0.2, 6.0)};
        }
        for (int y = 0; y < g.image_size.height; y += 7, ++rows) {
            const BoxRow box(room, g, y);
            int start[33], surface[32];
            const int n = box.runs(g.image_size.width, 32, start, surface);
            ASSERT_GT(n, 0);
            ASSERT_EQ(start[0], 0);
            ASSERT_EQ(start[n], g.image_size.width);
            for (int r = 0; r < n; ++r)
                for (int x = start[r]; x < start[r + 1]; ++x) {
                    float inverse = 0;
                    ASSERT_EQ(surface[r], box.nearest(x, inverse)) << "trial " << trial << " row " << y << " x " << x;
                }
        }
    }
    EXPECT_GT(rows, 1000);
}

TEST(RoomBadInput, NoValidDepthGivesNoRoomAndUnknownLabels) {
    const RectifiedGeometry g = geometry();
    Built b(PlanesConfig{}, RoomConfig{}, g);
    const cv::Mat disparity = cv::Mat::zeros(g.image_size, CV_16SC1), depth = cv::Mat::zeros(g.image_size, CV_16UC1);
    b.run(disparity, depth, g);
    EXPECT_EQ(b.planes.plane_count(), 0);
    EXPECT_FALSE(b.room.found);
    EXPECT_EQ(b.room.wall_count, 0);
    EXPECT_EQ(cv::countNonZero(b.labels), 0);
    expect_finite(b.room);
}

TEST(RoomBadInput, OneWallFrom20CentimetresGivesThatWallOrNothingAndNoNaN) {
    const RectifiedGeometry g = geometry();
    const double walls[4] = {0.2, 5, 5, 5};
    CuboidRoom scene(0.3, 0, 0, walls);
    scene.height_m = 10;  // the whole view is the wall
    scene.surfaces[0].d = 5;
    scene.surfaces[1].d = 5;
    cv::Mat disparity, depth, labels;
    scene.render(g, disparity, depth, labels);
    Built b(PlanesConfig{}, RoomConfig{}, g);
    b.run(disparity, depth, g);
    ASSERT_GE(b.planes.plane_count(), 1);
    EXPECT_LT(angle_deg(b.planes.planes()[0].camera.n, cv::Vec3d(0, 0, -1)), 2);
    EXPECT_NEAR(b.planes.planes()[0].camera.d, 0.2, 0.005);
    EXPECT_FALSE(b.room.has_floor);
    expect_finite(b.room);
}

TEST(RoomBadInput, OnlyFloorGivesAFloorAndNoWalls) {
    const RectifiedGeometry g = geometry();
    const double walls[4] = {50, 50, 50, 50};
    CuboidRoom scene(0.5, -60, 0, walls);  // looking steeply down, as mounted
    cv::Mat disparity, depth, labels;
    scene.render(g, disparity, depth, labels);
    RoomConfig rc;
    rc.nominal_pitch_deg = -60;
    Built b(PlanesConfig{}, rc, g);
    b.run(disparity, depth, g);
    ASSERT_TRUE(b.room.has_floor);
    EXPECT_NEAR(b.room.camera_height_m, 0.5, 0.02);
    EXPECT_NEAR(b.room.pitch_deg, -60, 1.0);
    EXPECT_EQ(b.room.wall_count, 0);
    EXPECT_EQ(cv::countNonZero(b.labels != kLabelFloor), 0);
    expect_finite(b.room);
}

TEST(RoomBadInput, LookingStraightDownAtAFloorSeenAlongLinesGivesTheFloorAndNoNaN) {
    // Mounted looking straight down (nominal up along the optical axis), no plane: the search for up
    // tilts about the image's axes.
    const RectifiedGeometry g = geometry();
    const double walls[4] = {50, 50, 50, 50};
    const CuboidRoom scene(0.5, -90, 0, walls, 3);
    cv::Mat disparity, depth, labels;
    scene.render(g, disparity, depth, labels);
    for (int y = 0; y < g.image_size.height; ++y)
        for (int x = 0; x < g.image_size.width; ++x)
            if (x % 16 != 0 && y % 16 != 0) depth.at<std::uint16_t>(y, x) = 0;  // grout lines
    RoomConfig rc;
    rc.nominal_pitch_deg = -90;
    const RoomModel room = room_from_depth(rc, g, depth);
    expect_finite(room);
    ASSERT_TRUE(room.has_floor);
    EXPECT_LT(angle_deg(room.floor.plane.n, scene.up), 1.0);
    EXPECT_NEAR(room.camera_height_m, 0.5, 0.02);
}

TEST(RoomBadInput, SamplesAlongOneLineFixNoPlane) {
    const RectifiedGeometry g = geometry();
    cv::Mat disparity = cv::Mat::zeros(g.image_size, CV_16SC1), depth = cv::Mat::zeros(g.image_size, CV_16UC1);
    for (int x = 0; x < g.image_size.width; ++x) {  // one row, as a crease or a grout line gives
        disparity.at<std::int16_t>(120, x) = static_cast<std::int16_t>(16 * (10 + 0.01 * x));
        depth.at<std::uint16_t>(120, x) = static_cast<std::uint16_t>(1000 * g.fx * g.baseline_m / (10 + 0.01 * x));
    }
    Built b(PlanesConfig{}, RoomConfig{}, g);
    b.run(disparity, depth, g);
    EXPECT_EQ(b.planes.plane_count(), 0);
    expect_finite(b.room);
}

TEST(PlaneSegmentationMoments, FitAndResidualInClosedForm) {
    PlaneSegmentation::Moments m;
    for (int y = 0; y < 10; ++y)
        for (int x = 0; x < 10; ++x) m.add(x, y, 0.5 * x - 0.25 * y + 3);
    cv::Vec3d p;
    ASSERT_TRUE(m.fit(p));
    EXPECT_NEAR(p[0], 0.5, 1e-9);
    EXPECT_NEAR(p[1], -0.25, 1e-9);
    EXPECT_NEAR(p[2], 3, 1e-9);
    EXPECT_NEAR(m.rms(p), 0, 1e-6);
    EXPECT_NEAR(m.rms(cv::Vec3d(0.5, -0.25, 4)), 1.0, 1e-6);  // one pixel off everywhere
    PlaneSegmentation::Moments line;
    for (int x = 0; x < 10; ++x) line.add(x, 2 * x, 1);
    EXPECT_LT(line.least_spread_px(), 1e-6);
}

TEST(PlanesConfigKeys, ABadValueIsRefusedByName) {
    PlanesConfig pc;
    pc.cell_px = 2;
    Arena arena(1 << 20, "test");
    EXPECT_THROW(PlaneSegmentation(pc, geometry(), cv::Size(320, 240), arena), std::invalid_argument);
    RoomConfig rc;
    rc.span_ratio = 2;
    EXPECT_THROW(RoomBuilder(rc, cv::Size(320, 240), arena), std::invalid_argument);
}

}  // namespace
