#include "algo/room/room_model.hpp"

#include "algo/core/union_find.hpp"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>

namespace roomsense::algo {
namespace {

constexpr double kPi = 3.14159265358979323846;
double radians(double deg) { return deg * kPi / 180.0; }
double degrees(double rad) { return rad * 180.0 / kPi; }

// Confidence of a surface from its support: half at twice the least support, towards 1 above.
double support_confidence(int cells, double min_cells) {
    const double m = std::max(1.0, 2 * min_cells);
    return cells / (cells + m);
}

// A plane with normal n through point p, d from n.p + d = 0 (kept positive: n towards the camera).
CameraPlane through(const cv::Vec3d& n, const cv::Vec3d& p) {
    CameraPlane out{n, -n.dot(p)};
    if (out.d < 0) out.n = -out.n, out.d = -out.d;
    return out;
}

// Up where neither floor nor ceiling is seen: walls are vertical, so up is perpendicular to their
// normals: the least principal axis of the normals when two directions are seen, else the nominal up
// made perpendicular to the one direction.
// `directions`: how many wall directions fixed it (0, 1: the only one's normal in `only_normal`, 2).
cv::Vec3d up_from_walls(const Plane* planes, int plane_count, double min_cells, const cv::Vec3d& nominal_up,
                        double tilt_max_deg, int& directions, cv::Vec3d& only_normal) {
    directions = 0;
    const double sin_vertical = std::sin(radians(tilt_max_deg));
    Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
    for (int i = 0; i < plane_count; ++i) {
        const Plane& p = planes[i];
        if (p.cells < min_cells || std::abs(p.camera.n.dot(nominal_up)) > sin_vertical) continue;
        const Eigen::Vector3d n(p.camera.n[0], p.camera.n[1], p.camera.n[2]);
        scatter += p.cells * n * n.transpose();
    }
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(scatter);
    if (eig.info() != Eigen::Success || !(eig.eigenvalues()(2) > 0)) return nominal_up;
    const Eigen::Vector3d& least = eig.eigenvectors().col(0);
    cv::Vec3d up;
    if (eig.eigenvalues()(1) > 0.05 * eig.eigenvalues()(2)) {
        up = cv::Vec3d(least(0), least(1), least(2));
        directions = 2;
    } else {
        const Eigen::Vector3d& only = eig.eigenvectors().col(2);
        only_normal = cv::Vec3d(only(0), only(1), only(2));
        up = nominal_up - only_normal * only_normal.dot(nominal_up);
        directions = 1;
    }
    const double norm = cv::norm(up);
    if (!(norm > 1e-9)) {
        directions = 0;
        return nominal_up;
    }
    up /= norm;
    return up.dot(nominal_up) < 0 ? -up : up;
}

// A contact this near the view's edge (the image's, or the rectified image's black border) is where the
// view ends: the block matcher leaves half its window (up to 10 rows) without depth there, and the
// points are sampled every few rows.
constexpr float kEdgeRows = 12;
constexpr int kRunsPerRow = 32;        // a row's runs of one box surface (the box has 6; rounding adds a few)
constexpr std::uint8_t kUnmeasured = 0x80;  // label()'s mark, till its second pass, of pixels the box alone labels
constexpr std::uint8_t kInFront = 0x40;     // ... and of measured pixels in front of the surface (the low bits)
constexpr int kContactWeight = 4;       // a contact point stands for a short line of its surface
constexpr int kMinFeet = 5;             // contact points that make a line of a wall's foot, not a point
constexpr int kPastEndMin = 10;         // points of the walls beside seen past a candidate's end: it is no wall
constexpr int kCornerTries = 3;         // candidates asked per direction
constexpr int kSweepPoints = 35000;     // measured points the sweeps look at, about
constexpr int kHeadingPoints = 3000;    // the measured points that decide the heading, at most
constexpr int kMinHeadingPoints = 50;   // fewer: no heading, no walls

// Confidence of a swept surface from its span: half at twice the least span.
double span_confidence(double span, double min_span) { return span / (span + std::max(1e-6, 2 * min_span)); }

}  // namespace

RoomBuilder::RoomBuilder(const RoomConfig& cfg, cv::Size size, Arena& arena) : cfg_(cfg), size_(size) {
    check_keys(cfg, "room");
    // Every step-th pixel of every step-th row (every second at least): about kSweepPoints points.
    step_ = std::max(2, static_cast<int>(std::lround(std::sqrt(static_cast<double>(size.area()) / kSweepPoints))));
    const auto points = static_cast<std::size_t>(((size.width + step_ - 1) / step_) * ((size.height + step_ - 1) / step_));
    x_ = arena.scratch_array<float>(points, "room sweep points x");
    y_ = arena.scratch_array<float>(points, "room sweep points y");
    z_ = arena.scratch_array<float>(points, "room sweep points z");
    slot_ = arena.scratch_array<std::uint8_t>(points, "room sweep point slots");
    column_ = arena.scratch_array<std::uint16_t>(points, "room sweep point columns");
    row_ = arena.scratch_array<float>(points, "room sweep point rows");
    s_ = arena.scratch_array<double>(points, "room sweep point distances");
    on_ = arena.scratch_array<std::uint8_t>(points, "room sweep point on floor or ceiling");
    plane_of_ = arena.scratch_array<std::uint8_t>(points, "room sweep point planes");
    wall_like_ = arena.scratch_array<bool>(points, "room sweep point wall-like");
    tally_ = arena.array<RegionTally>(kRegionIds, "room labels: per colour region tallies");
    std::fill(tally_, tally_ + kRegionIds, RegionTally{});
    patch_ = arena.scratch_array<std::int32_t>(kRegionIds, "room labels: patches of regions");
    on_wall_ = arena.array<std::uint8_t>(kRegionIds, "room labels: regions on a wall");
    plain_ = arena.scratch_array<std::uint8_t>(kRegionIds, "room labels: regions not wall-like");
    std::fill(on_wall_, on_wall_ + kRegionIds, std::uint8_t{0});
    columns_ = (size.width + step_ - 1) / step_;
    column_point_ = arena.scratch_array<int>(static_cast<std::size_t>(columns_), "room contact per column");
    contact_ = arena.scratch_array<int>(static_cast<std::size_t>(2 * columns_), "room contact points");
    floor_contact_ = arena.scratch_array<int>(static_cast<std::size_t>(columns_), "room floor contact per column");
    view_top_ = arena.scratch_array<float>(static_cast<std::size_t>(columns_), "room view top per column");
    view_bottom_ = arena.scratch_array<float>(static_cast<std::size_t>(columns_), "room view bottom per column");
    wall_like_to_ = arena.scratch_array<float>(static_cast<std::size_t>(columns_), "room wall-like run per column");
    const auto heading = static_cast<std::size_t>(kHeadingPoints + 2 * columns_);
    heading_h1_ = arena.scratch_array<float>(heading, "room heading points e1");
    heading_h2_ = arena.scratch_array<float>(heading, "room heading points e2");
    heading_w_ = arena.scratch_array<int>(heading, "room heading point weights");
    heading_bin_ = arena.scratch_array<int>(heading, "room heading point bins");
    counts_ = arena.scratch_array<int>(2 * kBins, "room sweep counts");
    extent_bins_ = arena.scratch_array<int>(kBins, "room sweep extents");
    sums_ = arena.scratch_array<double>(2 * kBins, "room sweep sums");
    masks_ = arena.scratch_array<std::uint64_t>(2 * kBins, "room sweep spans");
}

void RoomBuilder::gather(const cv::Mat& depth_mm, const RectifiedGeometry& g, const cv::Mat& plane_cells, int cell_px,
                         const cv::Mat& wall_mask, const cv::Mat& gray) {
    points_ = 0;
    int max_id = 0;
    for (int y = 0; y < depth_mm.rows; y += step_) {
        const auto* depth = depth_mm.ptr<std::uint16_t>(y);
        const auto* wall = wall_mask.empty() ? nullptr : wall_mask.ptr<std::uint8_t>(y);
        const auto* cells = plane_cells.empty() ? nullptr : plane_cells.ptr<std::uint8_t>(y / cell_px);
        const double ry = (y - g.cy) / g.fy;
        for (int x = 0; x < depth_mm.cols; x += step_) {
            if (depth[x] == 0) continue;
            const double z = depth[x] * 1e-3;
            x_[points_] = static_cast<float>((x - g.cx) / g.fx * z);
            y_[points_] = static_cast<float>(ry * z);
            z_[points_] = static_cast<float>(z);
            slot_[points_] = static_cast<std::uint8_t>(x * kSlots / depth_mm.cols);
            wall_like_[points_] = wall == nullptr || wall[x] != 0;
            const std::uint8_t id = cells == nullptr ? std::uint8_t{0} : cells[x / cell_px];
            plane_of_[points_] = id;
            max_id = std::max(max_id, static_cast<int>(id));
            on_[points_] = 0;
            column_[points_] = static_cast<std::uint16_t>(x / step_);
            row_[points_] = static_cast<float>(y);
            ++points_;
        }
    }
    max_plane_id_ = max_id;
    // Per sampled column, the view's first and last rows: the rectified image is black (0) where no
    // source pixel maps.
    for (int c = 0; c < columns_; ++c) {
        int top = 0, bottom = depth_mm.rows - 1;
        if (!gray.empty()) {
            const int x = c * step_;
            while (top < bottom && gray.at<std::uint8_t>(top, x) == 0) ++top;
            while (bottom > top && gray.at<std::uint8_t>(bottom, x) == 0) --bottom;
        }
        view_top_[c] = static_cast<float>(top);
        view_bottom_[c] = static_cast<float>(bottom);
    }
    // Per sampled column, how far down from the image's top tenth a wall-like surface without depth runs
    // (holes of a few rows, texture's or the matcher's noise, do not end it): a matte wall measured only
    // at its foot is that tall. A surface measured above (the wall behind a bed's side) ends the run.
    fy_ = g.fy;
    constexpr int kHoleRows = 8;
    for (int c = 0; c < columns_; ++c) {
        wall_like_to_[c] = -1;
        if (wall_mask.empty()) continue;
        const int x = c * step_;
        int y = std::max(static_cast<int>(view_top_[c]), static_cast<int>(0.1 * wall_mask.rows)), last = -1, hole = 0;
        for (; y < wall_mask.rows && hole <= kHoleRows; ++y) {
            if (wall_mask.at<std::uint8_t>(y, x) != 0 && depth_mm.at<std::uint16_t>(y, x) == 0) last = y, hole = 0;
            else if (last >= 0) ++hole;
            else break;
        }
        wall_like_to_[c] = static_cast<float>(last);
    }
}

void RoomBuilder::mark_on(const CameraPlane& plane, std::uint8_t bit) {
    // A point is on a surface within the labels' tolerance at its depth.
    for (int i = 0; i < points_; ++i) {
        const cv::Vec3d p(x_[i], y_[i], z_[i]);
        const double tolerance = std::max(cfg_.label_tolerance_m, cfg_.label_tolerance_rel * p[2]);
        on_[i] = static_cast<std::uint8_t>(std::abs(plane.n.dot(p) + plane.d) < tolerance ? on_[i] | bit : on_[i] & ~bit);
    }
}

bool RoomBuilder::looks_like_wall(double d, double half_window) const {
    // Seed 000 ranks wall candidates by texture too: a wall is mostly the low-texture wall-like mask;
    // cabinet fronts, shelves and sofas are not.
    if (cfg_.wall_like_min <= 0) return true;
    int in_window = 0, wall_like = 0;
    for (int i = 0; i < points_; ++i) {
        if (std::abs(s_[i] - d) > half_window) continue;
        ++in_window;
        wall_like += wall_like_[i];
    }
    return in_window > 0 && wall_like >= cfg_.wall_like_min * in_window;
}

bool RoomBuilder::stands_tall(double d, double half_window, const CameraPlane& floor, const int* contacts,
                              int contact_count) const {
    // A wall rises from the floor to the ceiling; clutter (a cabinet, a sofa's back) stops lower. Its
    // points reach wall_min_height_m above the floor, or the top tenth of the image (a wall seen from
    // near, whose top is out of view).
    // Counted as a share of the plane's points: another surface's points crossing the plane (a far wall
    // seen past a cabinet's top) are a few.
    const float top_row = static_cast<float>(0.1 * size_.height);
    int in_window = 0, tall = 0;
    for (int i = 0; i < points_; ++i) {
        if (std::abs(s_[i] - d) > half_window) continue;
        ++in_window;
        const cv::Vec3d p(x_[i], y_[i], z_[i]);
        tall += floor.n.dot(p) + floor.d >= cfg_.wall_min_height_m || row_[i] <= top_row;
    }
    if (tall > 0 && tall >= cfg_.wall_tall_share_min * in_window) return true;
    // Or its foot: the contact points (the floor's last measured point in a column) in the window, most
    // of them under a wall-like surface without depth that runs from the top tenth down to the foot. A
    // few contacts of another wall's foot crossing the plane are not most.
    int feet = 0, under_wall = 0;
    for (int e = 0; cfg_.wall_foot_max_m > 0 && e < contact_count; ++e) {
        const int i = contacts[e];
        if (std::abs(s_[i] - d) > half_window) continue;
        ++feet;
        const double foot_rows = fy_ * cfg_.wall_foot_max_m / std::max(0.1f, z_[i]);
        const float run_to = wall_like_to_[column_[i]];
        under_wall += run_to >= 0 && run_to >= row_[i] - foot_rows;
    }
    return under_wall >= kMinFeet && 2 * under_wall > feet;
}

double RoomBuilder::window_m(double d) const { return std::max(cfg_.sweep_window_m, cfg_.sweep_window_rel * d); }

void RoomBuilder::distances_along(const cv::Vec3d& n) {
    const double n0 = n[0], n1 = n[1], n2 = n[2];
    for (int i = 0; i < points_; ++i) {
        const double x = x_[i], y = y_[i], z = z_[i];
        s_[i] = -(n0 * x + n1 * y + n2 * z);  // on a plane facing n at distance d: s = d
    }
}

double RoomBuilder::extent_along(const cv::Vec3d& along, double d, double half_window, std::uint8_t skip_bits,
                                 const int* extra, int extra_count) const {
    double lo = 0, hi = 0;
    return extent_interval(along, d, half_window, skip_bits, extra, extra_count, lo, hi) ? hi - lo : 0.0;
}

bool RoomBuilder::extent_interval(const cv::Vec3d& along, double d, double half_window, std::uint8_t skip_bits,
                                  const int* extra, int extra_count, double& lo, double& hi) const {
    // Bins of 2 kBinM over -12..12 m: a percentile to a few centimetres without sorting.
    constexpr double kExtentBinM = 2 * kBinM;
    std::fill(extent_bins_, extent_bins_ + kBins, 0);
    int total = 0;
    auto add = [&](int i, int weight) {
        if (std::abs(s_[i] - d) > half_window) return;
        const double a = along[0] * x_[i] + along[1] * y_[i] + along[2] * z_[i];
        const int b = std::clamp(static_cast<int>(std::floor(a / kExtentBinM)) + kBins / 2, 0, kBins - 1);
        extent_bins_[b] += weight;
        total += weight;
    };
    for (int i = 0; i < points_; ++i)
        if ((on_[i] & skip_bits) == 0) add(i, 1);
    for (int e = 0; e < extra_count; ++e) add(extra[e], kContactWeight);
    if (total == 0) return false;
    const int low = total / 20, high = total - 1 - total / 20;  // the 5th and 95th percentile's ranks
    int first = -1, last = -1, seen = 0;
    for (int b = 0; b < kBins && last < 0; ++b) {
        seen += extent_bins_[b];
        if (first < 0 && seen > low) first = b;
        if (seen > high) last = b;
    }
    lo = (first - kBins / 2) * kExtentBinM, hi = (last - kBins / 2) * kExtentBinM;
    return true;
}

int RoomBuilder::seen_past_end(double d, const cv::Vec3d& along, double lo, double hi, const CameraPlane& beside,
                               double half_beside, std::uint8_t skip_bits) const {
    // A point X beyond the candidate's plane (facing n at distance d; s_ = -n.X) is seen through it where
    // its ray meets it: at X d / s.
    constexpr double kEndMarginM = 0.1;  // the extent's percentiles leave a little of the wall out
    // Only past the end away from the corner with the wall beside: between the candidate's points and that
    // corner may be an opening (a boundary at the room's corner), and through it the wall beside goes on.
    // The directions are the Manhattan frame's, so `along` is the beside wall's normal or its opposite.
    const double corner = -along.dot(beside.n) * beside.d;
    const bool corner_high = corner > 0.5 * (lo + hi);  // the corner at the candidate's high end
    int past = 0, before = 0;
    for (int i = 0; i < points_; ++i) {
        if ((on_[i] & skip_bits) != 0) continue;
        const cv::Vec3d p(x_[i], y_[i], z_[i]);
        if (std::abs(beside.n.dot(p) + beside.d) > half_beside) continue;
        const double s = s_[i];
        const double margin = std::max(cfg_.corner_margin_m, cfg_.label_tolerance_rel * p[2]);
        before += s < d - margin;
        if (s <= d + margin) continue;
        const double a = along.dot(p) * d / s;
        past += corner_high ? a < lo - kEndMarginM : a > hi + kEndMarginM;
    }
    // The wall beside crosses the candidate's plane: seen on both sides of it (all of it beyond is a
    // surface seen through an opening, which says nothing of the candidate).
    return before >= kPastEndMin ? past : 0;
}

void RoomBuilder::slanted_planes(const cv::Vec3d& n, const Plane* planes, bool slanted[256]) const {
    const double cos_level = std::cos(radians(cfg_.floor_tilt_max_deg));
    slanted[0] = false;
    for (int id = 1; id <= max_plane_id_; ++id) slanted[id] = std::abs(planes[id - 1].camera.n.dot(n)) < cos_level;
}

bool RoomBuilder::mostly_on_slanted_planes(const cv::Vec3d& n, double d, double half_window, const Plane* planes) const {
    // A floor (or ceiling) is not made of a wall's points: the lowest points of a wall seen from near
    // gather at one height too. Most of a horizontal surface's points are on no plane or a level one.
    // In the floor's sweep along a measured up (slanted_at_edge_only_), a steep plane's points count only
    // at the view's bottom edge, where the wall runs on out of view: furniture standing on a floor seen
    // in a far strip between it has its lowest points on the floor, inside the view, many beside its own.
    bool slanted_plane[256];
    slanted_planes(n, planes, slanted_plane);
    int in_window = 0, slanted = 0;
    for (int i = 0; i < points_; ++i) {
        if (std::abs(s_[i] - d) > half_window) continue;
        ++in_window;
        const bool at_edge = row_[i] > view_bottom_[column_[i]] - kEdgeRows;
        slanted += slanted_plane[plane_of_[i]] && (!slanted_at_edge_only_ || at_edge);
    }
    return 2 * slanted > in_window;
}

cv::Vec3d RoomBuilder::level_up(const cv::Vec3d& base_up, const Plane* planes, const cv::Vec3d* wall_normal) {
    // A few thousand of the points below the camera, but none on a plane too steep for a floor: a wall's
    // many points would gather best where up leans towards the wall's normal.
    bool steep[256];
    slanted_planes(base_up, planes, steep);
    const int stride = std::max(1, points_ / kHeadingPoints);
    int* sample = heading_bin_;
    int count = 0;
    for (int i = 0; i < points_ && count < kHeadingPoints; i += stride)
        if (!steep[plane_of_[i]] && base_up.dot(cv::Vec3d(x_[i], y_[i], z_[i])) < 0) sample[count++] = i;
    if (count < kMinHeadingPoints) return base_up;
    // The tilts: about the wall's normal only (up stays in the wall's plane), else towards the optical
    // axis (pitch) and the image's x (roll).
    cv::Vec3d tilt1, tilt2(0, 0, 0);
    if (wall_normal != nullptr) {
        tilt1 = wall_normal->cross(base_up);
    } else {  // towards the optical axis; towards the image's y where up is the optical axis (looking down)
        const cv::Vec3d towards = std::abs(base_up[2]) < 0.9 ? cv::Vec3d(0, 0, 1) : cv::Vec3d(0, 1, 0);
        tilt1 = towards - base_up * base_up.dot(towards);
        tilt2 = base_up.cross(tilt1 / cv::norm(tilt1));
    }
    tilt1 /= cv::norm(tilt1);
    auto up_at = [&](double a_deg, double b_deg) {
        const cv::Vec3d u = base_up + std::tan(radians(a_deg)) * tilt1 + std::tan(radians(b_deg)) * tilt2;
        return u / cv::norm(u);
    };
    // How well the points gather into heights along u: the sum of squared counts of 2 cm bins.
    int* bins = counts_;
    auto gathered = [&](const cv::Vec3d& u) {
        std::fill(bins, bins + kBins, 0);
        const float u0 = static_cast<float>(u[0] / kBinM), u1 = static_cast<float>(u[1] / kBinM),
                    u2 = static_cast<float>(u[2] / kBinM);
        for (int k = 0; k < count; ++k) {
            const int i = sample[k];
            const int b = static_cast<int>(-(u0 * x_[i] + u1 * y_[i] + u2 * z_[i]));
            if (b >= 0 && b < kBins) ++bins[b];
        }
        double total = 0;
        for (int b = 0; b < kBins; ++b) total += static_cast<double>(bins[b]) * bins[b];
        return total;
    };
    // Coarse (4 degrees over the tilt range), then 1 degree, then a quarter, each around the best.
    const double range = cfg_.floor_tilt_max_deg;
    double best_pitch = 0, best_roll = 0, best = gathered(base_up);
    const double roll_scale = wall_normal != nullptr ? 0.0 : 1.0;  // one tilt only
    for (const double step : {4.0, 1.0, 0.25}) {
        const double reach = step == 4.0 ? range : 3 * step;
        const double centre_pitch = best_pitch, centre_roll = best_roll;
        for (double dp = -reach; dp <= reach + 1e-9; dp += step)
            for (double dr = -reach * roll_scale; dr <= reach * roll_scale + 1e-9; dr += step) {
                const double pitch = centre_pitch + dp, roll = centre_roll + dr;
                if (pitch * pitch + roll * roll > range * range) continue;
                const double g = gathered(up_at(pitch, roll));
                if (g > best) best = g, best_pitch = pitch, best_roll = roll;
            }
    }
    return up_at(best_pitch, best_roll);
}

RoomBuilder::Sweep RoomBuilder::sweep(const cv::Vec3d& n, std::uint8_t skip_bits, const int* extra,
                                      int extra_count, const CameraPlane* floor, const Plane* planes,
                                      const cv::Vec3d* along, double min_d) {
    int* counts = counts_;
    double* sums = sums_;
    std::uint64_t* masks = masks_;
    std::fill(counts, counts + kBins, 0);
    std::fill(sums, sums + kBins, 0.0);
    std::fill(masks, masks + kBins, 0ull);
    // Every point's distance along n, once: the candidates' tests below read it.
    distances_along(n);
    for (int i = 0; i < points_; ++i) {
        if ((on_[i] & skip_bits) != 0) continue;
        const double s = s_[i];
        const int b = static_cast<int>(s / kBinM);
        if (s <= 0 || b >= kBins) continue;
        ++counts[b];
        sums[b] += s;
        masks[b] |= 1ull << slot_[i];
    }
    // Contact points stand for a line of the surface: they weigh as a few points each.
    for (int e = 0; e < extra_count; ++e) {
        const int i = extra[e];
        const double s = s_[i];
        const int b = static_cast<int>(s / kBinM);
        if (s <= 0 || b >= kBins) continue;
        counts[b] += kContactWeight;
        sums[b] += kContactWeight * s;
        masks[b] |= 1ull << slot_[i];
    }
    // Windowed over the depth error at each distance: points, their sum, their columns.
    int* window_counts = counts_ + kBins;
    double* window_sums = sums_ + kBins;
    std::uint64_t* window_masks = masks_ + kBins;
    for (int b = 0; b < kBins; ++b) {
        const double s = (b + 0.5) * kBinM;
        const int half = std::max(1, static_cast<int>(std::lround(window_m(s) / kBinM)));
        int c = 0;
        double sum = 0;
        std::uint64_t mask = 0;
        for (int j = std::max(0, b - half); j <= std::min(kBins - 1, b + half); ++j) c += counts[j], sum += sums[j], mask |= masks[j];
        window_counts[b] = c, window_sums[b] = sum, window_masks[b] = mask;
    }
    // Peaks of the windowed count; the farthest whose span is near the widest's.
    auto span_of = [](std::uint64_t mask) { return static_cast<double>(__builtin_popcountll(mask)) / kSlots; };
    double widest = 0;
    for (int b = 1; b + 1 < kBins; ++b)
        if (window_counts[b] > 0 && window_counts[b] >= window_counts[b - 1] &&
            window_counts[b] > window_counts[b + 1] && window_sums[b] / window_counts[b] >= min_d)
            widest = std::max(widest, span_of(window_masks[b]));
    Sweep out;
    if (widest < cfg_.min_span) return out;
    for (int b = kBins - 2; b >= 1; --b) {  // the farthest first
        if (!(window_counts[b] > 0 && window_counts[b] >= window_counts[b - 1] && window_counts[b] > window_counts[b + 1]))
            continue;
        if (window_sums[b] / window_counts[b] < min_d) break;  // and the nearer ones
        const double span = span_of(window_masks[b]);
        if (span < cfg_.min_span || span < cfg_.span_ratio * widest) continue;
        const double d = window_sums[b] / window_counts[b];
        const double half = window_m(d);
        // A surface facing the sweep gathers its points into a peak; a surface seen edge-on (a wall in
        // the floor's sweep) spreads them evenly: a peak stands at least twice as high as three windows off.
        const int away = 3 * static_cast<int>(std::lround(half / kBinM)) + 1;
        if (window_counts[b] < cfg_.sweep_prominence * std::max(window_counts[std::max(0, b - away)],
                                                      window_counts[std::min(kBins - 1, b + away)]))
            continue;
        if (floor != nullptr && (!stands_tall(d, half, *floor, extra, extra_count) || !looks_like_wall(d, half))) continue;
        if (planes != nullptr && mostly_on_slanted_planes(n, d, half, planes)) continue;
        if (along != nullptr && extent_along(*along, d, half, skip_bits, extra, extra_count) < cfg_.wall_min_width_m)
            continue;
        out.d = d;
        out.points = window_counts[b];
        out.span = span;
        break;
    }
    return out;
}

double RoomBuilder::share_beyond(double d, std::uint8_t skip_bits) const {
    // Farther than the surface's window and than the depth's own error at the point's depth (the labels'
    // tolerance): a far crease's points scatter by more than the window.
    const double half = window_m(d);
    int total = 0, beyond = 0;
    for (int i = 0; i < points_; ++i) {
        if ((on_[i] & skip_bits) != 0 || s_[i] <= 0) continue;
        ++total;
        const double tolerance = std::max({half, cfg_.label_tolerance_m, cfg_.label_tolerance_rel * z_[i]});
        beyond += s_[i] > d + tolerance;
    }
    return static_cast<double>(beyond) / std::max(1, total);
}

RoomModel RoomBuilder::build(const Plane* planes, int plane_count, const cv::Mat& plane_cells, int cell_px,
                              const cv::Mat& depth_mm, const cv::Mat& wall_mask, const RectifiedGeometry& g,
                              const cv::Mat& gray) {
    const int cells_total = plane_cells.rows * plane_cells.cols;
    RoomModel room;
    gather(depth_mm, g, plane_cells, cell_px, wall_mask, gray);
    const double min_cells = std::max(1.0, cfg_.min_support_fraction * cells_total);
    const double cos_tilt = std::cos(radians(cfg_.floor_tilt_max_deg));
    const double pitch = radians(cfg_.nominal_pitch_deg);
    const cv::Vec3d nominal_up(0, -std::cos(pitch), std::sin(pitch));  // y is down; looking up tilts up to +z
    // Floor: the lowest (farthest) near-horizontal plane below the camera; a table top is nearer.
    for (int i = 0; i < plane_count; ++i) {
        const Plane& p = planes[i];
        if (p.cells < min_cells || p.camera.n.dot(nominal_up) < cos_tilt || p.camera.d > cfg_.camera_height_max_m)
            continue;
        if (!room.has_floor || p.camera.d > room.floor.plane.d) {
            room.has_floor = true;
            room.floor = RoomSurface{p.camera, i, p.cells, support_confidence(p.cells, min_cells)};
        }
    }
    // Up: the floor's normal; else the ceiling's (below); else the nominal pitch.
    room.up = room.has_floor ? room.floor.plane.n : nominal_up;
    room.up_measured = room.has_floor;
    // Ceiling: the farthest near-horizontal plane above the camera, facing down, and a room's height above
    // the floor (a lower one is a shelf, a table's underside, a cabinet's top).
    const double cos_parallel = std::cos(radians(room.has_floor ? cfg_.manhattan_tol_deg : cfg_.floor_tilt_max_deg));
    for (int i = 0; i < plane_count; ++i) {
        const Plane& p = planes[i];
        if (p.cells < min_cells || -p.camera.n.dot(room.up) < cos_parallel) continue;
        if (room.has_floor && room.floor.plane.d + p.camera.d < cfg_.room_height_min_m) continue;
        if (!room.has_ceiling || p.camera.d > room.ceiling.plane.d) {
            room.has_ceiling = true;
            room.ceiling = RoomSurface{p.camera, i, p.cells, support_confidence(p.cells, min_cells)};
        }
    }
    if (room.has_ceiling) {
        if (!room.has_floor) {
            room.up = -room.ceiling.plane.n;
            room.up_measured = true;
        } else {  // parallel to the floor (the cuboid), through its own points
            room.ceiling.plane = through(-room.up, planes[room.ceiling.source_plane].centroid_m);
        }
    }
    // Floor where no plane gave it (a floor seen only along its tiles' grout lines, at its skirting): the
    // farthest well-spanned surface along up. Where no floor or ceiling plane measured up, up is the
    // direction in the camera's tilt range along which the points below the camera gather best.
    // A swept floor: a level surface no farther below than a camera stands, with (nearly) nothing below it.
    const auto level_below = [&](const Sweep& f) { return f.d > 0 && f.d <= cfg_.camera_height_max_m; };
    const auto floor_at = [&](const Sweep& f) {
        return level_below(f) && share_beyond(f.d, 0) <= cfg_.beyond_share_max;
    };
    const auto take_floor = [&](const cv::Vec3d& n, const Sweep& f) {
        room.has_floor = true;
        room.floor = RoomSurface{CameraPlane{n, f.d}, -1, f.points, span_confidence(f.span, cfg_.min_span)};
    };
    if (!room.up_measured) {
        // Up from the walls where two directions of them fix it; else (one direction leaves the tilt about
        // its normal free, none both tilts) where the low points gather best within the camera's tilt range.
        int directions = 0;
        cv::Vec3d only_normal;
        room.up = up_from_walls(planes, plane_count, min_cells, nominal_up, cfg_.floor_tilt_max_deg, directions, only_normal);
        cv::Vec3d level = directions < 2 ? level_up(room.up, planes, directions == 1 ? &only_normal : nullptr) : room.up;
        Sweep f = sweep(level, 0, nullptr, 0, nullptr, planes);
        // The walls' up is only as good as the walls: furniture's faces taken for them tilt it, and then
        // the floor's points spread below any level surface. Where the walls chose up and no floor stands
        // on it, the low points choose within the camera's tilt range, as where no wall is seen.
        if (directions > 0 && !floor_at(f)) {
            const cv::Vec3d free_level = level_up(nominal_up, planes, nullptr);
            const Sweep free_floor = sweep(free_level, 0, nullptr, 0, nullptr, planes);
            if (floor_at(free_floor)) level = free_level, f = free_floor;
        }
        // Nothing is below a floor but outliers: a surface with more below it is a bed's or a table's top,
        // level all the same: up is its normal. Without any, up stays the walls', unmeasured.
        if (level_below(f)) {
            room.up = level;
            room.up_measured = true;
            if (floor_at(f)) take_floor(level, f);
        }
    } else if (!room.has_floor) {
        const Sweep f = sweep(room.up, 0, nullptr, 0, nullptr, planes);
        if (floor_at(f)) take_floor(room.up, f);
    }
    // Ceiling where no plane gave it (seen only at its creases): the farthest well-spanned surface down.
    // Where nothing measured up, down is searched for as up was, among the points above the camera.
    if (!room.has_ceiling) {
        if (room.has_floor) mark_on(room.floor.plane, kOnFloor);
        // The walls' top edge in each column (the highest point off the floor, where it is not the
        // view's edge: there the wall goes on out of view) is where a matte ceiling meets them: its
        // contact line. Nothing is above a ceiling: a peak with points beyond it is a shelf or a cupboard's top.
        constexpr int kUndecided = -1, kAtTheEdge = -2;
        std::fill(column_point_, column_point_ + columns_, kUndecided);
        for (int i = 0; i < points_; ++i) {  // rows run downwards: a column's first point is its highest
            if (column_point_[column_[i]] != kUndecided) continue;
            const cv::Vec3d p(x_[i], y_[i], z_[i]);
            const double tolerance = std::max(cfg_.label_tolerance_m, cfg_.label_tolerance_rel * p[2]);
            if (!room.has_floor || room.floor.plane.n.dot(p) + room.floor.plane.d > tolerance)
                column_point_[column_[i]] = row_[i] < view_top_[column_[i]] + kEdgeRows ? kAtTheEdge : i;
        }
        int tops = 0;
        for (int c = 0; c < columns_; ++c)
            if (column_point_[c] >= 0) contact_[tops++] = column_point_[c];
        const cv::Vec3d down = room.up_measured ? -room.up : level_up(-room.up, planes, nullptr);
        const Sweep c = sweep(down, room.has_floor ? kOnFloor : std::uint8_t{0}, contact_, tops, nullptr, planes);
        if (c.d > 0 && share_beyond(c.d, room.has_floor ? kOnFloor : std::uint8_t{0}) <= cfg_.beyond_share_max &&
            (!room.has_floor || room.floor.plane.d + c.d >= cfg_.room_height_min_m)) {
            room.has_ceiling = true;
            room.ceiling = RoomSurface{CameraPlane{down, c.d}, -1, c.points, span_confidence(c.span, cfg_.min_span)};
            if (!room.up_measured) {
                room.up = -down, room.up_measured = true;
                // The ceiling's up places a floor the walls' could not: a floor seen far off in a strip
                // between furniture gathers its few points along the true up, and the furniture standing
                // on it is no wall's foot seen from near (that runs on out of the view's bottom edge).
                if (cfg_.floor_from_ceiling) {
                    slanted_at_edge_only_ = true;
                    const Sweep f = sweep(room.up, 0, nullptr, 0, nullptr, planes);
                    slanted_at_edge_only_ = false;
                    if (floor_at(f) && f.d + c.d >= cfg_.room_height_min_m) take_floor(room.up, f);
                }
            }
        }
    }
    const cv::Vec3d up = room.up;
    // Per direction, the wall: the farthest well-spanned surface facing it among the measured points
    // (convexity: what stands in front is clutter), the floor and ceiling's points left out.
    CameraPlane skip[2];
    std::uint8_t skip_bit[2] = {};
    int skips = 0;
    if (room.has_floor) skip_bit[skips] = kOnFloor, skip[skips++] = room.floor.plane;
    if (room.has_ceiling) skip_bit[skips] = kOnCeiling, skip[skips++] = room.ceiling.plane;
    std::uint8_t skip_bits = 0;
    for (int k = 0; k < skips; ++k) {
        mark_on(skip[k], skip_bit[k]);
        skip_bits = static_cast<std::uint8_t>(skip_bits | skip_bit[k]);
    }
    // The floor's far edge in each column (and the ceiling's near one) is where a wall stands on it:
    // these points place a matte wall that has no measured point of its own (its contact lines).
    int contacts = 0;
    std::fill(floor_contact_, floor_contact_ + columns_, -1);
    for (int k = 0; k < skips; ++k) {
        const bool is_floor = room.has_floor && k == 0;
        std::fill(column_point_, column_point_ + columns_, -1);
        for (int i = 0; i < points_; ++i) {
            if ((on_[i] & skip_bit[k]) == 0) continue;
            // rows run downwards: the floor's first point in a column is its farthest, the ceiling's last
            if (!is_floor || column_point_[column_[i]] < 0) column_point_[column_[i]] = i;
        }
        // A floor that runs out of the image at its top edge (a ceiling at its bottom) meets no wall there.
        for (int c = 0; c < columns_; ++c) {
            const int i = column_point_[c];
            if (i < 0) continue;
            if (is_floor ? row_[i] < view_top_[c] + kEdgeRows : row_[i] > view_bottom_[c] - kEdgeRows) {
                column_point_[c] = -1;
                continue;
            }
            contact_[contacts++] = i;
        }
        if (is_floor) std::copy(column_point_, column_point_ + columns_, floor_contact_);
    }
    // The Manhattan frame: the mode of the vertical planes' headings modulo 90 degrees (votes weighted
    // by support; furniture standing askew does not pull it), refined by the mean of those near it.
    cv::Vec3d e1 = cv::Vec3d(1, 0, 0) - up * up[0];
    e1 /= cv::norm(e1);
    const cv::Vec3d e2 = up.cross(e1);
    const double sin_horizontal = std::sin(radians(cfg_.horizontal_tol_deg));
    double votes[90] = {};
    bool have_walls = false;  // a vertical plane fixes the frame's heading
    auto heading = [&](const Plane& p) {  // in [0, 90) degrees
        const double a = degrees(std::atan2(p.camera.n.dot(e2), p.camera.n.dot(e1)));
        return std::fmod(std::fmod(a, 90.0) + 90.0, 90.0);
    };
    auto vertical = [&](const Plane& p) { return p.cells >= min_cells && std::abs(p.camera.n.dot(up)) <= sin_horizontal; };
    for (int i = 0; i < plane_count; ++i) {
        if (!vertical(planes[i])) continue;
        have_walls = true;
        const int bin = static_cast<int>(heading(planes[i])) % 90;
        for (int j = -2; j <= 2; ++j) votes[(bin + j + 90) % 90] += planes[i].cells * (3 - std::abs(j));
    }
    // The heading that gathers the room's vertical structure best: along the frame's two axes, the
    // measured points off the floor and ceiling, and the contact lines (where a matte wall stands on
    // the floor), fall into the fewest distance bins (the sum of squared bin counts, normalised).
    // Each point as its two horizontal coordinates (against e1, e2) and its weight: a few thousand at
    // most, so that a heading costs a few thousand multiply-adds.
    int heading_points = 0;
    const int stride = std::max(1, points_ / kHeadingPoints);
    for (int i = 0; i < points_ && heading_points < kHeadingPoints; i += stride) {
        if ((on_[i] & skip_bits) != 0) continue;
        const cv::Vec3d p(x_[i], y_[i], z_[i]);
        heading_h1_[heading_points] = static_cast<float>(p.dot(e1));
        heading_h2_[heading_points] = static_cast<float>(p.dot(e2));
        heading_w_[heading_points++] = 1;
    }
    const int structure_points = heading_points;
    for (int k = 0; k < contacts; ++k) {
        const cv::Vec3d p(x_[contact_[k]], y_[contact_[k]], z_[contact_[k]]);
        heading_h1_[heading_points] = static_cast<float>(p.dot(e1));
        heading_h2_[heading_points] = static_cast<float>(p.dot(e2));
        heading_w_[heading_points++] = kContactWeight;
    }
    if (structure_points + contacts >= kMinHeadingPoints) have_walls = true;
    auto concentration = [&](double theta_deg) {
        double total = 0;
        for (int axis = 0; axis < 2; ++axis) {
            const double a = radians(theta_deg + 90.0 * axis);
            const float c = static_cast<float>(std::cos(a) / (2 * kBinM)), s = static_cast<float>(std::sin(a) / (2 * kBinM));
            int* bins = counts_;  // the sweep's bins, as scratch: 2 kBins of 4 cm over -12..12 m
            std::fill(bins, bins + kBins, 0);
            // The bins first (a loop without stores to the histogram, so it vectorises), then the counts.
            // floor() as truncation stepped down where it rounded up: the points are metres, their bin
            // numbers far inside int's range.
            int* index = heading_bin_;
            for (int k = 0; k < heading_points; ++k) {
                const float v = c * heading_h1_[k] + s * heading_h2_[k];
                const int t = static_cast<int>(v);
                index[k] = t - (static_cast<float>(t) > v ? 1 : 0) + kBins / 2;
            }
            for (int k = 0; k < heading_points; ++k) {
                const int b = index[k];
                if (static_cast<unsigned>(b) < static_cast<unsigned>(kBins)) bins[b] += heading_w_[k];
            }
            for (int b = 0; b < kBins; ++b) total += static_cast<double>(bins[b]) * bins[b];
        }
        return total;
    };
    // Coarse (every 3 degrees) then fine (each degree near the best), normalised by the coarse maximum.
    double gathered[90];
    bool computed[90] = {};
    auto gathered_at = [&](int t) {
        t = (t % 90 + 90) % 90;
        if (!computed[t]) gathered[t] = have_walls ? concentration(t) : 0.0, computed[t] = true;
        return gathered[t];
    };
    double most_gathered = 0;
    for (int t = 0; t < 90; t += 3) most_gathered = std::max(most_gathered, gathered_at(t));
    // The basin: the points' concentration alone (a table or a cabinet standing askew can hold planes as
    // large as a wall's, but the room's structure and the contact lines gather along the walls); the
    // planes' votes only where no point was measured.
    const double most_votes = *std::max_element(votes, votes + 90);
    auto score = [&](int t) {
        if (most_gathered > 0) return gathered_at(t) / most_gathered;
        return most_votes > 0 ? votes[(t % 90 + 90) % 90] / most_votes : 0.0;
    };
    int coarse = 0;
    for (int t = 3; t < 90; t += 3)
        if (score(t) > score(coarse)) coarse = t;
    if (!(most_gathered > 0)) coarse = static_cast<int>(std::max_element(votes, votes + 90) - votes);
    int peak = coarse;
    for (int t = coarse - 2; t <= coarse + 2; ++t)
        if (score(t) > score(peak)) peak = t;
    // A parabola through the peak and its neighbours: the heading to a fraction of a degree.
    const double left = score(peak - 1), mid = score(peak), right = score(peak + 1);
    const double curvature = left - 2 * mid + right;
    double offset = curvature < 0 ? std::clamp(0.5 * (left - right) / curvature, -0.5, 0.5) : 0.0;
    // Refined by the vertical planes near it, weighted by support: their normals are the most precise
    // headings measured.
    constexpr double kRefineDeg = 4;
    double weight = 0, shift = 0;
    for (int i = 0; i < plane_count; ++i) {
        if (!vertical(planes[i])) continue;
        const double diff = std::fmod(heading(planes[i]) - (peak + offset) + 135.0, 90.0) - 45.0;  // in [-45, 45)
        if (std::abs(diff) > kRefineDeg) continue;
        weight += planes[i].cells;
        shift += planes[i].cells * diff;
    }
    if (weight > 0) offset += shift / weight;
    const double theta0 = radians(peak + offset);
    for (int k = 0; k < 4; ++k) {
        const double a = theta0 + k * kPi / 2;
        room.directions[k] = std::cos(a) * e1 + std::sin(a) * e2;
    }
    double wall_d[4] = {-1, -1, -1, -1};
    if (have_walls) {
        Sweep found[4];
        for (int k = 0; k < 4; ++k) {
            const cv::Vec3d along = up.cross(room.directions[k]);
            found[k] = sweep(room.directions[k], skip_bits, contact_, contacts,
                             room.has_floor ? &room.floor.plane : nullptr, nullptr, &along);
        }
        // The cuboid (seed 000): walls meet at corners, so no point of a wall beside a wall lies beyond it,
        // but what is seen through an opening in it. A candidate with such points seen past its ends stands
        // inside the room (a wardrobe's side, a cabinet's) and the sweep goes on beyond it.
        const Sweep first[4] = {found[0], found[1], found[2], found[3]};
        for (int k = 0; k < 4 && cfg_.corner_margin_m > 0; ++k) {
            if (found[k].d <= 0) continue;
            const cv::Vec3d along = up.cross(room.directions[k]);
            distances_along(room.directions[k]);  // (a sweep again along it leaves them so)
            for (int tries = 0; tries < kCornerTries && found[k].d > 0; ++tries) {
                const double d = found[k].d, half = window_m(d);
                double lo = 0, hi = 0;
                if (!extent_interval(along, d, half, skip_bits, contact_, contacts, lo, hi)) break;
                int past = 0;
                for (const int j : {(k + 1) % 4, (k + 3) % 4})
                    if (first[j].d > 0)
                        past += seen_past_end(d, along, lo, hi, CameraPlane{room.directions[j], first[j].d},
                                              window_m(first[j].d), skip_bits);
                if (past < kPastEndMin) break;
                found[k] = sweep(room.directions[k], skip_bits, contact_, contacts,
                                 room.has_floor ? &room.floor.plane : nullptr, nullptr, &along, d + 2 * half);
            }
        }
        for (int k = 0; k < 4; ++k) {
            const Sweep& w = found[k];
            if (w.d <= 0) continue;
            wall_d[k] = w.d;
            RoomSurface& surface = room.walls[room.wall_count];
            surface.plane = CameraPlane{room.directions[k], w.d};
            surface.support = w.points;
            surface.confidence = span_confidence(w.span, cfg_.min_span);
            room.wall_direction[room.wall_count++] = k;
        }
    }
    room.found = room.has_floor || room.wall_count > 0;
    // Dimensions where opposite surfaces are both seen: width across the camera's x, depth the other.
    const int across = std::abs(room.directions[0][0]) >= std::abs(room.directions[1][0]) ? 0 : 1;
    auto extent = [&](int k) { return wall_d[k] > 0 && wall_d[k + 2] > 0 ? wall_d[k] + wall_d[k + 2] : -1.0; };
    room.width_m = extent(across);
    room.depth_m = extent(1 - across);
    if (room.has_floor && room.has_ceiling) room.height_m = room.floor.plane.d + room.ceiling.plane.d;
    set_camera_angles(room);
    return room;
}

void set_camera_angles(RoomModel& room) {
    const cv::Vec3d& up = room.up;
    if (room.has_floor) {
        room.camera_height_m = room.floor.plane.d;
        room.pitch_deg = degrees(std::asin(std::clamp(up[2], -1.0, 1.0)));
        room.roll_deg = -degrees(std::atan2(up[0], -up[1]));  // > 0: turned clockwise about the optical axis
    }
    // Yaw: the optical axis's heading against direction 0.
    const cv::Vec3d forward(0, 0, 1);
    room.yaw_deg = degrees(std::atan2(forward.dot(up.cross(room.directions[0])), forward.dot(room.directions[0])));
}

BoxRow::BoxRow(const RoomModel& room, const RectifiedGeometry& g, int y) {
    const double ry = (y - g.cy) / g.fy;
    auto add = [&](const CameraPlane& p, std::uint8_t surface_label, int wall_index) {
        base[count] = static_cast<float>(-(p.n[0] * (-g.cx / g.fx) + p.n[1] * ry + p.n[2]) / p.d);
        step[count] = static_cast<float>(-p.n[0] / g.fx / p.d);
        label[count] = surface_label;
        wall[count++] = wall_index;
    };
    if (room.has_floor) add(room.floor.plane, kLabelFloor, -1);
    if (room.has_ceiling) add(room.ceiling.plane, kLabelCeiling, -1);
    for (int k = 0; k < room.wall_count; ++k) add(room.walls[k].plane, kLabelWall, k);
}

int BoxRow::runs(int width, int max_runs, int* start, int* surface) const {
    float unused = 0;
    int n = 0;
    // One run per pixel where the crossings and nearest() disagree, a run per interval elsewhere.
    const auto push = [&](int x0, int s) {
        if (n > 0 && surface[n - 1] == s) return true;
        if (n == max_runs) return false;
        start[n] = x0, surface[n++] = s;
        return true;
    };
    int x = 0;
    int current = nearest(0, unused);
    while (x < width) {
        // Where the current line (or zero: no surface) is first overtaken after x.
        double next = width;
        int next_surface = current;
        const double b = current < 0 ? 0.0 : base[current], k = current < 0 ? 0.0 : step[current];
        for (int t = -1; t < count; ++t) {
            if (t == current) continue;
            const double bt = t < 0 ? 0.0 : base[t], kt = t < 0 ? 0.0 : step[t];
            if (kt <= k) continue;  // never overtakes to the right
            const double at = (b - bt) / (kt - k);
            if (at > x && at < next) next = at, next_surface = t;
        }
        const int end = std::min(width, static_cast<int>(std::ceil(next)));  // the run is x .. end-1
        // The interval holds its surface between two pixels where nearest() says so (one interval per
        // surface); pixels at its ends where rounding decides otherwise are their own.
        int lo = x, hi = end - 1;
        while (lo <= hi && nearest(lo, unused) != current) {
            if (!push(lo, nearest(lo, unused))) return 0;
            ++lo;
        }
        int tail = hi;
        while (tail >= lo && nearest(tail, unused) != current) --tail;
        if (lo <= tail && !push(lo, current)) return 0;
        for (int p = tail + 1; p <= hi; ++p)
            if (!push(p, nearest(p, unused))) return 0;
        x = end;
        current = end < width ? nearest(end, unused) : next_surface;
    }
    if (n < max_runs + 1) start[n] = width;
    return n;
}

void RoomBuilder::label(const RoomModel& room, const RectifiedGeometry& g, const cv::Mat& depth_mm,
                        const cv::Mat& dense_mm, const cv::Mat& confidence, cv::Mat& labels, const cv::Mat& regions,
                        const cv::Mat& wall_mask) {
    const bool dense = !dense_mm.empty() && !confidence.empty();
    const bool by_region = (cfg_.label_region_votes_min > 0 || cfg_.label_on_wall_border_min > 0) &&
                           regions.size() == labels.size() && wall_mask.size() == labels.size();
    const bool vote = by_region && cfg_.label_region_votes_min > 0;
    const bool outliers = vote && cfg_.label_region_outlier_share > 0;
    // Stereo's depth error grows with the square of the depth: label_tolerance_px of disparity is
    // z^2 dd / (f B) of depth.
    const double tolerance_per_z2 = g.fx * g.baseline_m > 0 ? cfg_.label_tolerance_px / (g.fx * g.baseline_m) : 0.0;
    int max_region = 0;
    bool marked = false;
    for (int y = 0; y < labels.rows; ++y) {
        auto* out = labels.ptr<std::uint8_t>(y);
        const auto* measured = depth_mm.ptr<std::uint16_t>(y);
        const auto* diffused = dense ? dense_mm.ptr<std::uint16_t>(y) : nullptr;
        const auto* trust = dense ? confidence.ptr<std::uint8_t>(y) : nullptr;
        const auto* region = by_region ? regions.ptr<std::uint16_t>(y) : nullptr;
        const auto* wall_like = by_region ? wall_mask.ptr<std::uint8_t>(y) : nullptr;
        const BoxRow box(room, g, y);
        // The box seen from inside: the ray leaves it through the nearest surface it faces; along a row,
        // in runs of one surface (nearest() per pixel where the row needs more runs than it holds).
        int run_start[kRunsPerRow + 1], run_surface[kRunsPerRow];
        const int runs = box.runs(labels.cols, kRunsPerRow, run_start, run_surface);
        for (int r = 0, x = 0; x < labels.cols; ++r) {
            const int run_end = runs > 0 ? run_start[r + 1] : labels.cols;
            const int run_s = runs > 0 ? run_surface[r] : -2;
            for (; x < run_end; ++x) {
                float inverse = 0;
                int s = run_s;
                if (s >= 0) inverse = box.base[s] + box.step[s] * static_cast<float>(x);
                else if (s == -2) s = box.nearest(x, inverse);
                const std::uint8_t room_label = s < 0 ? std::uint8_t{kLabelUnknown} : box.label[s];
                std::uint8_t label = room_label;
                // The measured depth, else the dense one where the diffusion earned trust; else the box says.
                const std::uint16_t depth = label_depth_mm(measured, diffused, trust, x, cfg_.label_dense_confidence_min);
                if (room_label != kLabelUnknown && depth != 0) {  // the division only where a depth is compared
                    const double z_room = 1.0 / inverse;
                    const double z = depth * 1e-3;
                    const double stereo_error = tolerance_per_z2 * z_room * z_room;
                    const double tolerance =
                        std::max({cfg_.label_tolerance_m, cfg_.label_tolerance_rel * z_room, stereo_error});
                    if (z < z_room - tolerance) label = kLabelClutter;
                    else if (z > z_room + tolerance && room_label == kLabelWall)
                        label = kLabelBeyond;
                    if (vote && region[x] != 0) {
                        RegionTally& t = tally_[region[x]];
                        t.on_surface += label == room_label;
                        t.in_front += label == kLabelClutter;
                        max_region = std::max(max_region, static_cast<int>(region[x]));
                        if (outliers && label == kLabelClutter) {
                            label = room_label | kInFront;
                            marked = true;
                        }
                    }
                } else if (vote && region[x] != 0 && room_label != kLabelUnknown && wall_like[x] == 0) {
                    label |= kUnmeasured;
                    marked = true;
                }
                out[x] = label;
            }
        }
    }
    if (!by_region) return;
    bool on_a_wall = false;
    if (cfg_.label_on_wall_border_min > 0) {
        max_region = std::max(max_region, find_objects_on_walls(labels, regions, wall_mask));
        on_a_wall = std::find(on_wall_, on_wall_ + max_region + 1, std::uint8_t{1}) != on_wall_ + max_region + 1;
    }
    // Where nothing was measured the box alone would say wall (or floor); but a colour region is one
    // surface (seed 000's segmentation), and where its measured pixels stand mostly in front of the room's
    // surfaces and its texture is not a wall's it is an object: a plain cabinet front or table top gives
    // depth only along its edges. (Without the texture test the rule also turns true walls to clutter where
    // the box's wall is wrong.)
    const auto votes_min = static_cast<std::uint32_t>(cfg_.label_region_votes_min);
    const double outlier_share = cfg_.label_region_outlier_share;
    for (int y = 0; (marked || on_a_wall) && y < labels.rows; ++y) {
        auto* out = labels.ptr<std::uint8_t>(y);
        const auto* region = regions.ptr<std::uint16_t>(y);
        for (int x = 0; x < labels.cols; ++x) {
            const std::uint8_t first = out[x];
            if ((first & kInFront) != 0) {
                const RegionTally& t = tally_[region[x]];
                const std::uint32_t votes = t.in_front + t.on_surface;
                const bool stray = votes >= votes_min && t.in_front <= outlier_share * votes;
                const std::uint8_t label = first & ~kInFront;
                out[x] = stray && !(label == kLabelWall && on_wall_[region[x]] != 0) ? label : std::uint8_t{kLabelClutter};
            } else if (first == kLabelWall) {
                if (on_wall_[region[x]] != 0) out[x] = kLabelClutter;
            } else if ((first & kUnmeasured) != 0) {
                const std::uint8_t label = first & ~kUnmeasured;
                const RegionTally& t = tally_[region[x]];
                out[x] = (label == kLabelWall && on_wall_[region[x]] != 0) ||
                                 (t.in_front > t.on_surface && t.in_front + t.on_surface >= votes_min)
                             ? std::uint8_t{kLabelClutter}
                             : label;
            }
        }
    }
    std::fill(tally_, tally_ + max_region + 1, RegionTally{});
    std::fill(on_wall_, on_wall_ + max_region + 1, std::uint8_t{0});
}

int RoomBuilder::find_objects_on_walls(const cv::Mat& labels, const cv::Mat& regions, const cv::Mat& wall_mask) {
    // A picture, a mirror or a hanging cabinet stands a few centimetres proud of its wall, within the
    // depth's tolerance: the box says wall. But the texture stage finds it is not a wall's surface (seed
    // 000: wall-like regions by texture), and the colour regions that are not wall-like and touch one
    // another form a patch set in the wall: its border runs along wall-like regions labelled wall. A door
    // or a cabinet standing on the floor borders the floor; a tiled wall that is not wall-like borders the
    // floor and the ceiling, or the image's edge. A region wholly inside such a patch (a picture's
    // canvas, wall-like itself, within its frame: that share of its border on the patch) is on the wall with it.
    const int W = labels.cols, H = labels.rows;
    int max_region = 0;
    for (int y = 0; y < H; ++y) {  // each region's pixels and wall-like pixels, by runs of one id
        const auto* region = regions.ptr<std::uint16_t>(y);
        const auto* wall_like = wall_mask.ptr<std::uint8_t>(y);
        for (int x0 = 0; x0 < W;) {
            const std::uint16_t r = region[x0];
            int x1 = x0, like = 0;
            for (; x1 < W && region[x1] == r; ++x1) like += wall_like[x1] != 0;
            tally_[r].pixels += static_cast<std::uint32_t>(x1 - x0);
            tally_[r].wall_like += static_cast<std::uint32_t>(like);
            max_region = std::max(max_region, static_cast<int>(r));
            x0 = x1;
        }
    }
    for (int r = 0; r <= max_region; ++r) {
        patch_[r] = r;
        plain_[r] = r != 0 && 2 * tally_[r].wall_like < tally_[r].pixels;
    }
    // Pixels p (region r, label lp) and q (region s, label lq), 4-neighbours in different regions.
    const auto pair = [&](int r, std::uint8_t lp, int s, std::uint8_t lq) {
        const bool r_plain = plain_[r] != 0, s_plain = plain_[s] != 0;
        const auto side = [&](int patch, int other, std::uint8_t other_label) {  // a patch's border meets a pixel
            RegionTally& t = tally_[patch];
            ++t.border;
            t.border_on_wall += other != 0 && (other_label & ~kUnmeasured) == kLabelWall;
            RegionTally& o = tally_[other];  // the other's border meets a patch
            ++o.border;
            ++o.border_on_wall;
            o.enclosing = static_cast<std::uint32_t>(patch);
        };
        if (r_plain && s_plain) unite(patch_, r, s);
        else if (r_plain) side(r, s, lq);
        else if (s_plain) side(s, r, lp);
        else ++tally_[r].border, ++tally_[s].border;
    };
    for (int y = 0; y < H; ++y) {
        const auto* label = labels.ptr<std::uint8_t>(y);
        const auto* region = regions.ptr<std::uint16_t>(y);
        for (int x = 0; x + 1 < W; ++x)
            if (region[x + 1] != region[x]) pair(region[x], label[x], region[x + 1], label[x + 1]);
        if (y + 1 < H) {
            const auto* label_below = labels.ptr<std::uint8_t>(y + 1);
            const auto* below = regions.ptr<std::uint16_t>(y + 1);
            for (int x = 0; x < W; ++x)
                if (below[x] != region[x]) pair(region[x], label[x], below[x], label_below[x]);
        }
        // The image's edge is no wall: a patch cut by it is not known to be set in one.
        ++tally_[region[0]].border;
        ++tally_[region[W - 1]].border;
        if (y == 0 || y + 1 == H)
            for (int x = 0; x < W; ++x) ++tally_[region[x]].border;
    }
    // Each patch's figures at its root (the smallest id: parent <= id), then its verdict for every member.
    for (int r = 1; r <= max_region; ++r) {
        if (plain_[r] == 0) continue;
        const int root = find_root(patch_, r);
        if (root == r) continue;
        tally_[root].border += tally_[r].border;
        tally_[root].border_on_wall += tally_[r].border_on_wall;
        tally_[root].pixels += tally_[r].pixels;
    }
    const auto pixels_min = static_cast<std::uint32_t>(std::max(1, cfg_.label_region_votes_min));
    const double share = cfg_.label_on_wall_border_min;
    for (int r = 1; r <= max_region; ++r) {
        if (plain_[r] == 0) continue;
        const RegionTally& t = tally_[find_root(patch_, r)];
        on_wall_[r] = t.pixels >= pixels_min && t.border > 0 && t.border_on_wall >= share * t.border;
    }
    for (int r = 1; r <= max_region; ++r) {
        const RegionTally& t = tally_[r];
        if (plain_[r] == 0 && t.border > 0 && t.border_on_wall >= share * t.border) on_wall_[r] = on_wall_[t.enclosing];
    }
    return max_region;
}

}  // namespace roomsense::algo
