#include "hal/source/sim/raycast.hpp"

#include <algorithm>
#include <cmath>

namespace roomsense::hal::sim {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kEps = 1e-7;

// Exit of a ray that starts inside [lo, hi]: parameter and face (axis 0..2, side 0 = lo, 1 = hi).
double exit_box(const V3& lo, const V3& hi, const V3& o, const V3& d, int& axis, int& side) {
    double best = kInf;
    axis = 0;
    side = 0;
    for (int i = 0; i < 3; ++i) {
        const double di = d[i];
        if (di > kEps) {
            const double t = (hi[i] - o[i]) / di;
            if (t < best) best = t, axis = i, side = 1;
        } else if (di < -kEps) {
            const double t = (lo[i] - o[i]) / di;
            if (t < best) best = t, axis = i, side = 0;
        }
    }
    return best;
}

// Slab test of an axis-aligned box; true when [t_near, t_far] meets (t_min, t_max).
bool slab(const V3& lo, const V3& hi, const V3& o, const V3& d, double t_min, double t_max) {
    double t0 = t_min, t1 = t_max;
    for (int i = 0; i < 3; ++i) {
        if (std::abs(d[i]) < 1e-12) {
            if (o[i] < lo[i] || o[i] > hi[i]) return false;
            continue;
        }
        double a = (lo[i] - o[i]) / d[i], b = (hi[i] - o[i]) / d[i];
        if (a > b) std::swap(a, b);
        t0 = std::max(t0, a);
        t1 = std::min(t1, b);
        if (t0 > t1) return false;
    }
    return true;
}

// Which main-room wall an exit face is, or 4 = floor, 5 = ceiling.
int shell_face(int axis, int side) {
    if (axis == 2) return side == 0 ? 4 : 5;
    if (axis == 1) return side == 0 ? 0 : 2;
    return side == 0 ? 3 : 1;
}

}  // namespace

RayCaster::RayCaster(const Scene& scene)
    : scene_(scene), space_opening_(scene.spaces.size(), -1), object_boxes_(scene.objects.size()) {
    for (std::size_t i = 0; i < scene.openings.size(); ++i)
        if (scene.openings[i].space >= 0)
            space_opening_[static_cast<std::size_t>(scene.openings[i].space)] = static_cast<int>(i);
    for (std::size_t i = 0; i < scene.boxes.size(); ++i) {
        const int obj = scene.boxes[i].object;
        (obj >= 0 ? object_boxes_[static_cast<std::size_t>(obj)] : loose_boxes_).push_back(static_cast<int>(i));
    }
}

bool RayCaster::hit_box(const Box& b, const V3& o, const V3& d, double t_max, Hit& h) const {
    const V3 p = o - b.center;
    const V3 lp{b.cos_yaw * p.x + b.sin_yaw * p.y, -b.sin_yaw * p.x + b.cos_yaw * p.y, p.z};
    const V3 ld{b.cos_yaw * d.x + b.sin_yaw * d.y, -b.sin_yaw * d.x + b.cos_yaw * d.y, d.z};
    double t_near = -kInf, t_far = kInf;
    int axis = -1;
    for (int i = 0; i < 3; ++i) {
        const double hi = b.half[i];
        if (std::abs(ld[i]) < 1e-12) {
            if (std::abs(lp[i]) > hi) return false;
            continue;
        }
        double a = (-hi - lp[i]) / ld[i], c = (hi - lp[i]) / ld[i];
        if (a > c) std::swap(a, c);
        if (a > t_near) t_near = a, axis = i;
        t_far = std::min(t_far, c);
        if (t_near > t_far) return false;
    }
    if (axis < 0 || t_near <= 1e-6 || t_near >= t_max) return false;
    const V3 q = lp + ld * t_near;
    V3 ln{0, 0, 0};
    ln.at(axis) = ld[axis] > 0 ? -1.0 : 1.0;
    h.t = t_near;
    h.point = o + d * t_near;
    h.normal = {b.cos_yaw * ln.x - b.sin_yaw * ln.y, b.sin_yaw * ln.x + b.cos_yaw * ln.y, ln.z};
    if (axis == 0) h.u = q.y + b.half.y, h.v = q.z + b.half.z;
    else if (axis == 1)
        h.u = q.x + b.half.x, h.v = q.z + b.half.z;
    else
        h.u = q.x + b.half.x, h.v = q.y + b.half.y;
    h.surface = &b.surface;
    h.space = b.space;
    h.opening = b.space > 0 ? space_opening_[static_cast<std::size_t>(b.space)] : -1;
    return true;
}

void RayCaster::hit_space_from_inside(int space, const V3& o, const V3& d, int opening, Hit& h) const {
    const Space& s = scene_.spaces[static_cast<std::size_t>(space)];
    int axis = 0, side = 0;
    const double t = exit_box(s.lo, s.hi, o, d, axis, side);
    const int face = shell_face(axis, side);
    h.t = t;
    h.point = o + d * t;
    h.normal = {0, 0, 0};
    h.normal.at(axis) = side == 0 ? 1.0 : -1.0;
    h.surface = face == 4 ? &s.floor : face == 5 ? &s.ceiling : &s.wall[face];
    h.u = axis == 0 ? h.point.y : h.point.x;
    h.v = axis == 2 ? h.point.y : h.point.z;
    h.space = space;
    h.opening = opening;
    h.box = -1;
}

void RayCaster::hit_shell(const V3& o, const V3& d, Hit& h) const {
    const Space& room = scene_.spaces[0];
    int axis = 0, side = 0;
    const double t = exit_box(room.lo, room.hi, o, d, axis, side);
    const int face = shell_face(axis, side);
    const V3 p = o + d * t;
    if (face < 4) {
        const double u = (face == 0 || face == 2) ? p.x : p.y;
        for (std::size_t k = 0; k < scene_.openings.size(); ++k) {
            const Opening& op = scene_.openings[k];
            if (op.wall != face || u < op.u0 || u > op.u1 || p.z < op.z0 || p.z > op.z1) continue;
            // Through the opening: the tunnel in the wall's thickness.
            const double thick = scene_.wall_thickness_m[face];
            V3 lo, hi;
            const double W = room.hi.x, D = room.hi.y;
            switch (face) {
                case 0: lo = {op.u0, -thick, op.z0}, hi = {op.u1, 0, op.z1}; break;
                case 1: lo = {W, op.u0, op.z0}, hi = {W + thick, op.u1, op.z1}; break;
                case 2: lo = {op.u0, D, op.z0}, hi = {op.u1, D + thick, op.z1}; break;
                default: lo = {-thick, op.u0, op.z0}, hi = {0, op.u1, op.z1}; break;
            }
            int ta = 0, ts = 0;
            const double t_exit = exit_box(lo, hi, p, d, ta, ts);
            const V3 outward = -wall_inward_normal(face);
            const double speed = dot(outward, d);  // > 0: the ray leaves the room here
            const bool far_face = ta == (face == 0 || face == 2 ? 1 : 0);
            if ((op.kind == OpeningKind::DoorClosed || op.kind == OpeningKind::Window) && speed > 0) {
                const double t_end = op.recess_m / speed;
                if (t_end <= t_exit) {
                    h.t = t + t_end;
                    h.point = o + d * h.t;
                    h.normal = wall_inward_normal(face);
                    h.u = u - op.u0;
                    h.v = h.point.z - op.z0;
                    h.surface = &op.end;
                    h.space = 0;
                    h.opening = static_cast<int>(k);
                    h.box = -1;
                    return;
                }
            }
            if (far_face && op.space >= 0) {
                hit_space_from_inside(op.space, p + d * t_exit, d, static_cast<int>(k), h);
                h.t += t + t_exit;
                return;
            }
            // A jamb, head or sill inside the wall.
            h.t = t + t_exit;
            h.point = o + d * h.t;
            h.normal = {0, 0, 0};
            h.normal.at(ta) = ts == 0 ? 1.0 : -1.0;
            h.u = ta == 2 ? (face == 0 || face == 2 ? h.point.x : h.point.y) : (ta == 0 ? h.point.y : h.point.x);
            h.v = ta == 2 ? (face == 0 || face == 2 ? h.point.y : h.point.x) : h.point.z;
            h.surface = far_face ? &op.end : &op.lining;
            h.space = 0;
            h.opening = static_cast<int>(k);
            h.box = -1;
            return;
        }
    }
    h.t = t;
    h.point = p;
    h.normal = {0, 0, 0};
    h.normal.at(axis) = side == 0 ? 1.0 : -1.0;
    h.surface = face == 4 ? &room.floor : face == 5 ? &room.ceiling : &room.wall[face];
    h.u = axis == 0 ? p.y : p.x;
    h.v = axis == 2 ? p.y : p.z;
    h.space = 0;
    h.opening = -1;
    h.box = -1;
}

Hit RayCaster::cast(const V3& origin, const V3& dir) const {
    Hit best;
    hit_shell(origin, dir, best);
    auto try_box = [&](int i) {
        Hit h;
        if (hit_box(scene_.boxes[static_cast<std::size_t>(i)], origin, dir, best.t, h)) {
            h.box = i;
            best = h;
        }
    };
    for (std::size_t k = 0; k < object_boxes_.size(); ++k) {
        const Object& obj = scene_.objects[k];
        if (!slab(obj.lo, obj.hi, origin, dir, 0.0, best.t)) continue;
        for (int i : object_boxes_[k]) try_box(i);
    }
    for (int i : loose_boxes_) try_box(i);
    return best;
}

bool RayCaster::occluded(const V3& from, const V3& to) const {
    const V3 d = to - from;
    auto blocks = [&](int i) {
        const Box& b = scene_.boxes[static_cast<std::size_t>(i)];
        if (b.surface.material == Material::LampShade) return false;
        Hit h;
        return hit_box(b, from, d, 1.0 - 1e-4, h) && h.t > 1e-4;
    };
    for (std::size_t k = 0; k < object_boxes_.size(); ++k) {
        const Object& obj = scene_.objects[k];
        if (!slab(obj.lo, obj.hi, from, d, 1e-4, 1.0 - 1e-4)) continue;
        for (int i : object_boxes_[k])
            if (blocks(i)) return true;
    }
    for (int i : loose_boxes_)
        if (blocks(i)) return true;
    return false;
}

}  // namespace roomsense::hal::sim
