// A test bench capture with exact geometry: a textured slanted wall seen by a calibrated stereo rig,
// ray-cast for each raw (optionally distorted, slightly rotated) camera. Written in docs/interface.md's
// frame-sequence format (left.png, right.png, calib.yaml, depth.png per frame directory).
#pragma once

#include <opencv2/core.hpp>

#include <string>

namespace roomsense::testing {

struct SyntheticRig {
    cv::Size size{640, 480};
    double fx = 420, fy = 420;
    double baseline_m = 0.08;
    bool distorted = false;  // radial-tangential distortion and a small rotation of the right camera
    bool colour = true;      // BGR images (false: grey)

    cv::Matx33d K() const { return {fx, 0, (size.width - 1) / 2.0, 0, fy, (size.height - 1) / 2.0, 0, 0, 1}; }
    cv::Mat dist_left() const;
    cv::Mat dist_right() const;
    cv::Matx33d R() const;  // X_right = R X_left + T
    cv::Vec3d T() const;
};

// The wall of frame k, in the left camera frame: n.X + d = 0, n towards the camera.
struct SyntheticPlane {
    cv::Vec3d n;
    double d;
};
SyntheticPlane synthetic_plane(int frame);

// Renders one raw view of frame k (8-bit, BGR or grey) and, for the left view, its Z depth in mm.
void render_view(const SyntheticRig& rig, bool right_camera, int frame, cv::Mat& image, cv::Mat* depth_mm);

// Writes frames 000000 .. frames-1 under `dir`. Returns false with a message on I/O failure.
bool write_capture(const std::string& dir, const SyntheticRig& rig, int frames, std::string& error);

// Writes the rig's calibration as OpenCV stereo calibration (M1 D1 M2 D2 R T, no rectification).
bool write_calibration(const std::string& path, const SyntheticRig& rig);

}  // namespace roomsense::testing
