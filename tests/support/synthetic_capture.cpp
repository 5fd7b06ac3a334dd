#include "tests/support/synthetic_capture.hpp"

#include "hal/source/sim/noise.hpp"

#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <vector>

namespace roomsense::testing {
namespace {

// Rich texture in plane metres, 6 cycles per metre and finer.
double texture(double s, double t, std::uint32_t seed) { return roomsense::hal::sim::fbm(6.0 * s, 6.0 * t, seed, 5); }

}  // namespace

cv::Mat SyntheticRig::dist_left() const {
    if (!distorted) return cv::Mat::zeros(1, 5, CV_64F);
    return (cv::Mat_<double>(1, 5) << -0.21, 0.045, 0.0008, -0.0005, 0.0);
}
cv::Mat SyntheticRig::dist_right() const {
    if (!distorted) return cv::Mat::zeros(1, 5, CV_64F);
    return (cv::Mat_<double>(1, 5) << -0.19, 0.038, -0.0006, 0.0004, 0.0);
}
cv::Matx33d SyntheticRig::R() const {
    if (!distorted) return cv::Matx33d::eye();
    cv::Matx33d r;
    cv::Rodrigues(cv::Vec3d(0.004, -0.009, 0.003), r);  // about 0.6 degrees
    return r;
}
cv::Vec3d SyntheticRig::T() const {
    // The right camera's centre sits at +baseline along the left camera's x axis: T = -R C.
    return -(R() * cv::Vec3d(baseline_m, 0, 0));
}

SyntheticPlane synthetic_plane(int frame) {
    cv::Vec3d n(0.35, 0.12, -1.0);
    n /= cv::norm(n);
    return {n, 2.6 - 0.03 * frame};  // the robot drives 3 cm towards the wall per frame
}

void render_view(const SyntheticRig& rig, bool right_camera, int frame, cv::Mat& image, cv::Mat* depth_mm) {
    const SyntheticPlane plane = synthetic_plane(frame);
    const cv::Matx33d R = rig.R();
    const cv::Vec3d T = rig.T();
    // Camera centre and rotation into the left frame.
    const cv::Vec3d origin = right_camera ? cv::Vec3d(-(R.t() * T)) : cv::Vec3d(0, 0, 0);
    const cv::Matx33d to_left = right_camera ? R.t() : cv::Matx33d::eye();
    // In-plane axes for the texture coordinates.
    cv::Vec3d e1 = cv::Vec3d(0, 1, 0).cross(plane.n);
    e1 /= cv::norm(e1);
    const cv::Vec3d e2 = plane.n.cross(e1);

    std::vector<cv::Point2f> pixels;
    pixels.reserve(static_cast<std::size_t>(rig.size.area()));
    for (int y = 0; y < rig.size.height; ++y)
        for (int x = 0; x < rig.size.width; ++x) pixels.emplace_back(static_cast<float>(x), static_cast<float>(y));
    std::vector<cv::Point2f> normalized;
    cv::undistortPoints(pixels, normalized, rig.K(), right_camera ? rig.dist_right() : rig.dist_left(), cv::noArray(),
                        cv::noArray(), cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 20, 1e-9));

    image.create(rig.size, rig.colour ? CV_8UC3 : CV_8UC1);
    if (depth_mm != nullptr) depth_mm->create(rig.size, CV_16UC1);
    for (int y = 0; y < rig.size.height; ++y) {
        for (int x = 0; x < rig.size.width; ++x) {
            const cv::Point2f& q = normalized[static_cast<std::size_t>(y * rig.size.width + x)];
            const cv::Vec3d dir = to_left * cv::Vec3d(q.x, q.y, 1.0);
            const double denom = plane.n.dot(dir);
            const double t = denom != 0 ? -(plane.d + plane.n.dot(origin)) / denom : -1;
            const cv::Vec3d hit = origin + t * dir;
            const double s = hit.dot(e1), u = hit.dot(e2);
            const bool seen = t > 0;
            if (rig.colour) {
                cv::Vec3b& px = image.at<cv::Vec3b>(y, x);
                for (int c = 0; c < 3; ++c)
                    px[c] = seen ? cv::saturate_cast<std::uint8_t>(
                                       35 + 190 * texture(s, u, 7u + 13u * static_cast<std::uint32_t>(c)))
                                 : 0;
            } else {
                image.at<std::uint8_t>(y, x) = seen ? cv::saturate_cast<std::uint8_t>(35 + 190 * texture(s, u, 7u)) : 0;
            }
            if (depth_mm != nullptr)
                depth_mm->at<std::uint16_t>(y, x) = seen ? cv::saturate_cast<std::uint16_t>(hit[2] * 1000.0) : 0;
        }
    }
}

bool write_calibration(const std::string& path, const SyntheticRig& rig) {
    cv::FileStorage fs(path, cv::FileStorage::WRITE);
    if (!fs.isOpened()) return false;
    fs << "image_width" << rig.size.width << "image_height" << rig.size.height;
    fs << "M1" << cv::Mat(rig.K()) << "D1" << rig.dist_left() << "M2" << cv::Mat(rig.K()) << "D2" << rig.dist_right();
    fs << "R" << cv::Mat(rig.R()) << "T" << cv::Mat(rig.T());
    return true;
}

bool write_capture(const std::string& dir, const SyntheticRig& rig, int frames, std::string& error) {
    namespace fs = std::filesystem;
    for (int k = 0; k < frames; ++k) {
        char name[16];
        std::snprintf(name, sizeof name, "%06d", k);
        const fs::path frame_dir = fs::path(dir) / name;
        std::error_code ec;
        fs::create_directories(frame_dir, ec);
        if (ec) {
            error = frame_dir.string() + ": " + ec.message();
            return false;
        }
        cv::Mat left, right, depth;
        render_view(rig, false, k, left, &depth);
        render_view(rig, true, k, right, nullptr);
        if (!cv::imwrite((frame_dir / "left.png").string(), left) ||
            !cv::imwrite((frame_dir / "right.png").string(), right) ||
            !cv::imwrite((frame_dir / "depth.png").string(), depth) ||
            !write_calibration((frame_dir / "calib.yaml").string(), rig)) {
            error = frame_dir.string() + ": cannot write the frame";
            return false;
        }
    }
    return true;
}

}  // namespace roomsense::testing
