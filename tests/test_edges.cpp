// DepthEdges on synthetic disparity maps of planes (a plane's disparity is affine in the image; the
// visible surface of two planes is the nearer one, i.e. the larger disparity): a room corner
// (concave), a box edge facing the camera (convex), a box before a wall (occluding), a plane, an
// empty map and a noisy plane.
#include "algo/core/arena.hpp"
#include "algo/geometry/depth_edges.hpp"

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include <algorithm>
#include <cmath>
#include <functional>

using namespace roomsense::algo;

namespace {

constexpr double kFx = 400, kBaseline = 0.06;
constexpr int kW = 320, kH = 240;
constexpr double kCx = 160, kCy = 120;

// The disparity (px) of a plane n.X + d = 0 in the camera frame at pixel (u, v): fx B / Z.
double plane_px(cv::Vec3d n, double d, double u, double v) {
    const double inv_z = -(n[0] * (u - kCx) / kFx + n[1] * (v - kCy) / kFx + n[2]) / d;
    return kFx * kBaseline * inv_z;
}

cv::Mat make_map(const std::function<double(int, int)>& f) {
    cv::Mat m(kH, kW, CV_32FC1);
    for (int y = 0; y < kH; ++y)
        for (int x = 0; x < kW; ++x) m.at<float>(y, x) = static_cast<float>(f(x, y));
    return m;
}

struct Result {
    cv::Mat labels, regions;
    EdgeStats stats;
};

Result run(const cv::Mat& disparity, const EdgesConfig& cfg = {}) {
    Arena arena(std::size_t{32} << 20, "test");
    DepthEdges edges(cfg, disparity.size(), arena);
    Result r{cv::Mat(disparity.size(), CV_8UC1), cv::Mat(disparity.size(), CV_16UC1), {}};
    r.stats = edges.run(disparity, r.labels, r.regions);
    return r;
}

int count_class(const cv::Mat& labels, EdgeClass c) { return cv::countNonZero(labels == c); }

// Of the pixels of class c, the share within `tol` columns of `column` (rows `y0..y1` only).
double share_near_column(const cv::Mat& labels, EdgeClass c, int column, int tol, int y0 = 0, int y1 = kH) {
    int near = 0, all = 0;
    for (int y = y0; y < y1; ++y)
        for (int x = 0; x < kW; ++x)
            if (labels.at<std::uint8_t>(y, x) == c) {
                ++all;
                near += std::abs(x - column) <= tol;
            }
    return all ? static_cast<double>(near) / all : 0.0;
}

// Rows (of the middle half) with a pixel of class c within `tol` of `column`.
double rows_found(const cv::Mat& labels, EdgeClass c, int column, int tol) {
    int found = 0;
    for (int y = kH / 4; y < 3 * kH / 4; ++y) {
        bool any = false;
        for (int x = column - tol; x <= column + tol; ++x) any |= labels.at<std::uint8_t>(y, x) == c;
        found += any;
    }
    return static_cast<double>(found) / (kH / 2);
}

}  // namespace

TEST(DepthEdges, RoomCornerIsAConcaveCreaseAtItsColumn) {
    // Two walls meeting at the vertical line X = 0.3 m, Z = 3 m, each at 45 degrees to the view:
    // left wall x - z + 2.7 = 0 (normal towards the camera), right wall -x - z + 3.3 = 0.
    const cv::Vec3d left(std::sqrt(0.5), 0, -std::sqrt(0.5)), right(-std::sqrt(0.5), 0, -std::sqrt(0.5));
    const double d_left = 2.7 * std::sqrt(0.5), d_right = 3.3 * std::sqrt(0.5);
    const cv::Mat disparity = make_map([&](int x, int y) {
        return std::max(plane_px(left, d_left, x, y), plane_px(right, d_right, x, y));  // the nearer one
    });
    const int corner_column = static_cast<int>(std::lround(kCx + kFx * 0.3 / 3.0));  // 200
    const Result r = run(disparity);
    EXPECT_GT(rows_found(r.labels, kEdgeConcave, corner_column, 2), 0.9);
    EXPECT_GT(share_near_column(r.labels, kEdgeConcave, corner_column, 2), 0.95);
    EXPECT_EQ(count_class(r.labels, kEdgeConvex), 0);
    EXPECT_EQ(count_class(r.labels, kEdgeOccludingFront) + count_class(r.labels, kEdgeOccludingBack), 0);
    EXPECT_GE(r.stats.chains, 1);
    // The crease spans the image but for the half box of the large scale at the top and bottom (there
    // the two walls' regions join).
    for (int y = 5; y < kH - 5; ++y) {
        bool found = false;
        for (int x = corner_column - 2; x <= corner_column + 2; ++x) found |= r.labels.at<std::uint8_t>(y, x) == kEdgeConcave;
        EXPECT_TRUE(found) << "row " << y;
    }
    EXPECT_EQ(r.stats.pixels[kEdgeConcave], count_class(r.labels, kEdgeConcave));
}

TEST(DepthEdges, BoxEdgeFacingTheCameraIsConvex) {
    // A box's vertical edge at X = -0.2 m, Z = 1.5 m, its two faces going away from us: the visible
    // surface is the farther-back-leaning of the two where each is in front (the min disparity).
    const cv::Vec3d left(-std::sqrt(0.5), 0, -std::sqrt(0.5)), right(std::sqrt(0.5), 0, -std::sqrt(0.5));
    const double d_left = (1.5 - 0.2) * std::sqrt(0.5), d_right = (1.5 + 0.2) * std::sqrt(0.5);
    const cv::Mat disparity = make_map(
        [&](int x, int y) { return std::min(plane_px(left, d_left, x, y), plane_px(right, d_right, x, y)); });
    const int edge_column = static_cast<int>(std::lround(kCx - kFx * 0.2 / 1.5));  // 107
    const Result r = run(disparity);
    EXPECT_GT(rows_found(r.labels, kEdgeConvex, edge_column, 2), 0.9);
    EXPECT_GT(share_near_column(r.labels, kEdgeConvex, edge_column, 2), 0.95);
    EXPECT_EQ(count_class(r.labels, kEdgeConcave), 0);
}

TEST(DepthEdges, BoxBeforeAWallIsOccludingWithItsFrontOnTheBox) {
    // A wall at 3 m, a box face at 1.5 m over columns 100..199 and rows 60..179.
    const cv::Mat disparity = make_map([&](int x, int y) {
        const bool box = x >= 100 && x < 200 && y >= 60 && y < 180;
        return box ? kFx * kBaseline / 1.5 : kFx * kBaseline / 3.0;
    });
    const Result r = run(disparity);
    for (int y = 70; y < 170; ++y) {
        ASSERT_EQ(r.labels.at<std::uint8_t>(y, 100), kEdgeOccludingFront) << "row " << y;
        ASSERT_EQ(r.labels.at<std::uint8_t>(y, 99), kEdgeOccludingBack) << "row " << y;
        ASSERT_EQ(r.labels.at<std::uint8_t>(y, 199), kEdgeOccludingFront) << "row " << y;
        ASSERT_EQ(r.labels.at<std::uint8_t>(y, 200), kEdgeOccludingBack) << "row " << y;
    }
    for (int x = 110; x < 190; ++x) {
        ASSERT_EQ(r.labels.at<std::uint8_t>(60, x), kEdgeOccludingFront) << "column " << x;
        ASSERT_EQ(r.labels.at<std::uint8_t>(59, x), kEdgeOccludingBack) << "column " << x;
    }
    // No creases beside the steps, and the box and the wall are two regions.
    EXPECT_EQ(count_class(r.labels, kEdgeConvex) + count_class(r.labels, kEdgeConcave), 0);
    EXPECT_EQ(r.stats.regions, 2);
    EXPECT_EQ(r.regions.at<std::uint16_t>(120, 150) != r.regions.at<std::uint16_t>(20, 20), true);
    EXPECT_GT(r.regions.at<std::uint16_t>(120, 150), 0);
    EXPECT_GT(r.regions.at<std::uint16_t>(20, 20), 0);
}

TEST(DepthEdges, AStepUnderTheDepthRatioIsNoOccludingEdge) {
    // 3.0 m against 3.06 m: 2 % farther, under the default 5 %.
    const cv::Mat disparity = make_map([&](int x, int) { return kFx * kBaseline / (x < 160 ? 3.0 : 3.06); });
    const Result r = run(disparity);
    EXPECT_EQ(count_class(r.labels, kEdgeOccludingFront), 0);
}

TEST(DepthEdges, APlaneHasNoEdges) {
    // A floor-like slanted plane: 1/Z varies along both axes.
    const cv::Vec3d n = cv::normalize(cv::Vec3d(0.2, -0.8, -0.5));
    const cv::Mat disparity = make_map([&](int x, int y) { return plane_px(n, 2.0, x, y); });
    ASSERT_GT(disparity.at<float>(0, 0), 0);
    ASSERT_GT(disparity.at<float>(kH - 1, kW - 1), 0);
    const Result r = run(disparity);
    EXPECT_EQ(r.stats.pixels[kEdgeNone], kW * kH);
    EXPECT_EQ(r.stats.chains, 0);
    EXPECT_EQ(r.stats.regions, 1);
    EXPECT_EQ(cv::countNonZero(r.regions == 1), kW * kH);
}

TEST(DepthEdges, AnEmptyMapHasNoEdgesAndNoRegions) {
    const cv::Mat disparity(kH, kW, CV_32FC1, cv::Scalar(0));
    const Result r = run(disparity);
    EXPECT_EQ(cv::countNonZero(r.labels), 0);
    EXPECT_EQ(cv::countNonZero(r.regions), 0);
    EXPECT_EQ(r.stats.chains, 0);
    EXPECT_EQ(r.stats.regions, 0);
}

TEST(DepthEdges, NoiseOnAPlaneGivesNearlyNoEdges) {
    const cv::Mat plane = make_map([&](int x, int y) { return 8.0 + 0.01 * x + 0.02 * y; });
    cv::Mat noise(plane.size(), CV_32FC1);
    cv::RNG rng(7);
    rng.fill(noise, cv::RNG::NORMAL, 0.0, 0.1);
    const Result r = run(plane + noise);
    EXPECT_LT(kW * kH - r.stats.pixels[kEdgeNone], kW * kH / 200);  // under 0.5 % of the image
    EXPECT_EQ(r.stats.regions, 1);
}

TEST(DepthEdges, RegionCapacityOverflowsWithoutACrash) {
    // A checkerboard of 20 px boxes at two depths: 16 x 12 regions, capacity 10.
    const cv::Mat disparity =
        make_map([&](int x, int y) { return ((x / 20 + y / 20) % 2) ? kFx * kBaseline / 1.5 : kFx * kBaseline / 3.0; });
    EdgesConfig cfg;
    cfg.max_regions = 10;
    cfg.min_region_px = 50;
    const Result r = run(disparity, cfg);
    EXPECT_EQ(r.stats.regions, 10);
    EXPECT_GT(r.stats.region_overflow, 100);
    double top = 0;
    cv::minMaxLoc(r.regions, nullptr, &top);
    EXPECT_EQ(top, 10);
}

TEST(DepthEdges, RefusesABadConfig) {
    Arena arena(std::size_t{1} << 20, "test");
    EdgesConfig cfg;
    cfg.min_chain_px = 0;
    EXPECT_THROW(DepthEdges(cfg, cv::Size(kW, kH), arena), std::invalid_argument);
}
