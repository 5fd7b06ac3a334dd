#include "algo/geometry/plane_segmentation.hpp"

#include "algo/core/union_find.hpp"
#include "algo/depth/stereo_matcher.hpp"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <limits>

namespace roomsense::algo {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr int kFitSamples = 2000;       // samples per surface's final fit, at most
constexpr double kNoiseFloorPx = 0.05;  // a cell's own RMS is taken as at least this (sub-pixel steps)

// One row of a plane fit's inputs: the measured disparity, and the dense one with its confidence
// where planes.use_dense asks for it (null otherwise).
struct SampleRow {
    const std::int16_t* measured = nullptr;
    const float* dense = nullptr;
    const std::uint8_t* trust = nullptr;
    // The sample at x: the measured disparity, else the dense one where trusted; false where neither.
    bool at(int x, int confidence_min, float& disparity) const {
        if (measured[x] > 0) {
            disparity = static_cast<float>(measured[x]) / kDisparityScale;
            return true;
        }
        if (dense != nullptr && trust[x] >= confidence_min && dense[x] > 0) {
            disparity = dense[x];
            return true;
        }
        return false;
    }
};

SampleRow sample_row(const cv::Mat& disparity_x16, const cv::Mat& dense_px, const cv::Mat& confidence, bool use_dense,
                     int y) {
    SampleRow r;
    r.measured = disparity_x16.ptr<std::int16_t>(y);
    if (use_dense) r.dense = dense_px.ptr<float>(y), r.trust = confidence.ptr<std::uint8_t>(y);
    return r;
}

// A deterministic generator for RANSAC (splitmix64): the same frame gives the same planes.
std::uint64_t next_random(std::uint64_t& state) {
    std::uint64_t z = (state += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}

}  // namespace

void PlaneSegmentation::Moments::add(double x, double y, double disparity) {
    n += 1, u += x, v += y, d += disparity;
    uu += x * x, uv += x * y, vv += y * y, ud += x * disparity, vd += y * disparity, dd += disparity * disparity;
}

void PlaneSegmentation::Moments::add(const Moments& o) {
    n += o.n, u += o.u, v += o.v, d += o.d, uu += o.uu, uv += o.uv, vv += o.vv, ud += o.ud, vd += o.vd, dd += o.dd;
}

bool PlaneSegmentation::Moments::fit(cv::Vec3d& plane) const {
    if (n < 3) return false;
    Eigen::Matrix3d A;
    A << uu, uv, u, uv, vv, v, u, v, n;
    const Eigen::Vector3d rhs(ud, vd, d);
    const Eigen::LDLT<Eigen::Matrix3d> ldlt(A);
    const Eigen::Vector3d pivots = ldlt.vectorD().cwiseAbs();
    if (ldlt.info() != Eigen::Success || pivots.minCoeff() <= 1e-9 * pivots.maxCoeff()) return false;
    const Eigen::Vector3d s = ldlt.solve(rhs);
    if (!s.allFinite()) return false;
    plane = cv::Vec3d(s(0), s(1), s(2));
    return true;
}

double PlaneSegmentation::Moments::least_spread_px() const {
    // The samples' smaller principal standard deviation over the image: samples along a line (a crease,
    // a tile's grout line) fix no plane.
    if (n < 3) return 0;
    const double mu = u / n, mv = v / n;
    const double cuu = uu / n - mu * mu, cuv = uv / n - mu * mv, cvv = vv / n - mv * mv;
    const double half_trace = 0.5 * (cuu + cvv);
    return std::sqrt(std::max(0.0, half_trace - std::sqrt(std::max(0.0, half_trace * half_trace - (cuu * cvv - cuv * cuv)))));
}

double PlaneSegmentation::Moments::rms(const cv::Vec3d& p) const {
    if (n <= 0) return std::numeric_limits<double>::infinity();
    // sum (d - p0 u - p1 v - p2)^2 expanded over the moments
    const double sse = dd - 2 * (p[0] * ud + p[1] * vd + p[2] * d) + p[0] * p[0] * uu + 2 * p[0] * p[1] * uv +
                       2 * p[0] * p[2] * u + p[1] * p[1] * vv + 2 * p[1] * p[2] * v + p[2] * p[2] * n;
    return std::sqrt(std::max(sse, 0.0) / n);
}

PlaneSegmentation::PlaneSegmentation(const PlanesConfig& cfg, const RectifiedGeometry& geometry, cv::Size size,
                                     Arena& arena)
    : cfg_(cfg), geometry_(geometry), fitter_(cfg.fit), size_(size) {
    check_keys(cfg, "planes");
    use_ransac_ = cfg.fitter == "ransac";
    cols_ = (size.width + cfg.cell_px - 1) / cfg.cell_px;
    rows_ = (size.height + cfg.cell_px - 1) / cfg.cell_px;
    const int cells = cols_ * rows_;
    cells_ = arena.scratch_array<Cell>(static_cast<std::size_t>(cells), "plane cells");
    order_ = arena.scratch_array<int>(static_cast<std::size_t>(cells), "plane seed order");
    queue_ = arena.scratch_array<int>(static_cast<std::size_t>(cells), "plane growth queue");
    region_moments_ = arena.scratch_array<Moments>(static_cast<std::size_t>(cells), "plane region moments");
    region_cells_ = arena.scratch_array<int>(static_cast<std::size_t>(cells), "plane region cells");
    region_parent_ = arena.scratch_array<std::int32_t>(static_cast<std::size_t>(cells), "plane region parents");
    const auto pixels = static_cast<std::size_t>(size.area());
    u_ = arena.scratch_array<float>(pixels, "plane samples u");
    v_ = arena.scratch_array<float>(pixels, "plane samples v");
    inverse_depth_ = arena.scratch_array<float>(pixels, "plane samples 1/Z");
    scratch_ = arena.scratch_array<float>(2 * pixels, "plane fit scratch");
    cell_planes_ = arena.mat(cv::Size(cols_, rows_), CV_8UC1, "plane of each cell");
    planes_ = arena.array<Plane>(static_cast<std::size_t>(cfg.max_planes), "planes");
}

cv::Vec3d PlaneSegmentation::normal_of(const cv::Vec3d& p) const {
    // disparity = p0 (u - cx) + p1 (v - cy) + p2 and 1/Z = (disparity + offset) / (f B)
    const double fb = geometry_.fx * geometry_.baseline_m;
    InverseDepthPlane inverse;
    inverse.a = p[0] / fb;
    inverse.b = p[1] / fb;
    inverse.c = (p[2] + geometry_.disparity_offset_px() - p[0] * geometry_.cx - p[1] * geometry_.cy) / fb;
    return to_camera_plane(inverse, geometry_).n;
}

PlaneStats PlaneSegmentation::run(const cv::Mat& disparity_x16, const cv::Mat& dense_px, const cv::Mat& confidence) {
    PlaneStats stats;
    plane_count_ = 0;
    cell_planes_.setTo(0);
    const int cells = cols_ * rows_;
    const int s = cfg_.cell_px;
    // 1. Each cell's disparity moments (one pass over the rows), then its own plane.
    for (int c = 0; c < cells; ++c) cells_[c] = Cell{};
    const bool dense = cfg_.use_dense && !dense_px.empty() && !confidence.empty();
    for (int y = 0; y < size_.height; ++y) {
        const SampleRow samples = sample_row(disparity_x16, dense_px, confidence, dense, y);
        Cell* row = cells_ + (y / s) * cols_;
        const double v = y - geometry_.cy;
        for (int x = 0; x < size_.width; ++x) {
            float disparity;
            if (!samples.at(x, cfg_.dense_confidence_min, disparity)) continue;
            row[x / s].m.add(x - geometry_.cx, v, disparity);
        }
    }
    int seeds = 0;
    for (int cy = 0; cy < rows_; ++cy)
        for (int cx = 0; cx < cols_; ++cx) {
            Cell& cell = cells_[cy * cols_ + cx];
            const int x1 = std::min(size_.width, (cx + 1) * s), y1 = std::min(size_.height, (cy + 1) * s);
            const double area = static_cast<double>((x1 - cx * s) * (y1 - cy * s));
            if (cell.m.n < cfg_.cell_min_valid * area || cell.m.least_spread_px() < 0.25 * s / std::sqrt(12.0) ||
                !cell.m.fit(cell.plane))
                continue;
            cell.usable = true;
            ++stats.cells_with_depth;
            cell.rms = cell.m.rms(cell.plane);
            if (cell.rms <= cfg_.cell_rms_max_px) {
                cell.planar = true;
                order_[seeds++] = cy * cols_ + cx;
            }
        }
    stats.planar_cells = seeds;
    // The tightest cells seed first (ties by position: deterministic).
    std::sort(order_, order_ + seeds, [this](int a, int b) {
        return cells_[a].rms != cells_[b].rms ? cells_[a].rms < cells_[b].rms : a < b;
    });
    // 2. Growth over neighbouring cells whose samples fit the surface's plane.
    region_count_ = 0;
    for (int k = 0; k < seeds; ++k) {
        const int seed = order_[k];
        if (cells_[seed].region >= 0) continue;
        const int r = region_count_++;
        Moments& m = region_moments_[r];
        m = cells_[seed].m;
        cv::Vec3d plane = cells_[seed].plane;
        cells_[seed].region = r;
        int head = 0, tail = 0, members = 1;
        queue_[tail++] = seed;
        while (head < tail) {
            const int c = queue_[head++];
            const int cx = c % cols_, cy = c / cols_;
            const int neighbours[4] = {cx > 0 ? c - 1 : -1, cx + 1 < cols_ ? c + 1 : -1, cy > 0 ? c - cols_ : -1,
                                       cy + 1 < rows_ ? c + cols_ : -1};
            for (const int nb : neighbours) {
                if (nb < 0 || !cells_[nb].usable || cells_[nb].region >= 0) continue;
                // The neighbour's samples fit the surface's plane about as well as their own: a cell
                // across a crease fits its own plane, not ours (at a distance, planes differ by little
                // disparity, so the absolute bound alone would let a surface leak round corners).
                const double fit = cells_[nb].m.rms(plane);
                if (fit > cfg_.grow_rms_max_px || fit > cfg_.grow_rms_ratio * std::max(cells_[nb].rms, kNoiseFloorPx))
                    continue;
                cells_[nb].region = r;
                m.add(cells_[nb].m);
                cv::Vec3d refit;
                if (m.fit(refit)) plane = refit;
                queue_[tail++] = nb;
                ++members;
            }
        }
        region_cells_[r] = members;
        region_parent_[r] = r;
    }
    // Too small a surface is not one: its cells are left out.
    for (int c = 0; c < cells; ++c) {
        const int r = cells_[c].region;
        if (r >= 0 && region_cells_[r] < cfg_.min_plane_cells) cells_[c].region = -1;
    }
    // 3. Merge surfaces whose samples together still fit one plane, with normals that agree.
    const double cos_merge = std::cos(cfg_.merge_angle_deg * kPi / 180.0);
    const double s_px = s;  // a surface at least about three cells wide has a well-defined normal
    for (bool merged = true; merged;) {
        merged = false;
        for (int i = 0; i < region_count_; ++i) {
            if (region_cells_[i] < cfg_.min_plane_cells || find_root(region_parent_, i) != i) continue;
            for (int j = i + 1; j < region_count_; ++j) {
                if (region_cells_[j] < cfg_.min_plane_cells || find_root(region_parent_, j) != j) continue;
                cv::Vec3d pi, pj, pu;
                Moments u = region_moments_[i];
                u.add(region_moments_[j]);
                if (!region_moments_[i].fit(pi) || !region_moments_[j].fit(pj) || !u.fit(pu)) continue;
                // Each part fits the union's plane: by the RMS bound, and about as well as its own plane
                // (a small part beside a big one hardly moves the union's RMS, so the union's alone would
                // let a floor strip join the wall above it).
                const double fit_i = region_moments_[i].rms(pu), fit_j = region_moments_[j].rms(pu);
                const double own_i = std::max(region_moments_[i].rms(pi), kNoiseFloorPx);
                const double own_j = std::max(region_moments_[j].rms(pj), kNoiseFloorPx);
                if (std::max(fit_i, fit_j) > cfg_.merge_rms_max_px || fit_i > cfg_.grow_rms_ratio * own_i ||
                    fit_j > cfg_.grow_rms_ratio * own_j)
                    continue;
                // Normals are compared only where both are well defined: a strip of samples along a
                // line (a tiled floor's grout lines) has none, and joins the plane it lies in.
                const double wide = s_px;
                if (region_moments_[i].least_spread_px() >= wide && region_moments_[j].least_spread_px() >= wide &&
                    normal_of(pi).dot(normal_of(pj)) < cos_merge)
                    continue;
                region_parent_[j] = i;
                region_moments_[i] = u;
                region_cells_[i] += region_cells_[j];
                ++stats.merges;
                merged = true;
            }
        }
    }
    // 4. The surfaces, largest first, each fitted over its pixels.
    int roots = 0;
    for (int r = 0; r < region_count_; ++r)
        if (region_cells_[r] >= cfg_.min_plane_cells && find_root(region_parent_, r) == r) order_[roots++] = r;
    std::sort(order_, order_ + roots, [this](int a, int b) {
        return region_cells_[a] != region_cells_[b] ? region_cells_[a] > region_cells_[b] : a < b;
    });
    for (int k = 0; k < roots; ++k) {
        if (region_moments_[order_[k]].least_spread_px() < 0.5 * s_px / std::sqrt(12.0)) {  // samples along a line: no plane
            ++stats.strips;
            continue;
        }
        if (plane_count_ == cfg_.max_planes) {
            stats.overflow = roots - k;
            break;
        }
        fit_region(order_[k], disparity_x16, dense_px, confidence, stats);
    }
    for (int c = 0; c < cells; ++c)
        if (cells_[c].region >= 0) ++stats.cells_in_planes;
    stats.planes = plane_count_;
    return stats;
}

void PlaneSegmentation::fit_region(int region, const cv::Mat& disparity_x16, const cv::Mat& dense_px,
                                   const cv::Mat& confidence, PlaneStats& stats) {
    const int s = cfg_.cell_px;
    const double fb = geometry_.fx * geometry_.baseline_m;
    const double offset = geometry_.disparity_offset_px();
    int n = 0;
    int x0 = size_.width, y0 = size_.height, x1 = 0, y1 = 0, cell_count = 0;
    const int id = plane_count_ + 1;
    // The fit takes at most kFitSamples samples, evenly over the surface's (in scan order within each
    // cell): the IRLS's medians cost n log n, and a plane needs no more.
    const int stride = std::max(1, static_cast<int>(region_moments_[region].n / kFitSamples) + 1);
    int skip = 0;  // samples to pass over before the next taken (every stride-th, the first taken)
    const bool use_dense = cfg_.use_dense && !dense_px.empty() && !confidence.empty();
    const int confidence_min = cfg_.dense_confidence_min;
    for (int c = 0; c < cols_ * rows_; ++c) {
        if (cells_[c].region < 0 || find_root(region_parent_, cells_[c].region) != region) continue;
        ++cell_count;
        const int cx = c % cols_, cy = c / cols_;
        cell_planes_.at<std::uint8_t>(cy, cx) = static_cast<std::uint8_t>(id);
        const int xe = std::min(size_.width, (cx + 1) * s), ye = std::min(size_.height, (cy + 1) * s);
        x0 = std::min(x0, cx * s), y0 = std::min(y0, cy * s), x1 = std::max(x1, xe), y1 = std::max(y1, ye);
        for (int y = cy * s; y < ye; ++y) {
            const SampleRow samples = sample_row(disparity_x16, dense_px, confidence, use_dense, y);
            for (int x = cx * s; x < xe; ++x) {
                float disparity = 0;
                if (!samples.at(x, confidence_min, disparity)) continue;
                if (skip > 0) {
                    --skip;
                    continue;
                }
                skip = stride - 1;
                const float inverse = static_cast<float>((disparity + offset) / fb);
                if (!(inverse > 0)) continue;
                u_[n] = static_cast<float>(x), v_[n] = static_cast<float>(y), inverse_depth_[n] = inverse;
                ++n;
            }
        }
    }
    Plane plane;
    plane.cells = cell_count;
    plane.samples = n;
    plane.bbox = cv::Rect(x0, y0, std::max(0, x1 - x0), std::max(0, y1 - y0));
    cv::Vec3d disparity_plane;
    if (region_moments_[region].fit(disparity_plane)) plane.rms_px = region_moments_[region].rms(disparity_plane);
    bool ok = false;
    if (use_ransac_) {
        ok = ransac(n, plane);
    } else {
        plane.inverse = fitter_.fit(u_, v_, inverse_depth_, n, scratch_);
        if (plane.inverse.ok) {
            plane.camera = to_camera_plane(plane.inverse, geometry_);
            ok = plane.camera.d > 0;
        }
    }
    if (!ok) {  // degenerate samples: the cells stay unlabelled
        ++stats.fits_failed;
        for (int c = 0; c < cols_ * rows_; ++c)
            if (cell_planes_.at<std::uint8_t>(c / cols_, c % cols_) == id) cell_planes_.at<std::uint8_t>(c / cols_, c % cols_) = 0;
        return;
    }
    cv::Vec3d sum(0, 0, 0);
    for (int i = 0; i < n; ++i) {
        const double z = 1.0 / inverse_depth_[i];
        sum += cv::Vec3d((u_[i] - geometry_.cx) / geometry_.fx * z, (v_[i] - geometry_.cy) / geometry_.fy * z, z);
    }
    plane.centroid_m = sum / std::max(1, n);
    planes_[plane_count_++] = plane;
}

// 3-point RANSAC on the samples' 3D points, then least squares (the smallest principal axis) on the
// best hypothesis's inliers: the usual comparator of seed 000's IRLS fit.
bool PlaneSegmentation::ransac(int n, Plane& out) {
    if (n < std::max(3, cfg_.fit.min_samples)) return false;
    auto point = [this](int i) {
        const double z = 1.0 / inverse_depth_[i];
        return cv::Vec3d((u_[i] - geometry_.cx) / geometry_.fx * z, (v_[i] - geometry_.cy) / geometry_.fy * z, z);
    };
    rng_state_ = static_cast<std::uint64_t>(n) * 2654435761u;
    int best_inliers = 0;
    cv::Vec3d best_n;
    double best_d = 0;
    for (int it = 0; it < cfg_.ransac_iterations; ++it) {
        const cv::Vec3d a = point(static_cast<int>(next_random(rng_state_) % static_cast<std::uint64_t>(n)));
        const cv::Vec3d b = point(static_cast<int>(next_random(rng_state_) % static_cast<std::uint64_t>(n)));
        const cv::Vec3d c = point(static_cast<int>(next_random(rng_state_) % static_cast<std::uint64_t>(n)));
        cv::Vec3d normal = (b - a).cross(c - a);
        const double norm = cv::norm(normal);
        if (!(norm > 1e-12)) continue;
        normal /= norm;
        const double d = -normal.dot(a);
        int inliers = 0;
        for (int i = 0; i < n; ++i) inliers += std::abs(normal.dot(point(i)) + d) <= cfg_.ransac_threshold_m;
        if (inliers > best_inliers) best_inliers = inliers, best_n = normal, best_d = d;
    }
    if (best_inliers < 3) return false;
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
    int count = 0;
    for (int i = 0; i < n; ++i) {
        const cv::Vec3d p = point(i);
        if (std::abs(best_n.dot(p) + best_d) > cfg_.ransac_threshold_m) continue;
        const Eigen::Vector3d e(p[0], p[1], p[2]);
        mean += e;
        scatter += e * e.transpose();
        ++count;
    }
    mean /= count;
    scatter = scatter / count - mean * mean.transpose();
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(scatter);
    if (eig.info() != Eigen::Success) return false;
    Eigen::Vector3d normal = eig.eigenvectors().col(0);
    double d = -normal.dot(mean);
    if (d < 0) normal = -normal, d = -d;  // towards the camera
    if (!(d > 0)) return false;
    out.camera.n = cv::Vec3d(normal(0), normal(1), normal(2));
    out.camera.d = d;
    out.inverse = to_inverse_depth_plane(out.camera, geometry_);
    out.inverse.inliers = count;
    return true;
}

}  // namespace roomsense::algo
