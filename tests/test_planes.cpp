// Robust plane fits on inverse depth (algo/geometry/plane_fit.hpp): the mapping to camera planes and
// back, a floor found through a quarter of outliers, and degenerate samples refused.
#include "algo/geometry/plane_fit.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

using roomsense::algo::CameraPlane;
using roomsense::algo::InverseDepthPlaneFit;
using roomsense::algo::PlaneFitConfig;
using roomsense::algo::RectifiedGeometry;

namespace {

RectifiedGeometry camera() {
    RectifiedGeometry g;
    g.image_size = {320, 240};
    g.fx = g.fy = 210;
    g.cx = 159.5;
    g.cy = 119.5;
    g.baseline_m = 0.06;
    return g;
}

double angle_deg(const cv::Vec3d& a, const cv::Vec3d& b) {
    return std::acos(std::clamp(a.dot(b) / (cv::norm(a) * cv::norm(b)), -1.0, 1.0)) * 180.0 / CV_PI;
}

// Samples of a camera plane over a pixel grid where its depth is in (0.2, 10) m; a share replaced by
// depths drawn at random (clutter, bad matches).
void sample(const CameraPlane& plane, double outlier_share, std::vector<float>& u, std::vector<float>& v,
            std::vector<float>& inv_z) {
    const RectifiedGeometry g = camera();
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> unit(0, 1), far(0.3, 6.0);
    for (int y = 0; y < g.image_size.height; y += 4)
        for (int x = 0; x < g.image_size.width; x += 4) {
            const cv::Vec3d ray((x - g.cx) / g.fx, (y - g.cy) / g.fy, 1.0);
            const double denom = plane.n.dot(ray);
            if (std::abs(denom) < 1e-9) continue;
            const double z = -plane.d / denom;
            if (!(z > 0.2 && z < 10)) continue;
            u.push_back(static_cast<float>(x));
            v.push_back(static_cast<float>(y));
            inv_z.push_back(static_cast<float>(unit(rng) < outlier_share ? 1.0 / far(rng) : 1.0 / z));
        }
}

}  // namespace

TEST(PlaneFit, CameraPlanesMapToInverseDepthAndBack) {
    const RectifiedGeometry g = camera();
    const CameraPlane wall{cv::normalize(cv::Vec3d(0.3, 0.05, -1.0)), 2.5};
    const auto abc = roomsense::algo::to_inverse_depth_plane(wall, g);
    ASSERT_TRUE(abc.ok);
    // A pixel on the plane: its depth from (a, b, c) equals the ray's intersection.
    const cv::Vec3d ray((100 - g.cx) / g.fx, (80 - g.cy) / g.fy, 1.0);
    EXPECT_NEAR(1.0 / (abc.a * 100 + abc.b * 80 + abc.c), -wall.d / wall.n.dot(ray), 1e-9);
    const CameraPlane back = roomsense::algo::to_camera_plane(abc, g);
    EXPECT_LT(angle_deg(back.n, wall.n), 1e-6);
    EXPECT_NEAR(back.d, 2.5, 1e-9);
    EXPECT_GT(back.d, 0) << "n points towards the camera";
}

TEST(PlaneFit, TheFloorThroughAQuarterOfOutliers) {
    const CameraPlane floor{cv::Vec3d(0, -1, 0), 0.12};  // 12 cm below a low robot's camera, y down
    std::vector<float> u, v, inv_z;
    sample(floor, 0.25, u, v, inv_z);
    ASSERT_GT(u.size(), 500u);
    std::vector<float> scratch(2 * u.size());
    const int n = static_cast<int>(u.size());
    const auto robust = InverseDepthPlaneFit(PlaneFitConfig{}).fit(u.data(), v.data(), inv_z.data(), n, scratch.data());
    PlaneFitConfig plain;
    plain.iterations = 0;  // least squares alone
    const auto lsq = InverseDepthPlaneFit(plain).fit(u.data(), v.data(), inv_z.data(), n, scratch.data());
    ASSERT_TRUE(robust.ok);
    ASSERT_TRUE(lsq.ok);
    const CameraPlane r = roomsense::algo::to_camera_plane(robust, camera());
    const CameraPlane l = roomsense::algo::to_camera_plane(lsq, camera());
    EXPECT_LT(angle_deg(r.n, floor.n), 1.0);
    EXPECT_NEAR(r.d, floor.d, 0.01 * floor.d + 0.002);
    EXPECT_LT(angle_deg(r.n, floor.n), angle_deg(l.n, floor.n)) << "the re-weighting must beat least squares";
    EXPECT_GE(robust.inliers, static_cast<int>(0.7 * n));
}

TEST(PlaneFit, DegenerateOrTooFewSamplesGiveNoPlane) {
    std::vector<float> u, v, z;
    for (int i = 0; i < 100; ++i) {  // one image row: a line, not a plane
        u.push_back(static_cast<float>(i));
        v.push_back(50.0f);
        z.push_back(0.5f + 0.001f * static_cast<float>(i));
    }
    std::vector<float> scratch(2 * u.size());
    const InverseDepthPlaneFit fit{PlaneFitConfig{}};
    const auto line = fit.fit(u.data(), v.data(), z.data(), 100, scratch.data());
    EXPECT_FALSE(line.ok);
    EXPECT_TRUE(std::isfinite(line.a) && std::isfinite(line.b) && std::isfinite(line.c));
    EXPECT_FALSE(fit.fit(u.data(), v.data(), z.data(), 10, scratch.data()).ok) << "fewer than min_samples";
    std::fill(u.begin(), u.end(), 7.0f);  // every sample at one pixel
    EXPECT_FALSE(fit.fit(u.data(), v.data(), z.data(), 100, scratch.data()).ok);
}
