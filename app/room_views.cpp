#include "app/room_views.hpp"

#include "app/dump_views.hpp"

#include "algo/geometry/depth_edges.hpp"
#include "algo/room/room_model.hpp"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

namespace roomsense::app {
namespace {

using algo::RoomModel;

const cv::Scalar kRoomEdgeColour(60, 255, 60);  // BGR: the cuboid's edges
const cv::Scalar kWhite(255, 255, 255);

// The room's surfaces in the order of the ray-cast ids: floor, ceiling, walls.
struct BoxSurface {
    cv::Vec3d n;
    double d = 0;
};
int box_surfaces(const RoomModel& room, BoxSurface* out) {
    int count = 0;
    if (room.has_floor) out[count++] = {room.floor.plane.n, room.floor.plane.d};
    if (room.has_ceiling) out[count++] = {room.ceiling.plane.n, room.ceiling.plane.d};
    for (int i = 0; i < room.wall_count; ++i) out[count++] = {room.walls[i].plane.n, room.walls[i].plane.d};
    return count;
}

// For every pixel, the first surface of the box alone along its ray (1.., 0 = none): seen from inside,
// the ray leaves the box through the nearest surface it faces (RoomBuilder::label without the depth).
cv::Mat box_surface_ids(const RoomModel& room, const algo::RectifiedGeometry& g, cv::Size size) {
    BoxSurface s[algo::kMaxRoomWalls + 2];
    const int count = box_surfaces(room, s);
    cv::Mat ids(size, CV_8UC1, cv::Scalar(0));
    for (int y = 0; y < size.height; ++y) {
        auto* out = ids.ptr<std::uint8_t>(y);
        const double ry = (y - g.cy) / g.fy;
        for (int x = 0; x < size.width; ++x) {
            const cv::Vec3d ray((x - g.cx) / g.fx, ry, 1.0);
            double nearest = 0;
            for (int k = 0; k < count; ++k) {
                const double facing = s[k].n.dot(ray);
                if (facing >= -1e-9) continue;
                const double z = -s[k].d / facing;
                if (out[x] == 0 || z < nearest) nearest = z, out[x] = static_cast<std::uint8_t>(k + 1);
            }
        }
    }
    return ids;
}

std::string metres(double m) {
    if (m <= 0) return "-";
    char text[32];
    std::snprintf(text, sizeof text, "%.2f m", m);
    return text;
}

cv::Scalar door_colour(algo::DoorState s) {
    return s == algo::DoorState::open ? cv::Scalar(255, 255, 0) : s == algo::DoorState::closed ? cv::Scalar(255, 0, 255)
                                                                                             : cv::Scalar(0, 150, 255);
}

const char* door_name(algo::DoorState s) {
    return s == algo::DoorState::open ? "open door" : s == algo::DoorState::closed ? "closed door" : "open boundary";
}

std::string legend(const RoomModel& r) {
    char text[256];
    const std::string floor = r.has_floor ? "d=" + metres(r.floor.plane.d) : "-";
    const std::string ceiling = r.has_ceiling ? "d=" + metres(r.ceiling.plane.d) : "-";
    std::string camera = "-";
    if (r.has_floor) {
        char c[96];
        std::snprintf(c, sizeof c, "%s pitch %.1f roll %.1f deg", metres(r.camera_height_m).c_str(), r.pitch_deg,
                      r.roll_deg);
        camera = c;
    }
    std::snprintf(text, sizeof text, "floor %s  walls %d  ceiling %s  height %s  camera %s", floor.c_str(),
                  r.wall_count, ceiling.c_str(), metres(r.height_m).c_str(), camera.c_str());
    return text;
}

// Text on a darkened strip across the image at `baseline` (px), scaled to fit its width.
void text_line(cv::Mat& view, const std::string& text, int baseline, double scale) {
    int base = 0;
    cv::Size size = cv::getTextSize(text, cv::FONT_HERSHEY_SIMPLEX, scale, 1, &base);
    if (size.width > view.cols - 8) {
        scale *= static_cast<double>(view.cols - 8) / size.width;
        size = cv::getTextSize(text, cv::FONT_HERSHEY_SIMPLEX, scale, 1, &base);
    }
    const cv::Rect strip(0, std::max(0, baseline - size.height - 4), view.cols,
                         std::min(view.rows - std::max(0, baseline - size.height - 4), size.height + base + 7));
    if (strip.height > 0) view(strip) *= 0.35;
    cv::putText(view, text, cv::Point(4, baseline), cv::FONT_HERSHEY_SIMPLEX, scale, kWhite, 1, cv::LINE_AA);
}

cv::Mat bgr_of(const cv::Mat& image) {
    cv::Mat bgr;
    if (image.channels() == 1) cv::cvtColor(image, bgr, cv::COLOR_GRAY2BGR);
    else
        bgr = image.clone();
    return bgr;
}

}  // namespace

cv::Mat room_overlay(const algo::FrameContext& frame, const algo::RectifiedGeometry& g) {
    cv::Mat view = bgr_of(frame.rectified_left);
    const cv::Size size = view.size();

    // The pixel classes at 35 %, unknown left as it is.
    if (frame.labels.size() == size)
        for (int y = 0; y < size.height; ++y) {
            const auto* l = frame.labels.ptr<std::uint8_t>(y);
            auto* out = view.ptr<cv::Vec3b>(y);
            for (int x = 0; x < size.width; ++x) {
                if (l[x] == algo::kLabelUnknown) continue;
                const cv::Scalar c = class_colour(l[x]);
                for (int k = 0; k < 3; ++k) out[x][k] = cv::saturate_cast<std::uint8_t>(0.65 * out[x][k] + 0.35 * c[k]);
            }
        }

    // The outlines of the planes' cells: the cell borders between different planes (or none), white.
    const int s = frame.plane_cell_px;
    if (s > 0 && !frame.plane_cells.empty()) {
        const cv::Mat& cells = frame.plane_cells;
        auto plane_at = [&](int cx, int cy) {
            return cx < 0 || cy < 0 || cx >= cells.cols || cy >= cells.rows ? 0 : cells.at<std::uint8_t>(cy, cx);
        };
        for (int cy = 0; cy <= cells.rows; ++cy)
            for (int cx = 0; cx <= cells.cols; ++cx) {
                const int here = plane_at(cx, cy);
                const int left = plane_at(cx - 1, cy), up = plane_at(cx, cy - 1);
                const int x0 = std::min(cx * s, size.width - 1), y0 = std::min(cy * s, size.height - 1);
                if (here != left && (here != 0 || left != 0))
                    cv::line(view, cv::Point(x0, cy * s), cv::Point(x0, std::min((cy + 1) * s, size.height) - 1),
                             kWhite);
                if (here != up && (here != 0 || up != 0))
                    cv::line(view, cv::Point(cx * s, y0), cv::Point(std::min((cx + 1) * s, size.width) - 1, y0),
                             kWhite);
            }
    }

    // The depth edges in seed 002's colours, thin: the stage writes them as 2 x 2 blocks (its half-
    // resolution grid), drawn here as 1 px lines, each block a pixel joined to its edge neighbours.
    if (frame.edge_labels.size() == size) {
        const cv::Vec3b colours[algo::kEdgeClasses] = {
            {0, 0, 0}, {0, 0, 255}, {0, 0, 160}, {255, 96, 0}, {0, 230, 255}};
        const int gw = (size.width + 1) / 2, gh = (size.height + 1) / 2;
        cv::Mat grid(gh, gw, CV_8UC1, cv::Scalar(0));  // a block's class: any of its pixels'
        for (int y = 0; y < size.height; ++y) {
            const auto* c = frame.edge_labels.ptr<std::uint8_t>(y);
            auto* g2 = grid.ptr<std::uint8_t>(y / 2);
            for (int x = 0; x < size.width; ++x)
                if (c[x] != algo::kEdgeNone && c[x] < algo::kEdgeClasses) g2[x / 2] = c[x];
        }
        auto put = [&](int x, int y, std::uint8_t c) {
            if (x < size.width && y < size.height) view.at<cv::Vec3b>(y, x) = colours[c];
        };
        for (int j = 0; j < gh; ++j)
            for (int i = 0; i < gw; ++i) {
                const std::uint8_t c = grid.at<std::uint8_t>(j, i);
                if (c == 0) continue;
                put(2 * i, 2 * j, c);
                const bool right = i + 1 < gw && grid.at<std::uint8_t>(j, i + 1) != 0;
                const bool below = j + 1 < gh && grid.at<std::uint8_t>(j + 1, i) != 0;
                if (right) put(2 * i + 1, 2 * j, c);
                if (below) put(2 * i, 2 * j + 1, c);
                if (!right && !below && i + 1 < gw && j + 1 < gh && grid.at<std::uint8_t>(j + 1, i + 1) != 0)
                    put(2 * i + 1, 2 * j + 1, c);
                if (!below && i > 0 && j + 1 < gh && grid.at<std::uint8_t>(j + 1, i - 1) != 0 &&
                    grid.at<std::uint8_t>(j, i - 1) == 0)
                    put(2 * i - 1, 2 * j + 1, c);
            }
    }

    // The room's edges, on top: where the box's ray-cast changes surface.
    if (frame.room.found) {
        const cv::Mat ids = box_surface_ids(frame.room, g, size);
        cv::Mat edge(size, CV_8UC1, cv::Scalar(0));
        for (int y = 0; y < size.height; ++y) {
            const auto* id = ids.ptr<std::uint8_t>(y);
            const auto* below = ids.ptr<std::uint8_t>(std::min(y + 1, size.height - 1));
            auto* e = edge.ptr<std::uint8_t>(y);
            for (int x = 0; x < size.width; ++x) {
                const int right = id[std::min(x + 1, size.width - 1)];
                if (id[x] == 0) continue;
                if ((right != 0 && right != id[x]) || (below[x] != 0 && below[x] != id[x])) e[x] = 255;
            }
        }
        cv::dilate(edge, edge, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(3, 3)));
        view.setTo(kRoomEdgeColour, edge);
    }

    // Doors and openings: the rectangle on its wall, projected (open cyan, closed magenta, boundary
    // orange), with its state and width.
    const double scale = std::clamp(size.width / 1100.0, 0.3, 0.8);
    for (int i = 0; i < frame.doors.count; ++i) {
        const algo::Door& d = frame.doors.doors[i];
        if (!d.in_view) continue;  // a fused room's door seen earlier, out of this view
        const cv::Scalar colour = door_colour(d.state);
        for (int side = 0; side < 4; ++side) {
            const cv::Vec3d& a = d.corners[side];
            const cv::Vec3d& b = d.corners[(side + 1) % 4];
            std::vector<cv::Point> line;  // sampled, the part in front of the camera
            for (int t = 0; t <= 32; ++t) {
                const cv::Vec3d q = a + (b - a) * (t / 32.0);
                if (q[2] < 0.05) continue;
                line.emplace_back(static_cast<int>(std::lround(g.fx * q[0] / q[2] + g.cx)),
                                  static_cast<int>(std::lround(g.fy * q[1] / q[2] + g.cy)));
            }
            if (line.size() >= 2) cv::polylines(view, line, false, colour, 2, cv::LINE_AA);
        }
        char text[48];
        std::snprintf(text, sizeof text, "%s %.2f m", door_name(d.state), d.width_m);
        const cv::Point at(static_cast<int>(d.bbox[0]) + 3, std::max(static_cast<int>(d.bbox[1]) + 14, static_cast<int>(std::lround(22 * scale / 0.55)) + 20));
        cv::putText(view, text, at, cv::FONT_HERSHEY_SIMPLEX, scale, colour, 1, cv::LINE_AA);
    }
    const int legend_px = static_cast<int>(std::lround(22 * scale / 0.55));
    text_line(view, legend(frame.room), legend_px, scale);
    if (frame.function_ran) {  // what the room is for, and over how many frames it was fused
        char text[160];
        std::snprintf(text, sizeof text, "type %s (%.2f, rule %s)", algo::room_type_name(frame.function.type),
                      frame.function.confidence, algo::function_rule_name(frame.function.rule));
        std::string line = text;
        if (frame.room_map != nullptr) line += ", " + std::to_string(frame.room_map->stats().frames_fused) + " frames fused";
        text_line(view, line, 2 * legend_px + 2, scale * 0.85);
    }
    if (frame.doors.count > 0)
        text_line(view, "doors: open cyan, closed magenta, open boundary orange", size.height - 6 - static_cast<int>(std::lround(22 * scale / 0.55)),
                  scale * 0.85);
    text_line(view, "room edges green, occluding red, convex blue, concave yellow, plane cells white", size.height - 6,
              scale * 0.85);
    return view;
}

cv::Mat room_topview(const algo::FrameContext& frame, const algo::RectifiedGeometry& g) {
    constexpr int kPx = 480;
    constexpr int kTitlePx = 26;
    const RoomModel& room = frame.room;
    cv::Mat view(kPx, kPx, CV_8UC3, cv::Scalar(24, 24, 24));

    // The horizontal basis: ey along the Manhattan direction nearest the optical axis (the camera's
    // forward, levelled, without walls), ex = ey x up (the camera's right side).
    cv::Vec3d up = room.up;
    up /= std::max(1e-9, cv::norm(up));
    cv::Vec3d forward = cv::Vec3d(0, 0, 1) - up * up[2];
    forward /= std::max(1e-9, cv::norm(forward));
    cv::Vec3d ey = forward;
    if (room.found && room.wall_count > 0) {
        int best = 0;
        for (int k = 1; k < 4; ++k)
            if (room.directions[k].dot(forward) > room.directions[best].dot(forward)) best = k;
        ey = room.directions[best] - up * up.dot(room.directions[best]);
        ey /= std::max(1e-9, cv::norm(ey));
    }
    const cv::Vec3d ex = ey.cross(up);
    auto plan = [&](const cv::Vec3d& p) { return cv::Point2d(p.dot(ex), p.dot(ey)); };

    // The measured points (every 4th pixel of every 4th row), their plan positions and classes.
    struct Dot {
        cv::Point2d p;
        std::uint8_t label;
    };
    std::vector<Dot> dots;
    const bool labelled = frame.labels.size() == frame.depth_mm.size();
    for (int y = 0; y < frame.depth_mm.rows; y += 4) {
        const auto* depth = frame.depth_mm.ptr<std::uint16_t>(y);
        const auto* label = labelled ? frame.labels.ptr<std::uint8_t>(y) : nullptr;
        for (int x = 0; x < frame.depth_mm.cols; x += 4) {
            if (depth[x] == 0) continue;
            const double z = depth[x] * 1e-3;
            const cv::Vec3d p((x - g.cx) / g.fx * z, (y - g.cy) / g.fy * z, z);
            dots.push_back({plan(p), labelled ? label[x] : std::uint8_t{0}});
        }
    }

    // The walls' lines in the plan: n_h . q + d = 0 (n levelled).
    struct WallLine {
        cv::Point2d n;
        double d;
        int id;  // index into the room's walls (its JSON id)
    };
    std::vector<WallLine> walls;
    for (int i = 0; i < room.wall_count; ++i) {
        const cv::Point2d n = plan(room.walls[i].plane.n);
        const double len = std::hypot(n.x, n.y);
        if (len < 0.5) continue;  // not a vertical plane: no line
        walls.push_back({n / len, room.walls[i].plane.d / len, i});
    }

    // The camera's path over the sequence (the fuse stage's), in this frame's plan; `room_begin`: the first
    // position in the current room.
    std::vector<cv::Point2d> path;
    int room_begin = 0;
    if (frame.room_map != nullptr) {
        const algo::RoomMap& map = *frame.room_map;
        const cv::Matx33d Rt = map.pose().R.t();
        for (int i = 0; i < map.path_count(); ++i) path.push_back(plan(Rt * (map.path(i) - map.pose().position)));
        room_begin = std::max(0, map.room_path_start());
    }

    // The extent: the camera, the walls' feet, the path and the bulk of the points (2nd..98th percentile), 0.5 m more.
    double x_lo = -1, x_hi = 1, y_lo = -0.5, y_hi = 1.5;
    if (!dots.empty()) {
        std::vector<double> xs, ys;
        for (const Dot& d : dots) xs.push_back(d.p.x), ys.push_back(d.p.y);
        auto pct = [](std::vector<double>& v, double q) {
            const auto k = static_cast<std::size_t>(q * static_cast<double>(v.size() - 1));
            std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
            return v[k];
        };
        x_lo = std::min(x_lo, pct(xs, 0.02)), x_hi = std::max(x_hi, pct(xs, 0.98));
        y_lo = std::min(y_lo, pct(ys, 0.02)), y_hi = std::max(y_hi, pct(ys, 0.98));
    }
    for (const WallLine& w : walls) {  // the wall's foot nearest the camera
        const cv::Point2d foot = -w.d * w.n;
        x_lo = std::min(x_lo, foot.x), x_hi = std::max(x_hi, foot.x);
        y_lo = std::min(y_lo, foot.y), y_hi = std::max(y_hi, foot.y);
    }
    for (const cv::Point2d& q : path) {
        x_lo = std::min(x_lo, q.x), x_hi = std::max(x_hi, q.x);
        y_lo = std::min(y_lo, q.y), y_hi = std::max(y_hi, q.y);
    }
    x_lo = std::max(x_lo, -12.0) - 0.5, x_hi = std::min(x_hi, 12.0) + 0.5;
    y_lo = std::max(y_lo, -12.0) - 0.5, y_hi = std::min(y_hi, 12.0) + 0.5;
    const int margin = 30;
    const double span_px = kPx - 2 * margin;
    const double scale = std::min(span_px / (x_hi - x_lo), (span_px - kTitlePx) / (y_hi - y_lo));  // px per m
    const double x_mid = 0.5 * (x_lo + x_hi), y_mid = 0.5 * (y_lo + y_hi);
    const double centre_v = margin + kTitlePx + 0.5 * (span_px - kTitlePx);
    auto px = [&](const cv::Point2d& q) {  // +y up the image
        return cv::Point2d(kPx / 2.0 + (q.x - x_mid) * scale, centre_v - (q.y - y_mid) * scale);
    };
    auto ipx = [&](const cv::Point2d& q) {
        const cv::Point2d p = px(q);
        return cv::Point(static_cast<int>(std::lround(p.x)), static_cast<int>(std::lround(p.y)));
    };
    // The plan's visible bounds in metres.
    const double vx_lo = x_mid - (kPx / 2.0) / scale, vx_hi = x_mid + (kPx / 2.0) / scale;
    const double vy_lo = y_mid - (kPx - centre_v) / scale, vy_hi = y_mid + centre_v / scale;

    // The metre grid, its labels on the left and bottom edges.
    const cv::Scalar grid(60, 60, 60), axis(110, 110, 110), label_colour(170, 170, 170);
    for (int m = static_cast<int>(std::ceil(vx_lo)); m <= static_cast<int>(std::floor(vx_hi)); ++m) {
        const int x = ipx({static_cast<double>(m), 0}).x;
        cv::line(view, {x, kTitlePx}, {x, kPx - 1}, m == 0 ? axis : grid);
        const std::string label = std::to_string(m);  // centred under its line
        int base = 0;
        const int half = cv::getTextSize(label, cv::FONT_HERSHEY_PLAIN, 0.8, 1, &base).width / 2;
        cv::putText(view, label, {x - half, kPx - 6}, cv::FONT_HERSHEY_PLAIN, 0.8, label_colour);
    }
    for (int m = static_cast<int>(std::ceil(vy_lo)); m <= static_cast<int>(std::floor(vy_hi)); ++m) {
        const int y = ipx({0, static_cast<double>(m)}).y;
        if (y < kTitlePx) continue;
        cv::line(view, {0, y}, {kPx - 1, y}, m == 0 ? axis : grid);
        if (y > kTitlePx + 24)  // clear of the axis's name
            cv::putText(view, std::to_string(m), {3, y - 3}, cv::FONT_HERSHEY_PLAIN, 0.8, label_colour);
    }
    cv::putText(view, "x (m)", {kPx - 48, kPx - 20}, cv::FONT_HERSHEY_PLAIN, 0.9, label_colour);
    cv::putText(view, "y (m)", {3, kTitlePx + 14}, cv::FONT_HERSHEY_PLAIN, 0.9, label_colour);

    // The points, faint: each adds a quarter of its class's colour (unknown: grey).
    cv::Mat layer(view.size(), CV_32FC3, cv::Scalar::all(0));
    for (const Dot& d : dots) {
        const cv::Point p = ipx(d.p);
        if (p.x < 0 || p.y < kTitlePx || p.x >= kPx || p.y >= kPx) continue;
        const cv::Scalar c = d.label == algo::kLabelUnknown ? cv::Scalar(150, 150, 150) : class_colour(d.label);
        layer.at<cv::Vec3f>(p) +=
            cv::Vec3f(static_cast<float>(c[0]), static_cast<float>(c[1]), static_cast<float>(c[2])) * 0.25f;
    }
    for (int y = 0; y < kPx; ++y) {
        auto* out = view.ptr<cv::Vec3b>(y);
        const auto* add = layer.ptr<cv::Vec3f>(y);
        for (int x = 0; x < kPx; ++x)
            for (int k = 0; k < 3; ++k) out[x][k] = cv::saturate_cast<std::uint8_t>(out[x][k] + add[x][k]);
    }

    // The walls: the line clipped to the box of the other walls (and the view), thin; the stretch its
    // measured points (within 10 cm of it) span, thick.
    for (std::size_t i = 0; i < walls.size(); ++i) {
        const WallLine& w = walls[i];
        const cv::Point2d dir(-w.n.y, w.n.x), p0 = -w.d * w.n;
        double t_lo = -1e3, t_hi = 1e3;
        for (std::size_t j = 0; j < walls.size(); ++j) {  // inside: n_j . (p0 + t dir) + d_j >= 0
            if (j == i) continue;
            const double a = walls[j].n.dot(dir), b = walls[j].n.dot(p0) + walls[j].d;
            if (std::abs(a) < 0.3) continue;  // parallel
            if (a > 0) t_lo = std::max(t_lo, -b / a);
            else
                t_hi = std::min(t_hi, -b / a);
        }
        // ... and the view's bounds.
        auto clip_axis = [&](double p, double v, double lo, double hi) {
            if (std::abs(v) < 1e-9) return;
            double a = (lo - p) / v, b = (hi - p) / v;
            if (a > b) std::swap(a, b);
            t_lo = std::max(t_lo, a), t_hi = std::min(t_hi, b);
        };
        clip_axis(p0.x, dir.x, vx_lo, vx_hi);
        clip_axis(p0.y, dir.y, vy_lo, vy_hi);
        const cv::Scalar colour = class_colour(algo::kLabelWall);
        if (t_hi > t_lo) cv::line(view, ipx(p0 + t_lo * dir), ipx(p0 + t_hi * dir), colour, 1, cv::LINE_AA);
        std::vector<double> along;
        for (const Dot& d : dots)
            if (std::abs(w.n.dot(d.p) + w.d) < 0.1) along.push_back(dir.dot(d.p - p0));
        if (along.size() >= 10) {
            std::sort(along.begin(), along.end());
            const double a = std::max(along[along.size() / 50], t_lo),
                         b = std::min(along[along.size() - 1 - along.size() / 50], t_hi);
            if (b > a) cv::line(view, ipx(p0 + a * dir), ipx(p0 + b * dir), cv::Scalar(255, 170, 80), 3, cv::LINE_AA);
        }
        char name[24];
        std::snprintf(name, sizeof name, "w%d", w.id);
        const double tm = t_hi > t_lo ? 0.5 * (t_lo + t_hi) : 0.0;
        cv::putText(view, name, ipx(p0 + tm * dir + 0.25 * w.n), cv::FONT_HERSHEY_PLAIN, 0.9,
                    cv::Scalar(255, 200, 120));
    }

    // Doors and openings: their stretch of the wall line, thick, in the overlay's colours.
    for (int i = 0; i < frame.doors.count; ++i) {
        const algo::Door& d = frame.doors.doors[i];
        cv::line(view, ipx(plan(d.corners[0])), ipx(plan(d.corners[1])), door_colour(d.state), 5, cv::LINE_AA);
    }

    // The path: through earlier rooms dim, through this one bright, a dot a frame.
    for (std::size_t i = 0; i < path.size(); ++i) {
        const bool here = static_cast<int>(i) >= room_begin;
        const cv::Scalar colour = here ? cv::Scalar(60, 230, 255) : cv::Scalar(40, 110, 130);
        if (i > 0) cv::line(view, ipx(path[i - 1]), ipx(path[i]), colour, 1, cv::LINE_AA);
        cv::circle(view, ipx(path[i]), 2, colour, cv::FILLED, cv::LINE_AA);
    }

    // The camera at the origin: its optical axis and its horizontal field of view.
    const cv::Point cam = ipx({0, 0});
    const double reach = 2.0 * std::max(vx_hi - vx_lo, vy_hi - vy_lo);
    const cv::Vec3d rays[2] = {cv::Vec3d(-g.cx / g.fx, 0, 1), cv::Vec3d((g.image_size.width - 1 - g.cx) / g.fx, 0, 1)};
    for (const cv::Vec3d& r : rays) {
        cv::Point2d q = plan(r);
        q /= std::max(1e-9, std::hypot(q.x, q.y));
        cv::line(view, cam, ipx(q * reach), cv::Scalar(0, 200, 255), 1, cv::LINE_AA);
    }
    cv::Point2d axis_dir = plan(cv::Vec3d(0, 0, 1));
    axis_dir /= std::max(1e-9, std::hypot(axis_dir.x, axis_dir.y));
    cv::arrowedLine(view, cam, ipx(axis_dir * 0.6), cv::Scalar(0, 200, 255), 2, cv::LINE_AA, 0, 0.3);
    cv::circle(view, cam, 5, cv::Scalar(0, 200, 255), cv::FILLED, cv::LINE_AA);

    // The title.
    cv::rectangle(view, cv::Rect(0, 0, kPx, kTitlePx), cv::Scalar(0, 0, 0), cv::FILLED);
    std::string title;
    if (!room.found) title = "no room";
    else
        title = "width " + metres(room.width_m) + "  depth " + metres(room.depth_m) + "  height " +
                metres(room.height_m) + "  walls " + std::to_string(room.wall_count);
    if (frame.room_map != nullptr && frame.room_map->stats().frames_fused > 1)
        title += "  (" + std::to_string(frame.room_map->stats().frames_fused) + " frames)";
    cv::putText(view, title, {6, 18}, cv::FONT_HERSHEY_SIMPLEX, 0.5, kWhite, 1, cv::LINE_AA);
    return view;
}

}  // namespace roomsense::app
