#include "algo/depth/rectifier.hpp"

#include "algo/depth/remap.hpp"

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>

namespace roomsense::algo {
namespace {

bool is_identity_rectification(const StereoRig& rig, const cv::Matx33d& R1, const cv::Matx33d& R2,
                               const cv::Matx34d& P1, const cv::Matx34d& P2) {
    auto zero_dist = [](const cv::Mat& d) { return d.empty() || cv::norm(d, cv::NORM_INF) == 0.0; };
    auto same3 = [](const cv::Matx33d& a, const cv::Matx33d& b) { return cv::norm(a - b, cv::NORM_INF) < 1e-9; };
    const cv::Matx33d P1k(P1(0, 0), P1(0, 1), P1(0, 2), P1(1, 0), P1(1, 1), P1(1, 2), P1(2, 0), P1(2, 1), P1(2, 2));
    const cv::Matx33d P2k(P2(0, 0), P2(0, 1), P2(0, 2), P2(1, 0), P2(1, 1), P2(1, 2), P2(2, 0), P2(2, 1), P2(2, 2));
    return zero_dist(rig.dist_left) && zero_dist(rig.dist_right) && same3(R1, cv::Matx33d::eye()) &&
           same3(R2, cv::Matx33d::eye()) && same3(P1k, rig.K_left) && same3(P2k, rig.K_right);
}

}  // namespace

Rectifier::Rectifier(const RectifierConfig& cfg, const StereoRig& rig, Arena& arena) {
    check_keys(cfg, "rectify");
    cv::Matx33d R1, R2;
    cv::Matx34d P1, P2;
    cv::Matx44d Q;
    if (rig.has_rectification && cfg.use_calibration_rectification) {
        R1 = rig.R1;
        R2 = rig.R2;
        P1 = rig.P1;
        P2 = rig.P2;
    } else {
        cv::Mat r1, r2, p1, p2, q;
        cv::stereoRectify(rig.K_left, rig.dist_left, rig.K_right, rig.dist_right, rig.image_size, rig.R, rig.T, r1, r2,
                          p1, p2, q, cv::CALIB_ZERO_DISPARITY, cfg.alpha, rig.image_size);
        R1 = cv::Matx33d(r1);
        R2 = cv::Matx33d(r2);
        P1 = cv::Matx34d(p1);
        P2 = cv::Matx34d(p2);
    }
    // A processing size of its own: the projections scaled to it (pixel centres kept: x' = (x + 0.5) s - 0.5).
    const cv::Size out = cfg.output_width == 0 && cfg.output_height == 0 ? rig.image_size
                                                                           : cv::Size(cfg.output_width, cfg.output_height);
    if (out.width <= 0 || out.height <= 0)
        throw std::invalid_argument("rectify.output_width and rectify.output_height: set both, or neither");
    const bool resized = out != rig.image_size;
    if (resized) {
        const double sx = static_cast<double>(out.width) / rig.image_size.width;
        const double sy = static_cast<double>(out.height) / rig.image_size.height;
        for (cv::Matx34d* P : {&P1, &P2}) {
            for (int c = 0; c < 4; ++c) {
                (*P)(0, c) *= sx;
                (*P)(1, c) *= sy;
            }
            (*P)(0, 2) += 0.5 * sx - 0.5;
            (*P)(1, 2) += 0.5 * sy - 0.5;
        }
    }
    // Q from P1/P2 (horizontal rig): the form cv::stereoRectify writes, see its documentation.
    const double tx = P2(0, 3) / P2(0, 0);  // -baseline for a left-right rig
    Q = cv::Matx44d(1, 0, 0, -P1(0, 2), 0, 1, 0, -P1(1, 2), 0, 0, 0, P1(0, 0), 0, 0, -1.0 / tx,
                    (P1(0, 2) - P2(0, 2)) / tx);

    geometry_.image_size = out;
    geometry_.fx = P1(0, 0);
    geometry_.fy = P1(1, 1);
    geometry_.cx = P1(0, 2);
    geometry_.cy = P1(1, 2);
    geometry_.cx_right = P2(0, 2);
    geometry_.baseline_m = std::abs(tx);
    geometry_.Q = Q;
    geometry_.R1 = R1;
    geometry_.identity = !resized && is_identity_rectification(rig, R1, R2, P1, P2);

    const cv::Size size = out;
    left_map_xy_ = arena.mat(size, CV_16SC2, "rectifier left map");
    left_map_frac_ = arena.mat(size, CV_16UC1, "rectifier left map");
    right_map_xy_ = arena.mat(size, CV_16SC2, "rectifier right map");
    right_map_frac_ = arena.mat(size, CV_16UC1, "rectifier right map");
    if (!geometry_.identity) {
        // Fixed-point maps (CV_16SC2 + interpolation table) are about twice as fast to apply as float maps.
        cv::initUndistortRectifyMap(rig.K_left, rig.dist_left, R1, P1, size, CV_16SC2, left_map_xy_, left_map_frac_);
        cv::initUndistortRectifyMap(rig.K_right, rig.dist_right, R2, P2, size, CV_16SC2, right_map_xy_,
                                    right_map_frac_);
    }
}

void Rectifier::remap_view(const cv::Mat& in, cv::Mat& out, const cv::Mat& map_xy, const cv::Mat& map_frac) const {
    if (geometry_.identity) {
        in.copyTo(out);
        return;
    }
    remap_bilinear_fixed(in, out, map_xy, map_frac);
}

}  // namespace roomsense::algo
