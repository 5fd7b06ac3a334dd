// Rectification: our remap kernel against cv::remap, and row alignment of real and synthetic pairs.
#include "algo/rectifier.hpp"
#include "algo/remap.hpp"
#include "app/pipeline.hpp"
#include "hal/calibration.hpp"
#include "hal/replay_source.hpp"
#include "tests/support/synthetic_capture.hpp"
#include "tests/support/test_support.hpp"

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/features2d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>

using roomsense::algo::Arena;
using roomsense::algo::Rectifier;
using roomsense::algo::RectifierConfig;
using roomsense::testing::data_dir;

namespace {

struct Match {
    cv::Point2f left, right;
};

// ORB matches between two rectified grey images, cross-checked.
std::vector<Match> match_features(const cv::Mat& left, const cv::Mat& right) {
    auto orb = cv::ORB::create(3000);
    std::vector<cv::KeyPoint> kl, kr;
    cv::Mat dl, dr;
    orb->detectAndCompute(left, cv::noArray(), kl, dl);
    orb->detectAndCompute(right, cv::noArray(), kr, dr);
    cv::BFMatcher matcher(cv::NORM_HAMMING, true);
    std::vector<cv::DMatch> matches;
    if (!dl.empty() && !dr.empty()) matcher.match(dl, dr, matches);
    std::vector<Match> out;
    for (const auto& m : matches)
        if (m.distance < 40) out.push_back({kl[static_cast<std::size_t>(m.queryIdx)].pt, kr[static_cast<std::size_t>(m.trainIdx)].pt});
    return out;
}

double median(std::vector<double> v) {
    if (v.empty()) return 1e9;
    std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
    return v[v.size() / 2];
}

// Median |y_left - y_right| over matches with a plausible (positive, bounded) disparity.
double median_row_error(const std::vector<Match>& matches, std::size_t& used) {
    std::vector<double> dy;
    for (const auto& m : matches) {
        const double d = m.left.x - m.right.x;
        if (d > 0 && d < 200 && std::abs(m.left.y - m.right.y) < 8) dy.push_back(std::abs(m.left.y - m.right.y));
    }
    used = dy.size();
    return median(dy);
}

struct RectifiedPair {
    cv::Mat left, right;
    roomsense::algo::RectifiedGeometry geometry;
};

RectifiedPair rectify(const roomsense::hal::StereoCalibration& calib, const cv::Mat& left, const cv::Mat& right,
                      bool use_file_rectification = true) {
    Arena arena(64 << 20, "test");
    RectifierConfig cfg;
    cfg.use_calibration_rectification = use_file_rectification;
    Rectifier rect(cfg, roomsense::app::to_rig(calib), arena);
    RectifiedPair out;
    cv::Mat l(left.size(), left.type()), r(right.size(), right.type());
    rect.rectify_left(left, l);
    rect.rectify_right(right, r);
    out.left = l.clone();
    out.right = r.clone();
    out.geometry = rect.geometry();
    return out;
}

}  // namespace

TEST(Remap, MatchesOpenCVWithinOneLevel) {
    roomsense::testing::SyntheticRig rig;
    rig.distorted = true;
    cv::Mat map_xy, map_frac, R1, R2, P1, P2, Q;
    cv::stereoRectify(rig.K(), rig.dist_left(), rig.K(), rig.dist_right(), rig.size, rig.R(), rig.T(), R1, R2, P1, P2, Q,
                      cv::CALIB_ZERO_DISPARITY, 0.5);
    cv::initUndistortRectifyMap(rig.K(), rig.dist_left(), R1, P1, rig.size, CV_16SC2, map_xy, map_frac);
    for (int type : {CV_8UC1, CV_8UC3}) {
        cv::Mat src(rig.size, type);
        cv::RNG(7).fill(src, cv::RNG::UNIFORM, 0, 256);
        cv::Mat ours(rig.size, type), reference;
        roomsense::algo::remap_bilinear_fixed(src, ours, map_xy, map_frac);
        cv::remap(src, reference, map_xy, map_frac, cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar::all(0));
        EXPECT_LE(cv::norm(ours, reference, cv::NORM_INF), 1.0) << "type " << type;
    }
}

TEST(Rectifier, RectifiedInputIsPassedThrough) {
    REQUIRE_SHARED_DATA();
    const auto calib = roomsense::hal::read_calibration({(data_dir() / "dev/d000/calib.yaml").string()}, {});
    const cv::Mat left = cv::imread((data_dir() / "dev/d000/left.png").string());
    const cv::Mat right = cv::imread((data_dir() / "dev/d000/right.png").string());
    const RectifiedPair pair = rectify(calib, left, right);
    EXPECT_TRUE(pair.geometry.identity);
    EXPECT_EQ(cv::norm(pair.left, left, cv::NORM_INF), 0.0);
    EXPECT_NEAR(pair.geometry.baseline_m, 0.05, 1e-12);
    EXPECT_NEAR(pair.geometry.fx, 387.516, 1e-9);
}

TEST(Rectifier, SyntheticDistortedRigRowsAlignAndDepthIsRight) {
    roomsense::testing::SyntheticRig rig;
    rig.distorted = true;
    rig.colour = false;
    cv::Mat left, right;
    roomsense::testing::render_view(rig, false, 0, left, nullptr);
    roomsense::testing::render_view(rig, true, 0, right, nullptr);
    roomsense::hal::StereoCalibration calib;
    calib.image_size = rig.size;
    calib.M1 = calib.M2 = rig.K();
    calib.D1 = rig.dist_left();
    calib.D2 = rig.dist_right();
    calib.R = rig.R();
    calib.T = rig.T();
    const RectifiedPair pair = rectify(calib, left, right);
    const auto matches = match_features(pair.left, pair.right);
    std::size_t used = 0;
    const double dy = median_row_error(matches, used);
    ASSERT_GT(used, 100u);
    EXPECT_LT(dy, 0.35) << "median row error after rectification (px)";

    // Without rectification the rows do not align: the test can tell.
    std::size_t raw_used = 0;
    EXPECT_GT(median_row_error(match_features(left, right), raw_used), 0.6);

    // Depth from rectified disparity vs the true wall. ORB keypoints are only good to about a pixel,
    // so each match is refined to sub-pixel by phase correlation of the patches around it.
    const auto plane = roomsense::testing::synthetic_plane(0);
    const auto& g = pair.geometry;
    cv::Mat left_f, right_f;
    pair.left.convertTo(left_f, CV_32F);
    pair.right.convertTo(right_f, CV_32F);
    const cv::Size patch(32, 32);
    const cv::Rect inner(20, 20, rig.size.width - 40, rig.size.height - 40);
    std::vector<double> abs_px, signed_rel;
    for (const auto& m : matches) {
        if (!inner.contains(m.left) || !inner.contains(m.right)) continue;
        cv::Mat pl, pr;
        cv::getRectSubPix(left_f, patch, m.left, pl);
        cv::getRectSubPix(right_f, patch, m.right, pr);
        const cv::Point2d shift = cv::phaseCorrelate(pl, pr);
        const double d = (m.left.x - m.right.x) - shift.x;
        if (d <= 1 || std::abs(m.left.y - m.right.y - shift.y) > 1) continue;
        // Ray of the rectified left pixel, back in the raw left frame, meets the wall.
        const cv::Vec3d ray_rect((m.left.x - g.cx) / g.fx, (m.left.y - g.cy) / g.fy, 1.0);
        const cv::Vec3d ray = g.R1.t() * ray_rect;
        const double t = -plane.d / plane.n.dot(ray);
        const double z_true = (g.R1 * (t * ray))[2];
        const double d_true = g.fx * g.baseline_m / z_true;
        abs_px.push_back(std::abs(d - d_true));
        signed_rel.push_back((d - d_true) / d_true);
    }
    ASSERT_GT(abs_px.size(), 100u);
    // Disparities here are 7-12 px: a focal or baseline error of 1 % would bias them by ~0.1 px.
    EXPECT_LT(median(abs_px), 0.2) << "median disparity error (px)";
    EXPECT_LT(std::abs(median(signed_rel)), 0.005) << "median signed relative disparity error";
}

TEST(Rectifier, EuRoCRowsAlignWithOurAndOrbSlamRectification) {
    REQUIRE_SHARED_DATA();
    const auto euroc = data_dir() / "euroc_v1_01_easy";
    roomsense::hal::ReplayOptions opt;
    opt.capture_path = euroc.string();
    roomsense::hal::ReplaySource source(opt);
    roomsense::hal::StereoFrame frame;
    ASSERT_EQ(source.next(frame), roomsense::hal::NextResult::Frame);
    ASSERT_TRUE(frame.valid);

    const RectifiedPair ours = rectify(source.calibration(), frame.left, frame.right);
    std::size_t used = 0;
    const double dy_ours = median_row_error(match_features(ours.left, ours.right), used);
    EXPECT_GT(used, 100u);
    EXPECT_LT(dy_ours, 0.5) << "median row error with the sensor.yaml rectification (px)";

    const auto orb_calib = roomsense::hal::read_calibration({(data_dir() / "calib/orbslam2/EuRoC.yaml").string()}, {});
    const RectifiedPair orb = rectify(orb_calib, frame.left, frame.right);
    const double dy_orb = median_row_error(match_features(orb.left, orb.right), used);
    EXPECT_LT(dy_orb, 0.5) << "median row error with ORB-SLAM2's rectification (px)";

    std::size_t raw_used = 0;
    const double dy_raw = median_row_error(match_features(frame.left, frame.right), raw_used);
    EXPECT_GT(dy_raw, dy_ours) << "rectification must improve on the raw pair";
}
