#include "hal/calibration/calibration_internal.hpp"

namespace roomsense::hal::calibration_detail {

// ORB-SLAM2 stereo settings: LEFT.K/D/R/P + RIGHT.K/D/R/P (a full rectification), or only
// Camera.fx fy cx cy bf for images that are already rectified (the KITTI settings).
StereoCalibration read_orbslam(const KeySource& ks) {
    StereoCalibration c;
    c.source = ks.joined();
    c.format = "orbslam2";
    const auto w = ks.number("Camera.width"), h = ks.number("Camera.height");
    if (w && h)
        c.image_size = cv::Size(image_side(*w, c.source, "Camera.width"), image_side(*h, c.source, "Camera.height"));
    if (ks.has("LEFT.K")) {
        c.M1 = mat33(ks.require("LEFT.K", 3, 3));
        c.M2 = mat33(ks.require("RIGHT.K", 3, 3));
        c.D1 = distortion_row(ks.require("LEFT.D", 0, 0), c.source, "LEFT.D");
        c.D2 = distortion_row(ks.require("RIGHT.D", 0, 0), c.source, "RIGHT.D");
        c.R1 = mat33(ks.require("LEFT.R", 3, 3));
        c.R2 = mat33(ks.require("RIGHT.R", 3, 3));
        c.P1 = mat34(ks.require("LEFT.P", 3, 4));
        c.P2 = mat34(ks.require("RIGHT.P", 3, 4));
        c.has_rectification = true;
        const auto lw = ks.number("LEFT.width"), lh = ks.number("LEFT.height");
        if (lw && lh)
            c.image_size = cv::Size(image_side(*lw, c.source, "LEFT.width"), image_side(*lh, c.source, "LEFT.height"));
        extrinsics_from_rectification(c);
        return c;
    }
    const auto fx = ks.number("Camera.fx"), fy = ks.number("Camera.fy"), cx = ks.number("Camera.cx"),
               cy = ks.number("Camera.cy"), bf = ks.number("Camera.bf");
    if (!fx || !fy || !cx || !cy || !bf) fail(c.source, "ORB-SLAM2 settings need Camera.fx fy cx cy and bf");
    c.format = "orbslam2-rectified";
    c.M1 = c.M2 = cv::Matx33d(*fx, 0, *cx, 0, *fy, *cy, 0, 0, 1);
    const double k1 = ks.number("Camera.k1").value_or(0), k2 = ks.number("Camera.k2").value_or(0),
                 p1 = ks.number("Camera.p1").value_or(0), p2 = ks.number("Camera.p2").value_or(0);
    c.D1 = (cv::Mat_<double>(1, 4) << k1, k2, p1, p2);
    c.D2 = cv::Mat::zeros(1, 4, CV_64F);  // ORB-SLAM2 undistorts only the left image's keypoints
    c.R = cv::Matx33d::eye();
    c.T = cv::Vec3d(-*bf / *fx, 0, 0);
    return c;
}

}  // namespace roomsense::hal::calibration_detail
