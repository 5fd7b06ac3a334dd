// StereoRig: the calibrated geometry of a stereo head, as the pipeline needs it (plain data, metres).
// It is filled from whatever calibration file a source read; the algorithms never read files.
#pragma once

#include <opencv2/core.hpp>

namespace roomsense::algo {

struct StereoRig {
    cv::Size image_size;
    cv::Matx33d K_left = cv::Matx33d::eye(), K_right = cv::Matx33d::eye();
    cv::Mat dist_left, dist_right;       // 1xN CV_64F, OpenCV's order (k1 k2 p1 p2 [k3 ...]); empty = none
    cv::Matx33d R = cv::Matx33d::eye();  // X_right = R * X_left + T (stereoCalibrate's convention)
    cv::Vec3d T;                         // metres
    // A rectification already given by the calibration (R1 R2 P1 P2). When absent, or when the
    // config asks for it, the rectifier computes its own with cv::stereoRectify.
    bool has_rectification = false;
    cv::Matx33d R1 = cv::Matx33d::eye(), R2 = cv::Matx33d::eye();
    cv::Matx34d P1, P2;
};

// The rectified pinhole pair the rest of the pipeline works in: left camera frame, x right, y down.
struct RectifiedGeometry {
    cv::Size image_size;
    double fx = 0, fy = 0, cx = 0, cy = 0;  // pixels, of both rectified views (cx: the left view's)
    double cx_right = 0;                    // the right view's principal point (pre-rectified pairs may differ)
    double baseline_m = 0;                  // distance between the optical centres
    cv::Matx44d Q;                          // disparity-to-depth matrix (cv::reprojectImageTo3D)
    cv::Matx33d R1 = cv::Matx33d::eye();    // raw left camera -> rectified left camera
    bool identity = false;                  // the input is already rectified: remapping is skipped

    // What a measured disparity lacks of the true one: the principal points' difference (Middlebury's doffs).
    double disparity_offset_px() const { return cx_right - cx; }
    // Depth along the optical axis for a measured disparity in pixels: Z = f B / (d + cx_right - cx_left).
    double depth_m(double disparity_px) const { return fx * baseline_m / (disparity_px + disparity_offset_px()); }
};

}  // namespace roomsense::algo
