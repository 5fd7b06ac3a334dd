// The reader of OpenCV stereo_calib files: calib.yaml, or intrinsics.yml + extrinsics.yml.
#include "hal/calibration/calibration_internal.hpp"

#include <algorithm>

namespace roomsense::hal::calibration_detail {

StereoCalibration read_opencv(const KeySource& ks) {
    StereoCalibration c;
    c.source = ks.joined();
    c.format = ks.size() == 1 ? "opencv-stereo" : "opencv-intrinsics+extrinsics";
    const char* k1 = ks.has("M1") ? "M1" : "K1";
    const char* k2 = ks.has("M2") ? "M2" : "K2";
    c.M1 = mat33(ks.require(k1, 3, 3));
    c.M2 = mat33(ks.require(k2, 3, 3));
    c.D1 = distortion_row(ks.require("D1", 0, 0), c.source, "D1");
    c.D2 = distortion_row(ks.require("D2", 0, 0), c.source, "D2");
    if (!ks.has("R") || !ks.has("T")) {
        fail(c.source, std::string("has the intrinsics (") + k1 + " D1 " + k2 +
                           " D2) but no stereo extrinsics R and T: give the extrinsics.yml that "
                           "stereo calibration wrote beside it");
    }
    c.R = mat33(ks.require("R", 3, 3));
    const cv::Mat t = ks.require("T", 3, 1);
    c.T = cv::Vec3d(t.at<double>(0), t.at<double>(1), t.at<double>(2));
    if (ks.has("R1") || ks.has("P1")) {
        c.has_rectification = true;
        c.R1 = mat33(ks.require("R1", 3, 3));
        c.R2 = mat33(ks.require("R2", 3, 3));
        c.P1 = mat34(ks.require("P1", 3, 4));
        c.P2 = mat34(ks.require("P2", 3, 4));
    }
    if (ks.has("Q")) {
        c.has_Q = true;
        c.Q = cv::Matx44d(ks.require("Q", 4, 4).reshape(1, 4));
    }
    const auto w = ks.number("image_width"), h = ks.number("image_height");
    if (w && h)
        c.image_size = cv::Size(image_side(*w, c.source, "image_width"), image_side(*h, c.source, "image_height"));
    // The same intrinsics in both files of a pair must agree.
    if (ks.size() == 2) {
        for (const char* key : {k1, k2}) {
            if (ks.has_in(0, key) && ks.has_in(1, key)) {
                KeySource first({ks.path(0)}), second({ks.path(1)});
                const double diff = cv::norm(first.require(key, 3, 3) - second.require(key, 3, 3), cv::NORM_INF);
                if (diff > 1e-6 * std::max(1.0, cv::norm(first.require(key, 3, 3), cv::NORM_INF)))
                    fail(c.source, std::string(key) + " differs between the two files (by " + fmt("%.3g", diff) + ")");
            }
        }
    }
    return c;
}

}  // namespace roomsense::hal::calibration_detail
