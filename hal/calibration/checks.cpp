// The checks of a calibration: its internal consistency in the file's own units, the plausibility of its
// baseline in metres, and its image size against the frames'.
#include "hal/calibration/calibration_internal.hpp"

#include <algorithm>
#include <cmath>

namespace roomsense::hal {
using namespace calibration_detail;
namespace {

bool finite(const cv::Mat& m) { return m.empty() || cv::checkRange(m); }
template <int R, int C>
bool finite(const cv::Matx<double, R, C>& m) {
    for (int i = 0; i < R * C; ++i)
        if (!std::isfinite(m.val[i])) return false;
    return true;
}

double rotation_error(const cv::Matx33d& R) { return cv::norm(R.t() * R - cv::Matx33d::eye(), cv::NORM_INF); }

double rotation_angle_deg(const cv::Matx33d& R) {
    const double c = std::clamp((cv::trace(R) - 1.0) / 2.0, -1.0, 1.0);
    return std::acos(c) * 180.0 / CV_PI;
}

void check_intrinsics(const cv::Matx33d& K, const char* name, std::vector<std::string>& problems) {
    if (!finite(K)) {
        problems.push_back(std::string(name) + " has non-finite entries");
        return;
    }
    if (K(0, 0) <= 0 || K(1, 1) <= 0)
        problems.push_back(std::string(name) + " focal lengths must be positive (fx " + fmt("%g", K(0, 0)) + ", fy " +
                           fmt("%g", K(1, 1)) + ")");
    if (std::abs(K(2, 0)) > 1e-9 || std::abs(K(2, 1)) > 1e-9 || std::abs(K(2, 2) - 1) > 1e-9 ||
        std::abs(K(1, 0)) > 1e-9)
        problems.push_back(std::string(name) + " is not a camera matrix (expected [fx s cx; 0 fy cy; 0 0 1])");
}

void check_rotation(const cv::Matx33d& R, const char* name, std::vector<std::string>& problems) {
    if (!finite(R)) {
        problems.push_back(std::string(name) + " has non-finite entries");
        return;
    }
    const double err = rotation_error(R);
    if (err > 1e-4 || cv::determinant(R) < 0)
        problems.push_back(std::string(name) + " is not a rotation (|R^T R - I| = " + fmt("%.3g", err) + ", det " +
                           fmt("%.4f", cv::determinant(R)) + ")");
}

// Every internal-consistency problem, in whatever units the file uses.
std::vector<std::string> consistency_problems(const StereoCalibration& c) {
    std::vector<std::string> problems;
    check_intrinsics(c.M1, "M1 (left camera matrix)", problems);
    check_intrinsics(c.M2, "M2 (right camera matrix)", problems);
    if (!finite(c.D1) || !finite(c.D2)) problems.push_back("distortion coefficients have non-finite entries");
    check_rotation(c.R, "R", problems);
    if (!finite(c.T)) problems.push_back("T has non-finite entries");
    const double baseline = c.baseline_m();
    if (finite(c.T) && baseline <= 0) problems.push_back("baseline is 0 (T = [0, 0, 0])");
    // OpenCV's T maps left-camera points into the right camera, so the right camera's centre in the left
    // frame is -R^T T; it must lie to the right (x > 0). A flipped sign or exchanged files put it left.
    if (finite(c.T) && finite(c.R) && baseline > 0) {
        const cv::Vec3d right_centre = -(c.R.t() * c.T);
        if (right_centre[0] <= 0)
            problems.push_back("T puts the second camera " + fmt("%.6g", -right_centre[0]) +
                               " to the LEFT of the first (T[0] = " + fmt("%.6g", c.T[0]) +
                               ", expected < 0 for a left-right rig): the sign of T is flipped, or the left and "
                               "right cameras are exchanged");
    }

    if (c.has_rectification) {
        check_rotation(c.R1, "R1", problems);
        check_rotation(c.R2, "R2", problems);
        if (!finite(c.P1) || !finite(c.P2)) {
            problems.push_back("P1/P2 have non-finite entries");
        } else if (c.P1(0, 0) <= 0 || c.P2(0, 0) <= 0) {
            problems.push_back("P1/P2 focal lengths must be positive");
        } else {
            const double tx = c.P2(0, 3) / c.P2(0, 0);
            if (std::abs(c.P2(1, 3)) > 1e-6 * std::abs(c.P2(0, 3)) + 1e-9)
                problems.push_back(
                    "P2 has a vertical offset (a vertical stereo rig): only left-right rigs are supported");
            if (std::abs(c.P1(0, 3)) > 1e-9 || std::abs(c.P1(1, 3)) > 1e-9)
                problems.push_back("P1 has a translation: P1 must be the left (reference) camera");
            if (std::abs(c.P1(1, 2) - c.P2(1, 2)) > 1e-3 || std::abs(c.P1(1, 1) - c.P2(1, 1)) > 1e-3)
                problems.push_back("P1 and P2 differ in fy or cy: rows of the rectified pair would not align");
            if (std::abs(std::abs(tx) - baseline) > 0.01 * baseline)
                problems.push_back("P2 implies a baseline of " + fmt("%.6g", std::abs(tx)) + " but |T| is " +
                                   fmt("%.6g", baseline));
            if (tx >= 0)
                problems.push_back("P2[0][3] must be negative for a left-right rig (right camera on the right)");
            // Rectified cameras share one orientation: R2 * R * R1^T is the identity.
            if (rotation_error(c.R1) < 1e-3 && rotation_error(c.R2) < 1e-3) {
                const double angle = rotation_angle_deg(c.R2 * c.R * c.R1.t());
                if (angle > 0.05)
                    problems.push_back("R1/R2 do not rectify R (residual rotation " + fmt("%.3f", angle) + " deg)");
            }
            if (c.has_Q) {
                // What stereoRectify writes for this P1/P2 (OpenCV documentation of stereoRectify).
                const cv::Matx44d q_expected(1, 0, 0, -c.P1(0, 2), 0, 1, 0, -c.P1(1, 2), 0, 0, 0, c.P1(0, 0), 0, 0,
                                             -1.0 / tx, (c.P1(0, 2) - c.P2(0, 2)) / tx);
                std::string worst;
                double worst_err = 0;
                for (int i = 0; i < 4; ++i)
                    for (int j = 0; j < 4; ++j) {
                        const double e = std::abs(c.Q(i, j) - q_expected(i, j));
                        // Row 3 holds 1/Tx-sized terms: compare relative to 1/Tx, i.e. to 1/1000 px of cx.
                        const double tol = i == 3 ? 1e-3 * (std::abs(q_expected(i, j)) + std::abs(q_expected(3, 2)))
                                                  : 1e-3 * std::max(1.0, std::abs(q_expected(i, j)));
                        if (e > tol && e > worst_err) {
                            worst_err = e;
                            worst = "Q[" + std::to_string(i) + "][" + std::to_string(j) + "] is " +
                                    fmt("%.6g", c.Q(i, j) + 0.0) + " but P1/P2 give " +
                                    fmt("%.6g", q_expected(i, j) + 0.0);
                        }
                    }
                if (!worst.empty())
                    problems.push_back("Q does not match P1/P2: " + worst + " (cx1 " + fmt("%.6g", c.P1(0, 2)) +
                                       ", cx2 " + fmt("%.6g", c.P2(0, 2)) + ", Tx " + fmt("%.6g", tx) +
                                       "); Q was written for another rectification");
            }
        }
    }
    if (c.image_size.width > 0 && c.image_size.height > 0) {
        for (const auto* K : {&c.M1, &c.M2}) {
            const double cx = (*K)(0, 2), cy = (*K)(1, 2);
            if (cx <= 0 || cy <= 0 || cx >= c.image_size.width || cy >= c.image_size.height) {
                problems.push_back("principal point (" + fmt("%.1f", cx) + ", " + fmt("%.1f", cy) +
                                   ") lies outside the " + std::to_string(c.image_size.width) + "x" +
                                   std::to_string(c.image_size.height) + " image");
                break;
            }
        }
    } else if (c.image_size.width != 0 || c.image_size.height != 0) {
        problems.push_back("image size " + std::to_string(c.image_size.width) + "x" +
                           std::to_string(c.image_size.height) + " is not positive");
    }
    return problems;
}

// A baseline outside the plausible range: T is not in metres.
void baseline_problems(const StereoCalibration& c, const CalibrationOptions& options,
                       std::vector<std::string>& problems) {
    const double baseline = c.baseline_m();
    if (baseline > 0 && std::isfinite(baseline) &&
        (baseline < options.min_baseline_m || baseline > options.max_baseline_m)) {
        std::string hint = baseline > options.max_baseline_m && baseline / 1000.0 <= options.max_baseline_m
                               ? " (T looks like millimetres: " + options.translation_scale_hint + ")"
                               : "";
        problems.push_back("baseline " + fmt("%.6g", baseline) + " m is outside " + fmt("%g", options.min_baseline_m) +
                           ".." + fmt("%g", options.max_baseline_m) + " m: T must be in metres" + hint);
    }
}

void fail_on(const StereoCalibration& c, const std::vector<std::string>& problems) {
    if (problems.empty()) return;
    std::string msg;
    for (const auto& p : problems) msg += (msg.empty() ? "" : "; ") + p;
    fail(c.source, msg);
}

}  // namespace

void validate_calibration(const StereoCalibration& c, const CalibrationOptions& options) {
    std::vector<std::string> problems = consistency_problems(c);
    baseline_problems(c, options, problems);
    fail_on(c, problems);
}

namespace calibration_detail {
StereoCalibration finish(StereoCalibration c, const CalibrationOptions& options) {
    // Consistency is checked in the file's own units, so messages quote the file's numbers; then T
    // (and P2, Q with it) is scaled to metres and the baseline checked for plausibility.
    std::vector<std::string> problems = consistency_problems(c);
    const double s = options.translation_scale_to_m;
    if (!(s > 0) || !std::isfinite(s))
        throw CalibrationError("config key calibration.translation_scale_to_m must be > 0, got " + fmt("%g", s));
    if (s != 1.0) {
        c.T *= s;
        c.P2(0, 3) *= s;
        c.P2(1, 3) *= s;
        c.Q(3, 2) /= s;
        c.Q(3, 3) /= s;
    }
    baseline_problems(c, options, problems);
    fail_on(c, problems);
    return c;
}
}  // namespace calibration_detail

void check_image_size(StereoCalibration& calib, cv::Size frame_size, const std::string& frame_description) {
    if (calib.image_size.width == 0 && calib.image_size.height == 0) {
        calib.image_size = frame_size;
        const double cx = calib.M1(0, 2), cy = calib.M1(1, 2);
        if (cx <= 0 || cy <= 0 || cx >= frame_size.width || cy >= frame_size.height)
            fail(calib.source, "principal point (" + fmt("%.1f", cx) + ", " + fmt("%.1f", cy) + ") lies outside the " +
                                   std::to_string(frame_size.width) + "x" + std::to_string(frame_size.height) +
                                   " frames (" + frame_description + "): the calibration is for another camera");
        return;
    }
    if (calib.image_size != frame_size)
        fail(calib.source, "image size " + std::to_string(calib.image_size.width) + "x" +
                               std::to_string(calib.image_size.height) + " does not match the frames, " +
                               std::to_string(frame_size.width) + "x" + std::to_string(frame_size.height) + " (" +
                               frame_description + ")");
}

}  // namespace roomsense::hal
