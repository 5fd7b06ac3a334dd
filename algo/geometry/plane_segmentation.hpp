// PlaneSegmentation: the planar surfaces of one frame, from measured disparity (seed 000, "Depth
// Segmentation": a plane is linear in 1/Z, hence in disparity, over the image). The image is cut into
// cells; a cell whose samples fit a disparity plane tightly seeds a surface, which grows over the
// neighbouring cells whose samples fit its plane (the test is closed-form on the cells' moments);
// surfaces whose union still fits one plane are merged (coplanar neighbours, and a wall split by a
// picture); each surface is then fitted by IRLS on inverse depth (plane_fit.hpp) over its pixels, or,
// for comparison only, by RANSAC. No allocation after construction, no I/O.
#pragma once

#include "algo/core/arena.hpp"
#include "algo/core/keys.hpp"
#include "algo/geometry/plane_fit.hpp"

#include <opencv2/core.hpp>

#include <cstdint>
#include <string>

namespace roomsense::algo {

struct PlanesConfig {
    int cell_px = 16;
    double cell_min_valid = 0.1;
    double cell_rms_max_px = 0.25;
    double grow_rms_max_px = 0.5;
    double grow_rms_ratio = 2.0;
    double merge_rms_max_px = 0.5;
    double merge_angle_deg = 10;
    int min_plane_cells = 4;
    int max_planes = 32;
    bool use_dense = false;
    int dense_confidence_min = 200;
    std::string fitter = "irls";
    double ransac_threshold_m = 0.02;
    int ransac_iterations = 200;
    PlaneFitConfig fit;
};

template <class V>
void describe(PlanesConfig& c, V& v) {
    v("cell_px", c.cell_px, Range{.min = 4, .max = 64}, "px",
      "Side of the square cells the image is cut into; a cell is the unit surfaces grow by.");
    v("cell_min_valid", c.cell_min_valid, Range{.min = 0.01, .max = 1}, "",
      "Share of a cell's pixels that must have a disparity for the cell to take part.");
    v("cell_rms_max_px", c.cell_rms_max_px, Range{.min = 0.01, .max = 10}, "px",
      "A cell seeds a surface when its samples fit one disparity plane within this RMS (a few times the "
      "matcher's sub-pixel noise).");
    v("grow_rms_max_px", c.grow_rms_max_px, Range{.min = 0.01, .max = 10}, "px",
      "A neighbouring cell joins a surface when its samples fit the surface's plane within this RMS.");
    v("grow_rms_ratio", c.grow_rms_ratio, Range{.min = 1, .max = 100}, "",
      "... and within this many times the RMS about the cell's own plane (a cell beyond a crease fits its own "
      "plane better).");
    v("merge_rms_max_px", c.merge_rms_max_px, Range{.min = 0.01, .max = 10}, "px",
      "Two surfaces merge when all their samples fit one plane within this RMS (and their normals agree).");
    v("merge_angle_deg", c.merge_angle_deg, Range{.min = 0, .max = 90}, "deg",
      "Two surfaces merge only when their normals are within this angle.");
    v("min_plane_cells", c.min_plane_cells, Range{.min = 1, .max = 10000}, "cells",
      "Fewest cells a surface needs to be kept.");
    v("max_planes", c.max_planes, Range{.min = 1, .max = 64}, "",
      "Most surfaces per frame (fixed memory); more are counted as overflow and dropped.");
    v("use_dense", c.use_dense, "Also use the dense (diffused) disparity where its confidence is high enough.");
    v("dense_confidence_min", c.dense_confidence_min, Range{.min = 0, .max = 255}, "",
      "Least diffusion confidence (0..255) of a dense sample the plane fits use (with use_dense).");
    v("fitter", c.fitter, Choices{"irls|ransac"},
      "The final fit of each surface: irls = seed 000's re-weighted least squares on inverse depth; ransac = "
      "3-point RANSAC then least squares on its inliers, for comparison only.");
    v("ransac_threshold_m", c.ransac_threshold_m, Range{.min = 0.001, .max = 1}, "m",
      "RANSAC's inlier distance to the plane (the comparison fitter only).");
    v("ransac_iterations", c.ransac_iterations, Range{.min = 1, .max = 100000}, "",
      "RANSAC's hypotheses per surface (the comparison fitter only).");
    v.section("fit", c.fit);
}

// One surface of the frame.
struct Plane {
    CameraPlane camera;          // n.X + d = 0 in the left camera frame, n towards the camera
    InverseDepthPlane inverse;   // 1/Z = a u + b v + c
    int cells = 0;               // cells it grew over
    int samples = 0;             // depth samples it was fitted to
    double rms_px = 0;           // RMS of its cells' samples about its cell-level disparity plane
    cv::Vec3d centroid_m;        // mean of its samples' 3D points
    cv::Rect bbox;               // its cells' extent in the image
};

struct PlaneStats {
    int cells_with_depth = 0, planar_cells = 0, cells_in_planes = 0;
    int planes = 0, merges = 0, strips = 0, fits_failed = 0, overflow = 0;
};

class PlaneSegmentation {
public:
    PlaneSegmentation(const PlanesConfig& cfg, const RectifiedGeometry& geometry, cv::Size size, Arena& arena);

    // `disparity_x16`: CV_16SC1 measured disparity x16 (0 = none); `dense_px`, `confidence`: the dense
    // disparity (CV_32FC1) and its confidence (CV_8UC1), or empty. Fills planes() and cell_planes().
    PlaneStats run(const cv::Mat& disparity_x16, const cv::Mat& dense_px, const cv::Mat& confidence);

    const Plane* planes() const { return planes_; }
    int plane_count() const { return plane_count_; }
    // CV_8UC1 over the cell grid: plane index + 1 of each cell, 0 = none.
    const cv::Mat& cell_planes() const { return cell_planes_; }
    int cell_px() const { return cfg_.cell_px; }

    // Disparity moments of a set of samples: a least-squares plane and its residual in closed form.
    struct Moments {
        double n = 0, u = 0, v = 0, d = 0, uu = 0, uv = 0, vv = 0, ud = 0, vd = 0, dd = 0;
        void add(double x, double y, double disparity);
        void add(const Moments& o);
        bool fit(cv::Vec3d& plane) const;  // disparity = p0 u + p1 v + p2; false when degenerate
        double least_spread_px() const;     // the samples' smaller principal spread over the image
        double rms(const cv::Vec3d& plane) const;
    };

private:
    struct Cell {
        Moments m;
        cv::Vec3d plane;  // its own disparity plane
        double rms = 0;
        bool usable = false, planar = false;
        int region = -1;
    };
    cv::Vec3d normal_of(const cv::Vec3d& disparity_plane) const;
    void fit_region(int region, const cv::Mat& disparity_x16, const cv::Mat& dense_px, const cv::Mat& confidence,
                    PlaneStats& stats);
    bool ransac(int n, Plane& out);

    PlanesConfig cfg_;
    RectifiedGeometry geometry_;
    InverseDepthPlaneFit fitter_;
    bool use_ransac_ = false;
    cv::Size size_;
    int cols_ = 0, rows_ = 0;
    Cell* cells_ = nullptr;
    int* order_ = nullptr;
    int* queue_ = nullptr;
    Moments* region_moments_ = nullptr;
    int* region_cells_ = nullptr;
    std::int32_t* region_parent_ = nullptr;
    int region_count_ = 0;
    float *u_ = nullptr, *v_ = nullptr, *inverse_depth_ = nullptr, *scratch_ = nullptr;
    cv::Mat cell_planes_;
    Plane* planes_ = nullptr;
    int plane_count_ = 0;
    std::uint64_t rng_state_ = 0;
};

}  // namespace roomsense::algo
