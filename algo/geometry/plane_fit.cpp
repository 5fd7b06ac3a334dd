#include "algo/geometry/plane_fit.hpp"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>

namespace roomsense::algo {
namespace {

// Weighted least squares of 1/Z = a u + b v + c; false when the system is singular (degenerate samples).
bool solve(const float* u, const float* v, const float* z, const float* w, int n, double& a, double& b, double& c) {
    // The normal equations' sums in scalars: A += w x x^T, rhs += (w z) x with x = (u, v, 1), each term
    // (w x_i) x_j as the matrix expression forms it; the lower triangle (LDLT reads no more).
    double uu = 0, vu = 0, vv = 0, su = 0, sv = 0, weight = 0, zu = 0, zv = 0, z1 = 0;
    for (int i = 0; i < n; ++i) {
        const double wi = w[i], x0 = u[i], x1 = v[i];
        const double wu = wi * x0, wv = wi * x1;
        uu += wu * x0;
        vu += wv * x0;
        vv += wv * x1;
        su += wu;
        sv += wv;
        weight += wi;
        const double wz = w[i] * z[i];  // in single precision, as the float operands multiply
        zu += wz * x0;
        zv += wz * x1;
        z1 += wz;
    }
    if (!(weight > 0)) return false;
    Eigen::Matrix3d A;
    A << uu, vu, su, vu, vv, sv, su, sv, weight;
    const Eigen::Vector3d rhs(zu, zv, z1);
    const Eigen::LDLT<Eigen::Matrix3d> ldlt(A);
    // A rank below 3 (samples on one line or one pixel) shows as a vanishing pivot relative to the largest.
    const Eigen::Vector3d pivots = ldlt.vectorD().cwiseAbs();
    if (ldlt.info() != Eigen::Success || pivots.minCoeff() <= 1e-12 * pivots.maxCoeff()) return false;
    const Eigen::Vector3d s = ldlt.solve(rhs);
    a = s(0), b = s(1), c = s(2);
    return std::isfinite(a) && std::isfinite(b) && std::isfinite(c);
}

// The median of n values, reordering them (nth_element).
double median(float* values, int n) {
    float* mid = values + n / 2;
    std::nth_element(values, mid, values + n);
    return *mid;
}

}  // namespace

InverseDepthPlaneFit::InverseDepthPlaneFit(const PlaneFitConfig& cfg) : cfg_(cfg) { check_keys(cfg, "planes.fit"); }

InverseDepthPlane InverseDepthPlaneFit::fit(const float* u, const float* v, const float* inverse_depth, int n,
                                            float* scratch) const {
    InverseDepthPlane p;
    if (n < cfg_.min_samples || n < 3) return p;
    float* w = scratch;
    float* r = scratch + n;
    std::fill(w, w + n, 1.0f);
    if (!solve(u, v, inverse_depth, w, n, p.a, p.b, p.c)) return p;
    double sigma = 0;
    for (int pass = 0; pass <= cfg_.iterations; ++pass) {
        for (int i = 0; i < n; ++i)
            r[i] = std::abs(inverse_depth[i] - static_cast<float>(p.a * u[i] + p.b * v[i] + p.c));
        // A robust scale: 1.4826 MAD (of residuals about zero), floored so a perfect fit keeps weights.
        sigma = std::max(1.4826 * median(r, n), 1e-9);
        if (pass == cfg_.iterations) break;
        const double k = cfg_.huber_k * sigma;
        for (int i = 0; i < n; ++i) {
            const double e = std::abs(inverse_depth[i] - (p.a * u[i] + p.b * v[i] + p.c));
            w[i] = static_cast<float>(e <= k ? 1.0 : k / e);  // Huber's weight
        }
        if (!solve(u, v, inverse_depth, w, n, p.a, p.b, p.c)) return InverseDepthPlane{};
    }
    p.sigma = sigma;
    const double k = cfg_.huber_k * sigma;
    for (int i = 0; i < n; ++i) p.inliers += std::abs(inverse_depth[i] - (p.a * u[i] + p.b * v[i] + p.c)) <= k;
    p.ok = true;
    return p;
}

CameraPlane to_camera_plane(const InverseDepthPlane& p, const RectifiedGeometry& g) {
    // 1/Z = m . r with r = ((u - cx) / fx, (v - cy) / fy, 1) the ray of pixel (u, v), and a plane's points
    // X = Z r satisfy n.X + d = 0, i.e. 1/Z = -(n / d) . r: so n = -m / |m|, d = 1 / |m| (d > 0: towards the camera).
    const cv::Vec3d m(p.a * g.fx, p.b * g.fy, p.c + p.a * g.cx + p.b * g.cy);
    const double norm = cv::norm(m);
    CameraPlane out;
    if (!(norm > 0)) return out;
    out.n = -m / norm;
    out.d = 1.0 / norm;
    return out;
}

InverseDepthPlane to_inverse_depth_plane(const CameraPlane& p, const RectifiedGeometry& g) {
    InverseDepthPlane out;
    if (!(std::abs(p.d) > 0)) return out;
    const cv::Vec3d m = -p.n / p.d;
    out.a = m[0] / g.fx;
    out.b = m[1] / g.fy;
    out.c = m[2] - out.a * g.cx - out.b * g.cy;
    out.ok = true;
    return out;
}

}  // namespace roomsense::algo
