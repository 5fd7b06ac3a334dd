// Robust plane fits on inverse depth (seed 000, "Depth Segmentation": a planar surface is linear in
// 1/Z over the image, 1/Z = a u + b v + c), by iteratively re-weighted least squares with Huber
// weights on the residuals, and the mapping of (a, b, c) to a camera-frame plane n.X + d = 0 with n
// towards the camera. Takes samples as arrays (pixel u, v and 1/Z); no allocation, no I/O.
#pragma once

#include "algo/core/keys.hpp"
#include "algo/depth/stereo_rig.hpp"

#include <opencv2/core.hpp>

namespace roomsense::algo {

struct PlaneFitConfig {
    int iterations = 5;      // IRLS passes after the least-squares start
    double huber_k = 1.345;  // Huber's constant, in robust sigmas (95 % efficiency at the normal)
    int min_samples = 30;    // fewer: no fit
};

template <class V>
void describe(PlaneFitConfig& c, V& v) {
    v("iterations", c.iterations, Range{.min = 0, .max = 50}, "",
      "Re-weighted passes of the robust plane fit after its least-squares start.");
    v("huber_k", c.huber_k, Range{.min = 0.1, .max = 10}, "sigma",
      "Huber's constant: residuals beyond this many robust sigmas (1.4826 MAD) weigh less.");
    v("min_samples", c.min_samples, Range{.min = 3, .max = 1000000}, "px",
      "Fewest depth samples a plane is fitted to.");
}

// 1/Z = a u + b v + c over pixel coordinates (u right, v down), 1/Z in 1/m.
struct InverseDepthPlane {
    bool ok = false;  // enough samples and not degenerate (collinear or all at one pixel)
    double a = 0, b = 0, c = 0;
    double sigma = 0;  // robust spread of the residuals (1.4826 MAD), 1/m
    int inliers = 0;   // samples within huber_k sigmas at the end
};

// A plane in the left camera frame: n.X + d = 0, |n| = 1, n towards the camera (d > 0).
struct CameraPlane {
    cv::Vec3d n;
    double d = 0;
};

class InverseDepthPlaneFit {
public:
    explicit InverseDepthPlaneFit(const PlaneFitConfig& cfg);

    // `u`, `v`, `inverse_depth`: n samples; `scratch`: room for 2 n floats (weights and residuals).
    InverseDepthPlane fit(const float* u, const float* v, const float* inverse_depth, int n, float* scratch) const;

private:
    PlaneFitConfig cfg_;
};

// The camera-frame plane of an inverse-depth plane, with the rectified views' intrinsics.
CameraPlane to_camera_plane(const InverseDepthPlane& p, const RectifiedGeometry& g);
// And back: the (a, b, c) a camera-frame plane gives (d > 0; the camera is not on the plane).
InverseDepthPlane to_inverse_depth_plane(const CameraPlane& p, const RectifiedGeometry& g);

}  // namespace roomsense::algo
