#include "algo/room/doors.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

namespace roomsense::algo {
namespace {

constexpr double kTrimShare = 0.15;   // an opening's edge column or top row sees beyond the wall at least this much
constexpr double kFloorLineShare = 0.25;  // of an opening column's lowest cells with depth, those beyond
constexpr double kThresholdM = 0.15;      // ... above this: the floor just past a threshold is within the wall's tolerance
constexpr int kSideCells = 1;         // columns an opening's side may take beyond its open columns
constexpr double kBandWallShare = 0.1;        // an occlusion band's column inside a jamb: at most this on the wall
constexpr double kBandUnmeasuredShare = 0.5;  // ... and at least this share without depth or beyond
constexpr int kFrameCells = 3;        // a jamb's wall is this near the opening's side
constexpr double kFrameShare = 0.25;  // ... in at least this share of its rows
constexpr int kRunsPerRow = 32;            // a row's runs of one box surface (BoxRow::runs)
constexpr float kInverseDepthMin = 1e-3f;  // 1/m: a wall farther than 1 km is none (its grid cell would overflow)
constexpr int kFootprintMax = 12;        // image pixels looked at per ortho pixel and direction
constexpr int kFootprintReuse = 16;      // ortho pixels along a row that share one footprint
constexpr double kJambSeenMinM = 0.8;     // a door's jambs are seen at least this high
constexpr double kArchitraveMaxM = 0.15;  // a door's architrave and lining are at most this wide
constexpr double kNestedScoreShare = 0.85;
constexpr double kDepthShareMin = 0.1;  // of a closed door's cells, those with depth
constexpr int kRecessBins = 201;      // 1 mm bins from -100 to +100 mm behind the wall's plane
constexpr double kSeenBinM = 0.01;     // seen_through_m()'s bins, up to kSeenBins of them (farther: the last)
constexpr int kSeenBins = 1000;
constexpr double kSeenQuantile = 0.9;
constexpr int kSeenSamplesMin = 20;    // fewer measured pixels seen through: the depth does not say
constexpr double kRevealBinM = 0.01;     // reveal_side_m()'s bins of the points' place along the wall
constexpr double kRevealLowM = 0.3;      // ... of the points this high above the floor (not the floor beyond) ...
constexpr double kRevealHighM = 1.8;     // ... up to this (not the head's soffit)
constexpr double kRevealPeakShare = 0.3; // a reveal: this share of the side's points within 3 bins

}  // namespace

DoorFinder::DoorFinder(const DoorsConfig& cfg, const RoomConfig& room_cfg, cv::Size size, Arena& arena)
    : cfg_(cfg),
      tolerance_m_(room_cfg.label_tolerance_m),
      tolerance_rel_(room_cfg.label_tolerance_rel),
      dense_confidence_min_(room_cfg.label_dense_confidence_min),
      size_(size) {
    cols_ = std::max(1, static_cast<int>(std::ceil(cfg.wall_length_max_m / cfg.cell_m)));
    rows_ = std::max(1, static_cast<int>(std::ceil(cfg.wall_height_max_m / cfg.cell_m)));
    for (int k = 0; k < kMaxRoomWalls; ++k) {
        counts_[k] = arena.scratch_mat(cv::Size(cols_, rows_), CV_16UC4, "door grid counts");
        state_[k] = arena.mat(cv::Size(cols_, rows_), CV_8UC1, "door grid");
        state_[k] = kNotSeen;
    }
    const std::size_t sums = static_cast<std::size_t>(cols_) * static_cast<std::size_t>(rows_ + 1);
    beyond_sum_ = arena.scratch_array<int>(sums, "door grid sums");
    on_sum_ = arena.scratch_array<int>(sums, "door grid sums");
    none_sum_ = arena.scratch_array<int>(sums, "door grid sums");
    candidates_ = arena.scratch_array<Candidate>(kMaxCandidates, "opening candidates");
    seen_through_bins_ = arena.scratch_array<int>(kSeenBins, "opening depth histogram");
    ortho_cols_ = std::max(3, static_cast<int>(std::ceil(cfg.wall_length_max_m / cfg.ortho_cell_m)) + 1);
    ortho_rows_ = std::max(3, static_cast<int>(std::ceil((cfg.closed_height_max_m + 0.3) / cfg.ortho_cell_m)) + 1);
    const cv::Size ortho(ortho_cols_, ortho_rows_);
    ortho_ = arena.scratch_mat(ortho, CV_8UC1, "wall ortho-image");
    edge_class_ = arena.scratch_mat(ortho, CV_8UC1, "wall ortho-image edge votes");
    grad_x_ = arena.scratch_mat(ortho, CV_16SC1, "wall ortho-image gradient x");
    grad_y_ = arena.scratch_mat(ortho, CV_16SC1, "wall ortho-image gradient y");
    vertical_ = arena.scratch_mat(cv::Size(ortho_cols_, ortho_rows_ + 1), CV_32SC1, "jamb votes");
    horizontal_ = arena.scratch_mat(cv::Size(ortho_cols_ + 1, ortho_rows_), CV_32SC1, "head votes");
    jamb_ok_ = arena.scratch_array<bool>(static_cast<std::size_t>(ortho_cols_), "jamb columns");
    ortho_u_ = arena.scratch_array<float>(2 * (static_cast<std::size_t>(ortho_cols_) + 1), "ortho-image positions");
    ortho_v_ = arena.scratch_array<float>(2 * (static_cast<std::size_t>(ortho_cols_) + 1), "ortho-image positions");
    sampled_vertical_ = arena.scratch_mat(cv::Size(ortho_cols_, ortho_rows_ + 1), CV_32SC1, "ortho-image samples");
    sampled_horizontal_ = arena.scratch_mat(cv::Size(ortho_cols_ + 1, ortho_rows_), CV_32SC1, "ortho-image samples");
}

DoorFinder::WallFrame DoorFinder::frame_of(const RoomModel& room, int k) const {
    WallFrame f;
    if (!(room.has_floor || floorless_) || k < 0 || k >= room.wall_count) return f;
    const cv::Vec3d& up = floor_of(room).n;
    f.n = room.walls[k].plane.n;
    f.along = up.cross(f.n);  // to the right of someone in the room facing the wall
    const double norm = cv::norm(f.along);
    if (!(norm > 0.5)) return f;  // a wall this far from vertical is not one
    f.along /= norm;
    f.rise = f.n.cross(f.along);
    f.origin = -room.walls[k].plane.d * f.n;
    f.height_at_origin = up.dot(f.origin) + floor_of(room).d;
    f.height_per_along = up.dot(f.along);
    f.height_per_rise = up.dot(f.rise);
    f.ok = f.height_per_rise > 0.5;
    return f;
}

cv::Vec3d DoorFinder::point_at(const WallFrame& f, double along_m, double height_m) const {
    const double rise = (height_m - f.height_at_origin - f.height_per_along * along_m) / f.height_per_rise;
    return f.origin + along_m * f.along + rise * f.rise;
}

void DoorFinder::fill_grids(const RoomModel& room, const RectifiedGeometry& g, const cv::Mat& depth_mm,
                            const cv::Mat& dense_mm, const cv::Mat& confidence) {
    for (int k = 0; k < kMaxRoomWalls; ++k) {  // (find() has cleared the states)
        frames_[k] = frame_of(room, k);
        counts_[k] = cv::Scalar::all(0);
    }
    const bool dense = !dense_mm.empty() && !confidence.empty();
    const int step = size_.width >= 480 ? 2 : 1;  // a cell at 5 m is still a few samples at 640 px
    const double inv_cell = 1.0 / cfg_.cell_m;
    const cv::Vec3d& up = floor_of(room).n;
    const float floor_d_cells = static_cast<float>(floor_of(room).d * inv_cell);
    const float tolerance_m = static_cast<float>(tolerance_m_), tolerance_rel = static_cast<float>(tolerance_rel_);
    for (int y = 0; y < size_.height; y += step) {
        const double ry = (y - g.cy) / g.fy;
        const BoxRow box(room, g, y);
        // Along the row, a wall point's grid coordinates are Z times a linear function of x: their value
        // at x = 0 and their step, per wall (in cells per metre of Z).
        float along0[kMaxRoomWalls], along_step[kMaxRoomWalls], up0 = 0, up_step = 0;
        for (int k = 0; k < room.wall_count && k < kMaxRoomWalls; ++k) {
            const cv::Vec3d& a = frames_[k].along;
            along0[k] = static_cast<float>((a[0] * (-g.cx / g.fx) + a[1] * ry + a[2]) * inv_cell);
            along_step[k] = static_cast<float>(a[0] / g.fx * inv_cell);
        }
        up0 = static_cast<float>((up[0] * (-g.cx / g.fx) + up[1] * ry + up[2]) * inv_cell);
        up_step = static_cast<float>(up[0] / g.fx * inv_cell);
        const auto* measured = depth_mm.ptr<std::uint16_t>(y);
        const auto* diffused = dense ? dense_mm.ptr<std::uint16_t>(y) : nullptr;
        const auto* trust = dense ? confidence.ptr<std::uint8_t>(y) : nullptr;
        // The row in runs of one box surface (BoxRow::runs): the floor's and the ceiling's are skipped
        // whole; a wall's 1/Z is its line's value, as nearest() gives it.
        int run_start[kRunsPerRow + 1], run_surface[kRunsPerRow];
        const int runs = box.runs(size_.width, kRunsPerRow, run_start, run_surface);
        for (int r = 0, x = 0; x < size_.width; ++r) {
            const int run_end = runs > 0 ? run_start[r + 1] : size_.width;
            const int run_s = runs > 0 ? run_surface[r] : -2;  // -2: no runs, nearest() pixel by pixel
            if (run_s == -1 || (run_s >= 0 && box.wall[run_s] < 0)) {
                x += (run_end - x + step - 1) / step * step;  // the next sampled pixel at or after the run's end
                continue;
            }
            for (; x < run_end; x += step) {
                float inverse = 0;
                int surface = run_s;
                if (surface >= 0) inverse = box.base[surface] + box.step[surface] * static_cast<float>(x);
                else surface = box.nearest(x, inverse);
                const int k = surface < 0 ? -1 : box.wall[surface];
                if (k < 0 || !frames_[k].ok || inverse < kInverseDepthMin) continue;  // nothing, or a wall km away
                const float z_wall = 1.0f / inverse, xf = static_cast<float>(x);
                const int column = static_cast<int>(std::floor(z_wall * (along0[k] + along_step[k] * xf))) + cols_ / 2;
                const int row = static_cast<int>(std::floor(z_wall * (up0 + up_step * xf) + floor_d_cells));
                if (column < 0 || column >= cols_ || row < 0 || row >= rows_) continue;
                const std::uint16_t depth = label_depth_mm(measured, diffused, trust, x, dense_confidence_min_);
                int slot = 3;  // no depth
                if (depth != 0) {
                    const float z = static_cast<float>(depth) * 1e-3f;
                    const float tolerance = std::max(tolerance_m, tolerance_rel * z_wall);
                    slot = z < z_wall - tolerance ? 2 : z > z_wall + tolerance ? 1 : 0;
                }
                auto& c = counts_[k].at<cv::Vec<std::uint16_t, 4>>(row, column)[slot];
                if (c < 65535) ++c;
            }
        }
    }
    for (int k = 0; k < room.wall_count && k < kMaxRoomWalls; ++k) {
        if (!frames_[k].ok) continue;
        for (int r = 0; r < rows_; ++r) {
            const auto* c = counts_[k].ptr<cv::Vec<std::uint16_t, 4>>(r);
            auto* s = state_[k].ptr<std::uint8_t>(r);
            for (int i = 0; i < cols_; ++i) {
                const int on = c[i][0], beyond = c[i][1], hidden = c[i][2], none = c[i][3];
                if (on + beyond + hidden + none == 0) s[i] = kNotSeen;
                else if (on + beyond + hidden == 0) s[i] = kNoDepth;
                else if (beyond > on && beyond >= hidden) s[i] = kBeyond;
                else if (hidden > on) s[i] = kHidden;
                else
                    s[i] = kOnWall;
            }
        }
    }
}

bool DoorFinder::add(const RectifiedGeometry& g, int k, DoorState state, double a0, double a1, double bottom_m,
                     double top_m, bool top_seen, double confidence, DoorList& out) const {
    if (out.count >= cfg_.max_doors || out.count >= static_cast<int>(std::size(out.doors))) {
        ++out.overflow;
        return false;
    }
    const WallFrame& f = frames_[k];
    Door& d = out.doors[out.count++];
    d = Door{};
    d.state = state;
    d.wall = k;
    d.along0_m = a0, d.along1_m = a1;
    d.width_m = a1 - a0;
    d.height_m = top_m - bottom_m;
    d.top_seen = top_seen;
    d.confidence = std::clamp(confidence, 0.0, 1.0);
    d.corners[0] = point_at(f, a0, bottom_m);
    d.corners[1] = point_at(f, a1, bottom_m);
    d.corners[2] = point_at(f, a1, top_m);
    d.corners[3] = point_at(f, a0, top_m);
    d.centre = 0.25 * (d.corners[0] + d.corners[1] + d.corners[2] + d.corners[3]);
    d.in_view = set_image_box(d, g);
    return true;
}

bool set_image_box(Door& d, const RectifiedGeometry& g) {
    // Sampled along the rectangle's outline, the part in front of the camera.
    float x0 = 1e9f, y0 = 1e9f, x1 = -1e9f, y1 = -1e9f;
    for (int side = 0; side < 4; ++side) {
        const cv::Vec3d& p = d.corners[side];
        const cv::Vec3d& q = d.corners[(side + 1) % 4];
        for (int t = 0; t <= 16; ++t) {
            const cv::Vec3d s = p + (q - p) * (t / 16.0);
            if (s[2] < 0.01) continue;
            const float u = static_cast<float>(g.fx * s[0] / s[2] + g.cx), v = static_cast<float>(g.fy * s[1] / s[2] + g.cy);
            x0 = std::min(x0, u), x1 = std::max(x1, u), y0 = std::min(y0, v), y1 = std::max(y1, v);
        }
    }
    const float w = static_cast<float>(g.image_size.width - 1), h = static_cast<float>(g.image_size.height - 1);
    const bool in_view = x1 >= 0 && x0 <= w && y1 >= 0 && y0 <= h;
    if (!in_view) x0 = y0 = x1 = y1 = 0;
    d.bbox[0] = std::clamp(x0, 0.0f, w), d.bbox[1] = std::clamp(y0, 0.0f, h);
    d.bbox[2] = std::clamp(x1, 0.0f, w), d.bbox[3] = std::clamp(y1, 0.0f, h);
    return in_view;
}

// Seed 001: empty rectangles of the wall's grid standing on the floor line. Stereo leaves strays and
// holes in an opening, so "empty" is scored, not required: for each top row, the columns whose cells
// below it mostly see beyond the wall form spans, and each span is a rectangle scored by its cells
// seen beyond less its cells on the wall (hidden cells and those without depth count neither way).
// The best-scoring rectangles that do not overlap are the openings.
void DoorFinder::find_openings(const RoomModel& room, const RectifiedGeometry& g, int k, const cv::Mat& depth_mm,
                               const cv::Mat& dense_mm, const cv::Mat& confidence, DoorList& out) {
    const cv::Mat& s = state_[k];
    // Per column, running counts from the floor up: cells beyond, on the wall, without depth.
    const int stride = rows_ + 1;
    for (int c = 0; c < cols_; ++c) {
        int* beyond = beyond_sum_ + c * stride;
        int* on = on_sum_ + c * stride;
        int* none = none_sum_ + c * stride;
        beyond[0] = on[0] = none[0] = 0;
        for (int r = 0; r < rows_; ++r) {
            const std::uint8_t v = s.at<std::uint8_t>(r, c);
            beyond[r + 1] = beyond[r] + (v == kBeyond);
            on[r + 1] = on[r] + (v == kOnWall);
            none[r + 1] = none[r] + (v == kNoDepth);
        }
    }
    // A column is open below `top` when its cells with depth there mostly see beyond the wall, and it
    // stands on the floor line: its lowest floor_gap_max_m sees beyond too (a mirror or a window above a
    // wall's foot is no opening; hidden or without depth is allowed: clutter, the view's edge).
    const int gap_rows = std::min(rows_, std::max(1, static_cast<int>(std::lround(cfg_.floor_gap_max_m / cfg_.cell_m))));
    const int threshold_rows = std::min(gap_rows - 1, static_cast<int>(std::lround(kThresholdM / cfg_.cell_m)));
    auto open_column = [&](int c, int top) {
        const int b = beyond_sum_[c * stride + top], w = on_sum_[c * stride + top];
        const int b_low = beyond_sum_[c * stride + gap_rows] - beyond_sum_[c * stride + threshold_rows],
                  w_low = on_sum_[c * stride + gap_rows] - on_sum_[c * stride + threshold_rows];
        // ... and is empty from the floor up: its lower half too (not a wall's foot under an empty top).
        const int b_half = beyond_sum_[c * stride + top / 2], w_half = on_sum_[c * stride + top / 2];
        return b > 0 && b >= cfg_.open_share_min * (b + w) && b >= kTrimShare * top &&
               b_low >= kFloorLineShare * (b_low + w_low) && b_half >= kTrimShare * (top / 2) &&
               b_half >= cfg_.open_share_min * (b_half + w_half);
    };
    const int width_min = static_cast<int>(std::ceil(cfg_.door_width_min_m / cfg_.cell_m - 1e-9));
    const int top_min = static_cast<int>(std::ceil(cfg_.seen_height_min_m / cfg_.cell_m - 1e-9));
    int count = 0;
    for (int top = top_min; top <= rows_; ++top) {
        int c = 0;
        while (c < cols_) {
            if (!open_column(c, top)) {
                ++c;
                continue;
            }
            int end = c + 1;  // a span, across single columns that fail (a stray on the wall)
            while (end < cols_ && (open_column(end, top) || (end + 1 < cols_ && open_column(end + 1, top)))) ++end;
            while (end > c && !open_column(end - 1, top)) --end;
            // Its sides: the columns a jamb's edge cuts (part wall, part beyond) belong to it.
            int start = c, right = end;
            auto side_column = [&](int col) { return beyond_sum_[col * stride + top] >= kTrimShare * top; };
            for (int n = 0; n < kSideCells && start > 0 && side_column(start - 1); ++n) --start;
            for (int n = 0; n < kSideCells && right < cols_ && side_column(right); ++n) ++right;
            if (end - c >= width_min) {  // the open columns alone must be a door's width; the sides measure it
                ++out.candidates;
                int score = 0, beyond = 0, evidence = 0;
                for (int col = start; col < right; ++col) {
                    const int b = beyond_sum_[col * stride + top], w = on_sum_[col * stride + top];
                    score += b - w;
                    beyond += b;
                    evidence += b + w;
                }
                if (count < kMaxCandidates) candidates_[count++] = {start, right - 1, top, score, beyond, evidence};
            }
            c = end;
        }
    }
    std::sort(candidates_, candidates_ + count, [](const Candidate& x, const Candidate& y) { return x.score > y.score; });
    const double cell2 = cfg_.cell_m * cfg_.cell_m;
    const double min_open_m2 = cfg_.door_width_min_m * cfg_.seen_height_min_m * cfg_.open_share_min;
    int taken = 0;
    for (int i = 0; i < count; ++i) {
        const Candidate& c = candidates_[i];
        bool overlaps = false;
        for (int j = 0; j < taken; ++j) overlaps |= c.c0 <= candidates_[j].c1 && candidates_[j].c0 <= c.c1;
        if (overlaps || c.beyond * cell2 < min_open_m2) continue;
        // Its top: the wall (the head or a bulkhead) or the ceiling seen above it; else it leaves the image.
        int above_wall = 0, above_unseen = 0, above_beyond = 0;
        const int above = std::min(rows_ - 1, c.top + 1);  // a cell's margin: the first row above may be cut
        for (int col = c.c0; col <= c.c1; ++col) {
            const std::uint8_t v = s.at<std::uint8_t>(above, col);
            above_wall += v == kOnWall || v == kNoDepth;
            above_unseen += v == kNotSeen;
            above_beyond += v == kBeyond;
        }
        const double top_m = c.top * cfg_.cell_m;
        const bool at_ceiling = room.has_ceiling && room.height_m > 0 && top_m >= room.height_m - 3 * cfg_.cell_m;
        const bool top_seen =
            at_ceiling || (c.top < rows_ && above_wall >= above_unseen && above_wall > above_beyond);
        const bool leaves_view = c.top >= rows_ || (above_unseen > above_wall && above_unseen > above_beyond);
        if (!top_seen && !leaves_view) continue;  // more of the empty region above: a part of something larger
        if (top_seen && top_m < cfg_.door_height_min_m) continue;
        // Framed by the wall: its jambs are wall on both sides, or on one side under a head. A misplaced
        // wall (everything behind it "beyond") has no frame.
        auto framed = [&](int from, int step) {
            int rows_with_wall = 0;
            for (int r = 0; r < c.top; ++r)
                for (int d = 0, col = from; d < kFrameCells && col >= 0 && col < cols_; ++d, col += step)
                    if (s.at<std::uint8_t>(r, col) == kOnWall) {
                        ++rows_with_wall;
                        break;
                    }
            return rows_with_wall >= kFrameShare * c.top;
        };
        const int sides = framed(c.c0 - 1, -1) + framed(c.c1 + 1, 1);
        const bool head = c.top < rows_ && above_wall > above_unseen;
        if (sides < 2 && !(sides == 1 && head)) continue;
        candidates_[taken++] = c;  // kept in front: the later ones are checked against it (also if too shallow)
        // The right camera does not see the space beyond just inside the opening's right jamb (the wall
        // on that side hides it: along the wall is to the image's right), so the left-right check leaves
        // a band there without depth, on the wall's plane at most the baseline wide. The opening takes
        // those columns while they show no wall.
        int right = c.c1;
        const int band = static_cast<int>(std::ceil(g.baseline_m / cfg_.cell_m - 1e-9));
        for (int n = 0; n < band && right + 1 < cols_; ++n) {
            const int col = right + 1;
            const int on = on_sum_[col * stride + c.top];
            const int unmeasured = none_sum_[col * stride + c.top] + beyond_sum_[col * stride + c.top];
            if (on > kBandWallShare * c.top || unmeasured < kBandUnmeasuredShare * c.top) break;
            right = col;
        }
        const double share = c.evidence > 0 ? static_cast<double>(c.beyond) / c.evidence : 0;
        // A top out of view: the opening is as high as it is seen in all its columns (its empty cells may
        // run on to the grid's top where nothing is seen), or a doorway's usual height where it is seen less.
        double height_m = top_m;
        if (!top_seen) {
            int seen_rows = rows_;
            for (int col = c.c0; col <= c.c1; ++col) {
                int r = rows_ - 1;
                while (r >= 0 && s.at<std::uint8_t>(r, col) == kNotSeen) --r;
                seen_rows = std::min(seen_rows, r + 1);
            }
            height_m = std::max(std::min(top_m, seen_rows * cfg_.cell_m), cfg_.door_height_nominal_m);
        }
        Door grid_sides;  // its sides out to the jambs' reveals
        grid_sides.wall = k, grid_sides.along0_m = along_m(c.c0), grid_sides.along1_m = along_m(right + 1);
        grid_sides.height_m = height_m;
        const double a0 = reveal_side_m(room, g, grid_sides, 0, depth_mm, dense_mm, confidence);
        const double a1 = reveal_side_m(room, g, grid_sides, 1, depth_mm, dense_mm, confidence);
        const double width_m = a1 - a0;
        const bool door = width_m <= cfg_.door_width_max_m ||
                          (width_m < cfg_.boundary_width_min_m &&
                           width_m - cfg_.door_width_max_m < cfg_.boundary_width_min_m - width_m);
        if (!add(g, k, door ? DoorState::open : DoorState::boundary, a0, a1, 0, height_m, top_seen,
                 share * (top_seen ? 1.0 : 0.8), out))
            continue;
        const double seen_m = seen_through_m(room, g, out.doors[out.count - 1], depth_mm, dense_mm, confidence);
        if (seen_m >= 0 && seen_m < cfg_.seen_through_min_m) --out.count;  // a niche, not a way through
    }
}

// Each pixel of the image box x0..x1, y0..y1 whose ray meets wall `k` first and that has a depth (measured,
// or the trusted dense one, as the labels take it): visit(ray, z_wall, z), the ray at unit Z, the
// wall's Z and the pixel's, in metres.
template <class Visit>
void DoorFinder::visit_wall_pixels(const RoomModel& room, const RectifiedGeometry& g, int k, int x0, int y0, int x1,
                                   int y1, const cv::Mat& depth_mm, const cv::Mat& dense_mm, const cv::Mat& confidence,
                                   Visit&& visit) const {
    const bool dense = !dense_mm.empty() && !confidence.empty();
    y1 = std::min(size_.height - 1, y1), x1 = std::min(size_.width - 1, x1);
    for (int y = std::max(0, y0); y <= y1; ++y) {
        const double ry = (y - g.cy) / g.fy;
        const BoxRow box(room, g, y);
        const auto* measured = depth_mm.ptr<std::uint16_t>(y);
        const auto* diffused = dense ? dense_mm.ptr<std::uint16_t>(y) : nullptr;
        const auto* trust = dense ? confidence.ptr<std::uint8_t>(y) : nullptr;
        for (int x = std::max(0, x0); x <= x1; ++x) {
            float inverse = 0;
            const int surface = box.nearest(x, inverse);
            if (surface < 0 || box.wall[surface] != k || inverse < kInverseDepthMin) continue;
            const std::uint16_t depth = label_depth_mm(measured, diffused, trust, x, dense_confidence_min_);
            if (depth == 0) continue;
            visit(cv::Vec3d((x - g.cx) / g.fx, ry, 1), 1.0 / inverse, depth * 1e-3);
        }
    }
}

// How far behind the wall's plane what is seen through an opening lies: a quantile of the distance of the
// pixels inside its rectangle whose depth (measured, or trusted dense) is beyond the wall; -1 when too
// few are.
double DoorFinder::seen_through_m(const RoomModel& room, const RectifiedGeometry& g, const Door& d,
                                  const cv::Mat& depth_mm, const cv::Mat& dense_mm, const cv::Mat& confidence) const {
    const WallFrame& f = frames_[d.wall];
    if (!f.ok || depth_mm.size() != size_) return -1;
    const CameraPlane& wall = room.walls[d.wall].plane;
    const CameraPlane& floor = floor_of(room);
    const cv::Vec3d& up = floor.n;
    std::fill_n(seen_through_bins_, kSeenBins, 0);
    int samples = 0;
    visit_wall_pixels(room, g, d.wall, static_cast<int>(d.bbox[0]), static_cast<int>(d.bbox[1]),
                      static_cast<int>(std::ceil(d.bbox[2])), static_cast<int>(std::ceil(d.bbox[3])), depth_mm, dense_mm,
                      confidence,
                      [&](const cv::Vec3d& ray, double z_wall, double z) {
                          const cv::Vec3d on_wall = ray * z_wall;
                          const double along = f.along.dot(on_wall), above = up.dot(on_wall) + floor.d;
                          if (along < d.along0_m || along > d.along1_m || above < 0 || above > d.height_m) return;
                          if (z <= z_wall + std::max(tolerance_m_, tolerance_rel_ * z_wall)) return;
                          const double behind = -(wall.n.dot(ray * z) + wall.d);
                          ++seen_through_bins_[std::clamp(static_cast<int>(behind / kSeenBinM), 0, kSeenBins - 1)];
                          ++samples;
                      });
    if (samples < kSeenSamplesMin) return -1;
    const int rank = static_cast<int>(kSeenQuantile * (samples - 1));
    int seen = 0;
    for (int b = 0; b < kSeenBins; ++b)
        if ((seen += seen_through_bins_[b]) > rank) return (b + 0.5) * kSeenBinM;
    return (kSeenBins - 0.5) * kSeenBinM;
}

// A jamb's reveal is a face of the wall's thickness at right angles to the wall, at the opening's side:
// the points seen through the opening behind the wall's plane (less than seen_through_min_m: no farther
// than a wall is thick), above the floor beyond, near the side, all lie at one place along the wall. The
// histogram of their places has its peak at the side; scattered points (noise on the wall's face, what is
// seen through) have none. docs/method.md has the two passes.
double DoorFinder::reveal_side_m(const RoomModel& room, const RectifiedGeometry& g, const Door& d, int side,
                                 const cv::Mat& depth_mm, const cv::Mat& dense_mm, const cv::Mat& confidence) {
    const double edge = side == 0 ? d.along0_m : d.along1_m;
    const double reach = cfg_.reveal_reach_m;
    const WallFrame& f = frames_[d.wall];
    // Only the jamb on the far side from the camera (at 0 along the wall) shows its reveal.
    const bool faces_camera = side == 0 ? edge < 0 : edge > 0;
    if (!(reach > 0) || !f.ok || !faces_camera || depth_mm.size() != size_) return edge;
    const int bins = std::min(kSeenBins, static_cast<int>(std::ceil(2 * reach / kRevealBinM)));
    Door window = d;  // the image box of the wall's stretch around the side
    window.along0_m = edge - reach, window.along1_m = edge + reach;
    const double high = std::min(kRevealHighM, d.height_m);
    window.corners[0] = point_at(f, window.along0_m, kRevealLowM), window.corners[1] = point_at(f, window.along1_m, kRevealLowM);
    window.corners[2] = point_at(f, window.along1_m, high), window.corners[3] = point_at(f, window.along0_m, high);
    if (!(high > kRevealLowM) || !set_image_box(window, g)) return edge;
    const CameraPlane& wall = room.walls[d.wall].plane;
    const CameraPlane& floor = floor_of(room);
    const cv::Vec3d& up = floor.n;
    // The histogram of the places along the wall of the points seen through the opening (their ray crosses
    // the wall's plane from `inside_min` inside `from` on) that lie behind the wall's plane by at least
    // `behind_min` times the labels' tolerance, no farther than a wall is thick; returns their number.
    auto place_histogram = [&](double from, double inside_min, double behind_min) {
        std::fill_n(seen_through_bins_, bins, 0);
        int samples = 0;
        visit_wall_pixels(room, g, d.wall, static_cast<int>(window.bbox[0]), static_cast<int>(window.bbox[1]),
                          static_cast<int>(std::ceil(window.bbox[2])), static_cast<int>(std::ceil(window.bbox[3])),
                          depth_mm, dense_mm, confidence, [&](const cv::Vec3d& ray, double z_wall, double z) {
                              const cv::Vec3d on_wall = ray * z_wall;
                              const double crossing = f.along.dot(on_wall), above = up.dot(on_wall) + floor.d;
                              const double inside = side == 0 ? crossing - from : from - crossing;
                              if (inside < inside_min || inside > reach || above < kRevealLowM || above > high) return;
                              const cv::Vec3d p = ray * z;
                              const double behind = -(wall.n.dot(p) + wall.d);
                              if (behind < behind_min * std::max(tolerance_m_, tolerance_rel_ * z_wall) ||
                                  behind > cfg_.seen_through_min_m)
                                  return;
                              const int bin = static_cast<int>(std::floor((f.along.dot(p) - window.along0_m) / kRevealBinM));
                              if (bin < 0 || bin >= bins) return;
                              ++seen_through_bins_[bin];
                              ++samples;
                          });
        return samples;
    };
    // First the peak of the points the grid saw beyond the wall (deeper than the tolerance) ...
    const int samples = place_histogram(edge, -cfg_.cell_m, 1.0);
    if (samples < kSeenSamplesMin) return edge;
    int best = -1, best_sum = 0;
    for (int b = 1; b + 1 < bins; ++b) {
        const int sum = seen_through_bins_[b - 1] + seen_through_bins_[b] + seen_through_bins_[b + 1];
        if (sum > best_sum) best_sum = sum, best = b;
    }
    if (best < 0 || best_sum < kSeenSamplesMin || best_sum < kRevealPeakShare * samples) return edge;
    const double peak = window.along0_m + (best + 0.5) * kRevealBinM;
    // ... but depth noise carries a point out along its ray, deeper and past the cut at the tolerance more
    // often than in and shallower: the peak lies out. So then the median place of all the points whose
    // ray crosses the plane inside the peak, shallow ones too (those the grid called wall).
    const int inner = place_histogram(peak, 0.0, -1.0);
    double at = peak;
    for (int b = 0, seen = 0; b < bins && inner >= kSeenSamplesMin; ++b)
        if ((seen += seen_through_bins_[b]) > inner / 2) {
            at = window.along0_m + (b + 0.5) * kRevealBinM;
            break;
        }
    return side == 0 ? std::min(edge, at) : std::max(edge, at);  // the grid's open cells are open: it only widens
}

// Seed 003: a generalized Hough transform for the door outline in the wall's ortho-image. The edge
// pixels vote by orientation (vertical ones for the jambs, horizontal ones for the head); the votes are
// kept as running sums along columns and rows, so each outline (left jamb, width, height) is scored in
// constant time. Hand-written sampling and gradients: OpenCV's warp and Sobel take heap scratch.
void DoorFinder::find_closed(const RoomModel& room, const RectifiedGeometry& g, int k, const cv::Mat& gray,
                             const cv::Mat& depth_mm, DoorList& out) {
    const cv::Mat& s = state_[k];
    const WallFrame& f = frames_[k];
    int first = cols_, last = -1;
    for (int r = 0; r < rows_; ++r) {
        const auto* row = s.ptr<std::uint8_t>(r);
        for (int c = 0; c < cols_; ++c)
            if (row[c] != kNotSeen) first = std::min(first, c), last = std::max(last, c);
    }
    if (last < 0) return;
    const double oc = cfg_.ortho_cell_m;
    const double a0 = along_m(first), a1 = along_m(last + 1);
    const int width = std::min(ortho_cols_, static_cast<int>(std::ceil((a1 - a0) / oc)) + 1);
    const int height = ortho_rows_;
    const double top_m = (height - 1) * oc;  // row 0 is this high above the floor; the last row is the floor
    if (width < static_cast<int>(cfg_.closed_width_min_m / oc) + 3) return;
    // Ortho pixel (i, j) -> the wall point, projected: a homography from the pixel to the image.
    const cv::Vec3d p00 = point_at(f, a0, top_m);
    const cv::Vec3d di = point_at(f, a0 + oc, top_m) - p00, dj = point_at(f, a0, top_m - oc) - p00;
    const double inv_cell = 1.0 / cfg_.cell_m;
    // The image's central differences, projected on the wall's two directions as the image sees them
    // there, the strongest over the ortho pixel's footprint: at 1 m a 2 cm ortho pixel covers about ten
    // image pixels, and a door's gap is one of them (point sampling would miss it).
    // The ortho pixels' image positions, row by row (this row's and the next's): the steps to the next
    // pixel along and down are their differences.
    float* pos_u = ortho_u_, *pos_v = ortho_v_, *next_u = ortho_u_ + ortho_cols_ + 1, *next_v = ortho_v_ + ortho_cols_ + 1;
    auto project_row = [&](int j, float* us, float* vs) {
        for (int i = 0; i <= width; ++i) {
            const cv::Vec3d p = p00 + i * di + j * dj;
            if (p[2] < 0.05) {
                us[i] = vs[i] = -1e9f;
                continue;
            }
            us[i] = static_cast<float>(g.fx * p[0] / p[2] + g.cx), vs[i] = static_cast<float>(g.fy * p[1] / p[2] + g.cy);
        }
    };
    // A footprint: the step (su, sv) to the next ortho pixel in the image, its unit direction and the
    // samples across it. It changes slowly over the wall, so it is taken anew every kFootprintReuse pixels.
    struct Footprint {
        float su = 0, sv = 0, eu = 0, ev = 0, step = 1;
        int n = 0;
        void set(float u_step, float v_step) {
            su = u_step, sv = v_step;
            const float len = std::sqrt(su * su + sv * sv);
            n = len > 1e-6f && len < 1e4f ? std::min(kFootprintMax, static_cast<int>(len) + 1) : 0;
            eu = n > 0 ? su / len : 0, ev = n > 0 ? sv / len : 0;
            step = n > 0 ? 1.0f / static_cast<float>(n) : 1.0f;
        }
    };
    const int row_step = static_cast<int>(gray.step);
    auto strongest = [&](float u, float v, const Footprint& fp) {
        int best = 0;
        for (int t = 0; t < fp.n; ++t) {
            const float at = (static_cast<float>(t) + 0.5f) * fp.step - 0.5f;
            const int x = static_cast<int>(u + at * fp.su + 0.5f), y = static_cast<int>(v + at * fp.sv + 0.5f);
            if (x < 1 || y < 1 || x + 1 >= gray.cols || y + 1 >= gray.rows) continue;
            const auto* px = gray.ptr<std::uint8_t>(y) + x;
            const int gx2 = px[1] - px[-1], gy2 = px[row_step] - px[-row_step];  // twice the central differences
            const int along = static_cast<int>(0.5f * (static_cast<float>(gx2) * fp.eu + static_cast<float>(gy2) * fp.ev));
            if (std::abs(along) > std::abs(best)) best = along;
        }
        return best;
    };
    const float u_max = static_cast<float>(gray.cols - 2), v_max = static_cast<float>(gray.rows - 2);
    const int floor_row = height - 1;
    const int skirting = static_cast<int>(std::ceil(0.15 / oc));  // skirting and clutter at the foot: not asked
    // Without a floor, heights are above a floor just below the view: the head is at most the model's
    // highest above it, and as low as the jambs' least seen length.
    const bool floorless = floorless_;
    const int h_min = static_cast<int>(std::lround((floorless ? kJambSeenMinM : cfg_.closed_height_min_m) / oc));
    const int h_max =
        floorless ? floor_row - 1
                  : std::min(floor_row - 1, static_cast<int>(std::lround(cfg_.closed_height_max_m / oc)));
    // The outlines read the rows from the highest head down to the skirting: the others are not sampled.
    const int first_row = floor_row - h_max, last_row = floor_row - skirting;  // [first_row, last_row)
    project_row(0, pos_u, pos_v);
    for (int j = 0; j < height; ++j) {
        project_row(j + 1, next_u, next_v);
        auto* o = ortho_.ptr<std::uint8_t>(j);
        auto* gx = grad_x_.ptr<std::int16_t>(j);
        auto* gy = grad_y_.ptr<std::int16_t>(j);
        if (j < first_row || j >= last_row) {
            std::fill_n(o, width, std::uint8_t{0});
            std::fill_n(gx, width, std::int16_t{0});
            std::fill_n(gy, width, std::int16_t{0});
            std::swap(pos_u, next_u);
            std::swap(pos_v, next_v);
            continue;
        }
        const int grid_row = static_cast<int>(std::floor((top_m - j * oc) * inv_cell));
        Footprint across_jamb, across_head;
        int footprint_age = kFootprintReuse;
        for (int i = 0; i < width; ++i) {
            o[i] = 0, gx[i] = 0, gy[i] = 0;
            const int grid_col = static_cast<int>(std::floor((a0 + i * oc) * inv_cell)) + cols_ / 2;
            if (grid_row < 0 || grid_row >= rows_ || grid_col < 0 || grid_col >= cols_) continue;
            if (s.at<std::uint8_t>(grid_row, grid_col) != kOnWall && s.at<std::uint8_t>(grid_row, grid_col) != kNoDepth)
                continue;  // clutter in front, an opening or another surface: no vote from here
            const float u = pos_u[i], v = pos_v[i];
            if (u < 1 || v < 1 || u >= u_max || v >= v_max || pos_u[i + 1] < -1e8f || next_u[i] < -1e8f)
                continue;
            o[i] = 1;  // sampled
            if (++footprint_age >= kFootprintReuse) {
                across_jamb.set(pos_u[i + 1] - u, pos_v[i + 1] - v);
                across_head.set(next_u[i] - u, next_v[i] - v);
                footprint_age = 0;
            }
            gx[i] = static_cast<std::int16_t>(strongest(u, v, across_jamb));
            gy[i] = static_cast<std::int16_t>(strongest(u, v, across_head));
        }
        std::swap(pos_u, next_u);
        std::swap(pos_v, next_v);
    }
    std::fill_n(vertical_.ptr<std::int32_t>(0), width, 0);  // (Mat::setTo takes heap memory)
    std::fill_n(sampled_vertical_.ptr<std::int32_t>(0), width, 0);
    const int edge_min = static_cast<int>(std::lround(cfg_.edge_min));
    const int edge_weak = std::min(edge_min, static_cast<int>(std::lround(cfg_.edge_weak_min)));
    // Each pixel's votes: a step across the wall's horizontal is a jamb's edge, one across its vertical a
    // head's (at least twice the other); strong at edge_min, weak at edge_weak (a strong one is weak too).
    enum : std::uint8_t { kJambWeak = 1, kHeadWeak = 4, kHeadStrong = 8, kJambVote = 16, kHeadVote = 32 };
    // A weak one votes where it runs on along its edge's own direction (a jamb's column, a head's row) into
    // a strong one (Canny's hysteresis): passes down (with the votes' classes) and up the rows for the
    // jambs, right and left along the rows where a head may be. (Row by row: a column's stride would miss
    // the cache.)
    for (int j = 0; j < height; ++j)  // (outside first_row..last_row nothing was sampled: no votes)
        if (j < first_row || j >= last_row) std::fill_n(edge_class_.ptr<std::uint8_t>(j), width, std::uint8_t{0});
    for (int j = first_row; j < last_row; ++j) {
        const auto* gx = grad_x_.ptr<std::int16_t>(j);
        const auto* gy = grad_y_.ptr<std::int16_t>(j);
        auto* e = edge_class_.ptr<std::uint8_t>(j);
        const auto* above = edge_class_.ptr<std::uint8_t>(std::max(first_row, j - 1));
        const std::uint8_t linkable = j > first_row ? kJambVote : 0;
        for (int i = 0; i < width; ++i) {
            const int ax = std::abs(gx[i]), ay = std::abs(gy[i]);
            const int jamb = ax >= 2 * ay, head = ay >= 2 * ax;
            const int jamb_weak = jamb & (ax >= edge_weak), jamb_strong = jamb & (ax >= edge_min);
            const int jamb_vote = jamb_strong | (jamb_weak & ((above[i] & linkable) != 0));
            e[i] = static_cast<std::uint8_t>(jamb_weak * kJambWeak | jamb_vote * kJambVote | (head & (ay >= edge_weak)) * kHeadWeak |
                                             (head & (ay >= edge_min)) * kHeadStrong);
        }
    }
    for (int j = last_row - 2; j >= first_row; --j) {
        auto* e = edge_class_.ptr<std::uint8_t>(j);
        const auto* below = edge_class_.ptr<std::uint8_t>(j + 1);
        for (int i = 0; i < width; ++i)
            e[i] = static_cast<std::uint8_t>(e[i] | (((e[i] & kJambWeak) != 0) & ((below[i] & kJambVote) != 0)) * kJambVote);
    }
    for (int j = std::max(first_row, floor_row - h_max); j <= floor_row - h_min && j < last_row; ++j) {
        auto* e = edge_class_.ptr<std::uint8_t>(j);
        int run = 0;
        for (int i = 0; i < width; ++i) {
            run = ((e[i] & kHeadStrong) != 0) | (((e[i] & kHeadWeak) != 0) & run);
            e[i] = static_cast<std::uint8_t>(e[i] | run * kHeadVote);
        }
        run = 0;
        for (int i = width - 1; i >= 0; --i) {
            run = ((e[i] & kHeadVote) != 0) | (((e[i] & kHeadWeak) != 0) & run);
            e[i] = static_cast<std::uint8_t>(e[i] | run * kHeadVote);
        }
    }
    for (int j = 0; j < height; ++j) {
        const auto* ev = edge_class_.ptr<std::uint8_t>(j);
        const auto* above = vertical_.ptr<std::int32_t>(j);
        auto* vsum = vertical_.ptr<std::int32_t>(j + 1);
        auto* hsum = horizontal_.ptr<std::int32_t>(j);
        const auto* o = ortho_.ptr<std::uint8_t>(j);
        const auto* sampled_above = sampled_vertical_.ptr<std::int32_t>(j);
        auto* ssum = sampled_vertical_.ptr<std::int32_t>(j + 1);
        auto* srow = sampled_horizontal_.ptr<std::int32_t>(j);
        hsum[0] = 0;
        srow[0] = 0;
        for (int i = 0; i < width; ++i) {
            const bool jamb = (ev[i] & kJambVote) != 0;
            const bool head = (ev[i] & kHeadVote) != 0;
            vsum[i] = above[i] + (jamb ? 1 : 0);
            hsum[i + 1] = hsum[i] + (head ? 1 : 0);
            ssum[i] = sampled_above[i] + (o[i] != 0 ? 1 : 0);
            srow[i + 1] = srow[i] + (o[i] != 0 ? 1 : 0);
        }
    }
    const int w_min = static_cast<int>(std::lround(cfg_.closed_width_min_m / oc));
    const int w_max = static_cast<int>(std::lround(cfg_.closed_width_max_m / oc));
    const double support_min = cfg_.outline_support_min;
    struct Outline {
        int i0, i1, h;
        double score;
        bool head_seen;
    };
    // An outline's score: the share of each side's sampled pixels with a vote, averaged; < 0 when a side
    // falls short. A head above the image (not sampled) is not asked; the jambs then must be seen
    // kJambSeenMinM up, and the outline's height is the model's least.
    const int seen_rows_min = static_cast<int>(std::lround(kJambSeenMinM / oc));
    auto score_outline = [&](int i0, int i1, int h, bool& head_seen) {
        const int head_row = floor_row - h;
        const int jamb_bottom = floor_row - skirting;  // jamb rows [head_row, jamb_bottom)
        auto jamb = [&](int i) {
            const int sampled = sampled_vertical_.at<std::int32_t>(jamb_bottom, i) - sampled_vertical_.at<std::int32_t>(head_row, i);
            if (sampled < seen_rows_min) return -1.0;
            return static_cast<double>(vertical_.at<std::int32_t>(jamb_bottom, i) - vertical_.at<std::int32_t>(head_row, i)) / sampled;
        };
        const double left = jamb(i0);
        if (left < support_min) return -1.0;
        const double right = jamb(i1);
        if (right < support_min) return -1.0;
        const auto* srow = sampled_horizontal_.ptr<std::int32_t>(head_row);
        const int head_sampled = srow[i1 + 1] - srow[i0];
        head_seen = head_sampled * 2 > i1 - i0 + 1;
        if (!head_seen && floorless) return -1.0;  // nothing else places the door
        if (!head_seen) {
            if (h != h_min || head_sampled * 10 > i1 - i0 + 1) return -1.0;  // half seen: neither way
            return 0.9 * (left + right) / 2;
        }
        const auto* hsum = horizontal_.ptr<std::int32_t>(head_row);
        const double head = static_cast<double>(hsum[i1 + 1] - hsum[i0]) / head_sampled;
        if (head < support_min) return -1.0;
        return (left + right + head) / 3;
    };
    Outline best[16];
    int best_count = 0;
    for (int h = h_min; h <= h_max; ++h) {
        // The columns that can be a jamb at this height, once (most cannot).
        const int head_row = floor_row - h, jamb_bottom = floor_row - skirting;
        for (int i = 0; i < width; ++i) {
            const int sampled = sampled_vertical_.at<std::int32_t>(jamb_bottom, i) - sampled_vertical_.at<std::int32_t>(head_row, i);
            const int votes = vertical_.at<std::int32_t>(jamb_bottom, i) - vertical_.at<std::int32_t>(head_row, i);
            jamb_ok_[i] = sampled >= seen_rows_min && votes >= support_min * sampled;
        }
        for (int i0 = 0; i0 + w_min < width; ++i0) {
            if (!jamb_ok_[i0]) continue;
            for (int w = w_min; w <= w_max && i0 + w < width; ++w) {
                const int i1 = i0 + w;
                if (!jamb_ok_[i1]) continue;
                bool head_seen = false;
                const double score = score_outline(i0, i1, h, head_seen);
                if (score < 0) continue;
                ++out.candidates;
                // Keep the best outlines that do not overlap one kept before (per wall, a few at most).
                bool replaced = false;
                for (int b = 0; b < best_count; ++b)
                    if (i0 <= best[b].i1 && best[b].i0 <= i1) {
                        if (score > best[b].score) best[b] = {i0, i1, h, score, head_seen};
                        replaced = true;
                        break;
                    }
                if (!replaced && best_count < 16) best[best_count++] = {i0, i1, h, score, head_seen};
            }
        }
    }
    // The door's own outline, not its architrave's: the innermost nested outline that scores nearly as
    // well (the clear opening is inside the lining).
    const int nest = static_cast<int>(std::lround(kArchitraveMaxM / oc));
    for (int b = 0; b < best_count; ++b) {
        Outline o = best[b];
        for (int h = std::max(h_min, o.h - nest); h <= o.h; ++h)
            for (int i0 = o.i0; i0 <= o.i0 + nest; ++i0)
                for (int i1 = o.i1; i1 >= o.i1 - nest && i1 - i0 >= w_min; --i1) {
                    bool head_seen = false;
                    const double score = score_outline(i0, i1, h, head_seen);
                    if (score >= kNestedScoreShare * best[b].score && head_seen == best[b].head_seen &&
                        (i1 - i0) + h < (o.i1 - o.i0) + o.h)
                        o = {i0, i1, h, score, head_seen};
                }
        best[b] = o;
    }
    for (int b = 0; b < best_count; ++b) {
        const Outline& o = best[b];
        const double d0 = a0 + o.i0 * oc, d1 = a0 + o.i1 * oc, door_top = o.h * oc;
        // In the wall, not in front of it (a wardrobe), nor an opening.
        const int c0 = static_cast<int>(std::floor(d0 * inv_cell)) + cols_ / 2;
        const int c1 = static_cast<int>(std::floor(d1 * inv_cell)) + cols_ / 2;
        const int r1 = static_cast<int>(std::floor(door_top * inv_cell));
        int on = 0, with_depth = 0, cells = 0;
        for (int r = 0; r < r1 && r < rows_; ++r)
            for (int c = std::max(0, c0); c <= c1 && c < cols_; ++c) {
                const std::uint8_t v = s.at<std::uint8_t>(r, c);
                on += v == kOnWall;
                with_depth += v == kOnWall || v == kHidden || v == kBeyond;
                cells += v != kNotSeen;
            }
        // The depth must say where it stands: an outline with no depth inside could be a doorway or a
        // panel as well as a door.
        if (with_depth < kDepthShareMin * cells || on < cfg_.on_wall_share_min * with_depth) continue;
        bool inside_opening = false;
        for (int d = 0; d < out.count; ++d)
            inside_opening |= out.doors[d].wall == k && out.doors[d].state != DoorState::closed &&
                              d0 < out.doors[d].along1_m && out.doors[d].along0_m < d1;
        if (inside_opening) continue;
        // Without a floor the head places the door: door_height_nominal_m below it.
        const double door_bottom = floorless_ ? door_top - cfg_.door_height_nominal_m : 0.0;
        if (!add(g, k, DoorState::closed, d0, d1, door_bottom, door_top, o.head_seen, o.score, out)) continue;
        // The depth's word: the median depth behind the wall's plane inside the outline (a leaf is recessed).
        Door& door = out.doors[out.count - 1];
        int histogram[kRecessBins] = {};
        int samples = 0;
        const int x0 = static_cast<int>(door.bbox[0]), x1 = static_cast<int>(door.bbox[2]);
        const int y0 = static_cast<int>(door.bbox[1]), y1 = static_cast<int>(door.bbox[3]);
        const CameraPlane& wall = room.walls[k].plane;
        for (int y = y0; y <= y1; y += 2) {
            const auto* z = depth_mm.ptr<std::uint16_t>(y);
            for (int x = x0; x <= x1; x += 2) {
                if (z[x] == 0) continue;
                const double zm = z[x] * 1e-3;
                const cv::Vec3d p((x - g.cx) / g.fx * zm, (y - g.cy) / g.fy * zm, zm);
                const double along = f.along.dot(p);
                const double above = floor_of(room).n.dot(p) + floor_of(room).d;
                if (along < d0 + 0.1 || along > d1 - 0.1 || above < door_bottom + 0.2 || above > door_top - 0.1)
                    continue;
                const int mm = static_cast<int>(std::lround(-(wall.n.dot(p) + wall.d) * 1000));  // > 0: behind
                if (mm < -100 || mm > 100) continue;
                ++histogram[mm + 100];
                ++samples;
            }
        }
        door.recess_samples = samples;
        if (samples > 0) {
            int seen = 0, bin = 0;
            while (bin < kRecessBins && (seen += histogram[bin]) * 2 < samples) ++bin;
            door.recess_m = (bin - 100) * 1e-3;
        }
    }
}

void DoorFinder::find(const RoomModel& room, const RectifiedGeometry& g, const cv::Mat& depth_mm,
                      const cv::Mat& dense_mm, const cv::Mat& confidence, const cv::Mat& gray, DoorList& out) {
    out.count = 0;
    out.overflow = 0;
    out.candidates = 0;
    for (int k = 0; k < kMaxRoomWalls; ++k) state_[k] = kNotSeen;
    floorless_ = false;
    if (!room.found || room.wall_count == 0 || depth_mm.size() != size_) return;
    if (!room.has_floor) {
        // Openings stand on the floor line; closed doors can be placed by their heads.
        if (!cfg_.closed_doors || !cfg_.closed_without_floor || gray.empty() || !provisional_floor(room, g)) return;
        floorless_ = true;
    }
    fill_grids(room, g, depth_mm, dense_mm, confidence);
    if (!floorless_)
        for (int k = 0; k < room.wall_count; ++k)
            if (frames_[k].ok) find_openings(room, g, k, depth_mm, dense_mm, confidence, out);
    if (cfg_.closed_doors && !gray.empty())
        for (int k = 0; k < room.wall_count; ++k)
            if (frames_[k].ok) find_closed(room, g, k, gray, depth_mm, out);
}

bool DoorFinder::provisional_floor(const RoomModel& room, const RectifiedGeometry& g) {
    // The floor is below the view: put it just below the lowest wall point the view's border shows, or,
    // where the walls' view is taller than the closed-door search covers (closed_height_max_m + 0.3 m),
    // that far below its highest point (the head of a door in view is then in the search).
    constexpr double kBelowViewM = 0.02;
    const cv::Vec3d up = room.up / std::max(1e-9, cv::norm(room.up));
    double lowest = 1e9, highest = -1e9;
    auto look = [&](const BoxRow& box, int x, int y) {
        float inverse = 0;
        const int surface = box.nearest(x, inverse);
        if (surface < 0 || box.wall[surface] < 0 || inverse < kInverseDepthMin) return;
        const double z = 1.0 / inverse;
        const double h = up.dot(cv::Vec3d((x - g.cx) / g.fx * z, (y - g.cy) / g.fy * z, z));
        lowest = std::min(lowest, h), highest = std::max(highest, h);
    };
    for (int y = 0; y < size_.height; ++y) {
        const BoxRow box(room, g, y);
        look(box, 0, y);
        look(box, size_.width - 1, y);
        if (y == 0 || y == size_.height - 1)
            for (int x = 1; x + 1 < size_.width; ++x) look(box, x, y);
    }
    const double covered_m = (ortho_rows_ - 1) * cfg_.ortho_cell_m - kBelowViewM;
    const double d = -std::max(lowest - kBelowViewM, highest - covered_m);
    if (!(lowest < 1e8) || !(d > 0)) return false;  // no wall, or a view that does not go below the camera
    datum_ = CameraPlane{up, d};
    return true;
}

void DoorFinder::label(const RoomModel& room, const RectifiedGeometry& g, const DoorList& doors,
                       const cv::Mat& depth_mm, cv::Mat& labels, cv::Mat& wall_mask) const {
    const CameraPlane& floor = floor_of(room);  // (without a floor or a datum no door was found)
    const bool mask = !wall_mask.empty();
    const bool depth = depth_mm.size() == labels.size() && depth_mm.type() == CV_16UC1;
    if (cfg_.stray_beyond_is_wall)
        for (int y = 0; y < labels.rows; ++y) {
            auto* out = labels.ptr<std::uint8_t>(y);
            for (int x = 0; x < labels.cols; ++x)
                if (out[x] == kLabelBeyond) out[x] = kLabelWall;
        }
    for (int i = 0; i < doors.count; ++i) {
        const WallFrame& f = frames_[doors.doors[i].wall];
        if (!f.ok) continue;
        // What is labelled: an opening's rectangle; a closed door's leaf with its frame around it.
        Door d = doors.doors[i];
        const bool closed = d.state == DoorState::closed;
        // Its foot: on the floor, but for a door placed by its head where no floor was found.
        const double bottom = floor.n.dot(d.corners[0]) + floor.d;
        if (closed && cfg_.frame_width_m > 0) {
            const double frame = cfg_.frame_width_m;
            d.along0_m -= frame, d.along1_m += frame, d.height_m += frame;
            d.corners[0] = point_at(f, d.along0_m, bottom), d.corners[1] = point_at(f, d.along1_m, bottom);
            d.corners[2] = point_at(f, d.along1_m, bottom + d.height_m);
            d.corners[3] = point_at(f, d.along0_m, bottom + d.height_m);
            if (!set_image_box(d, g)) continue;
        }
        const std::uint8_t inside = closed ? kLabelDoor : kLabelBeyond;
        const cv::Vec3d& up = floor.n;
        for (int y = static_cast<int>(d.bbox[1]); y <= static_cast<int>(std::ceil(d.bbox[3])) && y < labels.rows; ++y) {
            const double ry = (y - g.cy) / g.fy;
            const BoxRow box(room, g, y);
            auto* out = labels.ptr<std::uint8_t>(y);
            auto* wall_like = mask ? wall_mask.ptr<std::uint8_t>(y) : nullptr;
            const auto* measured = depth ? depth_mm.ptr<std::uint16_t>(y) : nullptr;
            for (int x = static_cast<int>(d.bbox[0]); x <= static_cast<int>(std::ceil(d.bbox[2])) && x < labels.cols; ++x) {
                float inverse = 0;
                const int surface = box.nearest(x, inverse);
                if (surface < 0 || box.wall[surface] != d.wall) continue;
                const double z = 1.0 / inverse;
                // Clutter stays clutter unless nothing measured it in front of the closed door's plane (the
                // room's labels call a patch set in a wall, or a plain patch, clutter: on a door found by
                // its outline it is a mark of the door).
                if (out[x] == kLabelClutter &&
                    (d.state != DoorState::closed || measured == nullptr ||
                     (measured[x] != 0 && std::abs(measured[x] * 1e-3 - z) > std::max(tolerance_m_, tolerance_rel_ * z))))
                    continue;
                const cv::Vec3d p((x - g.cx) / g.fx * z, ry * z, z);
                const double along = f.along.dot(p), above = up.dot(p) + floor.d;
                if (along >= d.along0_m && along <= d.along1_m && above >= bottom && above <= bottom + d.height_m) {
                    out[x] = inside;
                    if (mask) wall_like[x] = 0;
                }
            }
        }
    }
}

}  // namespace roomsense::algo
