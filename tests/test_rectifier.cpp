// Rectification: our remap kernel against cv::remap, and row alignment of real and synthetic pairs.
#include "algo/depth/rectifier.hpp"
#include "algo/depth/remap.hpp"
#include "app/pipeline.hpp"
#include "hal/calibration/calibration.hpp"
#include "hal/source/replay/replay_source.hpp"
#include "tests/support/synthetic_capture.hpp"
#include "tests/support/test_support.hpp"

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/features2d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cstdio>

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
        if (m.distance < 40)
            out.push_back({kl[static_cast<std::size_t>(m.queryIdx)].pt, kr[static_cast<std::size_t>(m.trainIdx)].pt});
    return out;
}

double median(std::vector<double> v) {
    if (v.empty()) return 1e9;
    std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
    return v[v.size() / 2];
}

// Sub-pixel offsets of matches: ORB keypoints are only good to about a pixel, so each match is
// refined by phase correlation of the 32x32 patches around it. Returns (disparity, dy) pairs.
struct Offset {
    cv::Point2f left;
    double disparity, dy;
};

std::vector<Offset> refine(const std::vector<Match>& matches, const cv::Mat& left, const cv::Mat& right) {
    cv::Mat lf, rf;
    left.convertTo(lf, CV_32F);
    right.convertTo(rf, CV_32F);
    const cv::Rect inner(20, 20, left.cols - 40, left.rows - 40);
    std::vector<Offset> out;
    for (const auto& m : matches) {
        if (!inner.contains(m.left) || !inner.contains(m.right)) continue;
        cv::Mat pl, pr;
        cv::getRectSubPix(lf, {32, 32}, m.left, pl);
        cv::getRectSubPix(rf, {32, 32}, m.right, pr);
        const cv::Point2d shift = cv::phaseCorrelate(pl, pr);
        const double d = (m.left.x - m.right.x) - shift.x, dy = (m.left.y - m.right.y) - shift.y;
        if (d > 0 && d < 200 && std::abs(dy) < 8) out.push_back({m.left, d, dy});
    }
    return out;
}

// Median |y_left - y_right| (sub-pixel) over matches with a plausible disparity.
double median_row_error(const std::vector<Offset>& offsets) {
    std::vector<double> dy;
    for (const auto& o : offsets) dy.push_back(std::abs(o.dy));
    return median(dy);
}

struct RectifiedPair {
    cv::Mat left, right;
    roomsense::algo::RectifiedGeometry geometry;
};

RectifiedPair rectify(const roomsense::hal::StereoCalibration& calib, const cv::Mat& left, const cv::Mat& right,
                      bool use_file_rectification = true, cv::Size output = {}) {
    Arena arena(64 << 20, "test");
    RectifierConfig cfg;
    cfg.use_calibration_rectification = use_file_rectification;
    cfg.output_width = output.width;
    cfg.output_height = output.height;
    Rectifier rect(cfg, roomsense::app::to_rig(calib), arena);
    RectifiedPair out;
    const cv::Size size = output.area() > 0 ? output : left.size();
    cv::Mat l(size, left.type()), r(size, right.type());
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
    cv::stereoRectify(rig.K(), rig.dist_left(), rig.K(), rig.dist_right(), rig.size, rig.R(), rig.T(), R1, R2, P1, P2,
                      Q, cv::CALIB_ZERO_DISPARITY, 0.5);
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

TEST(Rectifier, AProcessingSizeOfItsOwnScalesTheProjectionAndSamplesTheImage) {
    REQUIRE_SHARED_DATA();
    // A 640x480 rectified pair processed at 320x240: the focal length halves, pixel centres stay where
    // they were, and each output pixel is the mean of the 2x2 input pixels under it.
    const auto calib = roomsense::hal::read_calibration({(data_dir() / "dev/d000/calib.yaml").string()}, {});
    const cv::Mat left = cv::imread((data_dir() / "dev/d000/left.png").string());
    const cv::Mat right = cv::imread((data_dir() / "dev/d000/right.png").string());
    const RectifiedPair full = rectify(calib, left, right);
    const RectifiedPair half = rectify(calib, left, right, true, {320, 240});
    EXPECT_FALSE(half.geometry.identity);
    EXPECT_EQ(half.geometry.image_size, cv::Size(320, 240));
    EXPECT_NEAR(half.geometry.fx, full.geometry.fx / 2, 1e-9);
    EXPECT_NEAR(half.geometry.cx, (full.geometry.cx + 0.5) / 2 - 0.5, 1e-9);
    EXPECT_NEAR(half.geometry.cy, (full.geometry.cy + 0.5) / 2 - 0.5, 1e-9);
    EXPECT_NEAR(half.geometry.baseline_m, full.geometry.baseline_m, 1e-12);
    // Depth for a disparity scales with it: the same point, half the disparity, the same depth.
    EXPECT_NEAR(half.geometry.depth_m(10.0), full.geometry.depth_m(20.0), 1e-9);
    cv::Mat box;
    cv::resize(left, box, {320, 240}, 0, 0, cv::INTER_AREA);
    cv::Mat diff;
    cv::absdiff(half.left, box, diff);
    EXPECT_LT(cv::mean(diff.reshape(1))[0], 0.6) << "mean |rectified - 2x2 mean| (grey levels)";
    // One side only is refused.
    Arena arena(1 << 20, "test");
    RectifierConfig cfg;
    cfg.output_width = 320;
    EXPECT_THROW(Rectifier(cfg, roomsense::app::to_rig(calib), arena), std::invalid_argument);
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
    const auto offsets = refine(match_features(pair.left, pair.right), pair.left, pair.right);
    ASSERT_GT(offsets.size(), 100u);
    const double dy = median_row_error(offsets);
    EXPECT_LT(dy, 0.1) << "median row error after rectification (px)";

    // Without rectification the rows do not align: the test can tell.
    const double dy_raw = median_row_error(refine(match_features(left, right), left, right));
    EXPECT_GT(dy_raw, 0.6);

    // Disparity vs the true wall: the rectified left pixel's ray, back in the raw left frame, meets it.
    const auto plane = roomsense::testing::synthetic_plane(0);
    const auto& g = pair.geometry;
    std::vector<double> abs_px, signed_rel;
    for (const auto& o : offsets) {
        const cv::Vec3d ray_rect((o.left.x - g.cx) / g.fx, (o.left.y - g.cy) / g.fy, 1.0);
        const cv::Vec3d ray = g.R1.t() * ray_rect;
        const double t = -plane.d / plane.n.dot(ray);
        const double z_true = (g.R1 * (t * ray))[2];
        const double d_true = g.fx * g.baseline_m / z_true;
        abs_px.push_back(std::abs(o.disparity - d_true));
        signed_rel.push_back((o.disparity - d_true) / d_true);
    }
    // Disparities here are 7-12 px: a focal or baseline error of 1 % would bias them by ~0.1 px.
    EXPECT_LT(median(abs_px), 0.2) << "median disparity error (px)";
    EXPECT_LT(std::abs(median(signed_rel)), 0.005) << "median signed relative disparity error";
    std::printf(
        "[ measured ] synthetic distorted rig: median |dy| %.3f px (raw %.3f), median |d - d_true| %.3f px, "
        "bias %.4f\n",
        dy, dy_raw, median(abs_px), median(signed_rel));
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
    const auto ours_offsets = refine(match_features(ours.left, ours.right), ours.left, ours.right);
    EXPECT_GT(ours_offsets.size(), 100u);
    const double dy_ours = median_row_error(ours_offsets);
    EXPECT_LT(dy_ours, 0.25) << "median row error with the sensor.yaml rectification (px)";

    const auto orb_calib = roomsense::hal::read_calibration({(data_dir() / "calib/orbslam2/EuRoC.yaml").string()}, {});
    const RectifiedPair orb = rectify(orb_calib, frame.left, frame.right);
    const double dy_orb = median_row_error(refine(match_features(orb.left, orb.right), orb.left, orb.right));
    EXPECT_LT(dy_orb, 0.25) << "median row error with ORB-SLAM2's rectification (px)";

    const double dy_raw = median_row_error(refine(match_features(frame.left, frame.right), frame.left, frame.right));
    EXPECT_GT(dy_raw, 2 * dy_ours) << "rectification must improve on the raw pair";
    std::printf(
        "[ measured ] EuRoC frame 0 median |dy|: raw %.3f px, sensor.yaml rectification %.3f px (%zu matches), "
        "ORB-SLAM2 rectification %.3f px\n",
        dy_raw, dy_ours, ours_offsets.size(), dy_orb);
}
