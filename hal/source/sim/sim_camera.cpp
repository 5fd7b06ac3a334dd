#include "hal/source/sim/sim_camera.hpp"

#include "hal/source/sim/noise.hpp"

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>

namespace roomsense::hal::sim {
namespace {

// Triangular distribution on [a, b] with mode c.
double triangular(std::mt19937& g, double a, double c, double b) {
    const double u = std::uniform_real_distribution<double>(0, 1)(g);
    const double f = (c - a) / (b - a);
    return u < f ? a + std::sqrt(u * (b - a) * (c - a)) : b - std::sqrt((1 - u) * (b - a) * (b - c));
}

}  // namespace

SimCamera::SimCamera(const SimOptions& options) : options_(options) {
    if (options.width < 32 || options.height < 24 || options.width > 4096 || options.height > 4096)
        throw std::invalid_argument("sim image size must be 32x24 .. 4096x4096");
    if (!(options.hfov_deg >= 30 && options.hfov_deg <= 120))
        throw std::invalid_argument("sim.hfov_deg must be 30..120");
    if (!(options.baseline_m > 0)) throw std::invalid_argument("sim.baseline_m must be > 0");
    scene_ = std::make_unique<Scene>(generate_scene(options.scene));
    intrinsics_.width = options.width;
    intrinsics_.height = options.height;
    intrinsics_.fx = intrinsics_.fy = (options.width / 2.0) / std::tan(deg(options.hfov_deg) / 2.0);
    // Pixel centres are integers and (0, 0) is the top-left pixel's centre.
    intrinsics_.cx = options.width / 2.0 - 0.5;
    intrinsics_.cy = options.height / 2.0 - 0.5;
    renderer_ = std::make_unique<Renderer>(*scene_, intrinsics_);
    choose_start_pose(options.scene.seed);
    // Auto exposure from the first view; dim scenes are exposed low and noisier, as a real sensor would be.
    const double mean = std::max(1e-4, renderer_->mean_radiance(start_.position, start_.rotation(), 8));
    const double target = scene_->dim ? 0.12 : 0.42;  // of the tone curve's input range
    exposure_.gain = -std::log(1.0 - target) / mean;
    exposure_.noise_sigma_dn = scene_->dim ? 2.0 : 1.0;
}

bool SimCamera::clear_of_obstacles(const V3& p, double clearance) const {
    const Scene& s = *scene_;
    if (p.x < clearance || p.y < clearance || p.x > s.width_m - clearance || p.y > s.depth_m - clearance) return false;
    for (const Object& o : s.objects) {
        if (o.space != 0 || o.label == kFloor || o.type == "skirting" || o.type == "ceiling_lamp") continue;
        if (p.z < o.lo.z - clearance || p.z > o.hi.z + clearance) continue;
        if (p.x > o.lo.x - clearance && p.x < o.hi.x + clearance && p.y > o.lo.y - clearance &&
            p.y < o.hi.y + clearance)
            return false;
    }
    return true;
}

void SimCamera::choose_start_pose(std::uint32_t seed) {
    std::mt19937 g(seed * 7919u + 17u);
    auto uniform = [&](double a, double b) { return std::uniform_real_distribution<double>(a, b)(g); };
    const Scene& s = *scene_;
    // Targets worth looking at: openings, hard negatives, big furniture, corners.
    std::vector<V3> openings, negatives, furniture;
    for (const auto& op : s.openings) {
        if (op.kind == OpeningKind::Window) continue;
        V3 origin, axis;
        wall_frame(s, op.wall, origin, axis);
        openings.push_back(origin + axis * ((op.u0 + op.u1) / 2) + V3(0, 0, 1.0));
    }
    for (const auto& o : s.objects) {
        if (o.space != 0 || o.instance == 0) continue;
        if (o.hard_negative) negatives.push_back(o.center);
        else if (o.size.x * o.size.y > 0.5)
            furniture.push_back(o.center);
    }
    const std::vector<V3> corners{{0, 0, 1}, {s.width_m, 0, 1}, {s.width_m, s.depth_m, 1}, {0, s.depth_m, 1}};
    double best_score = -1e9;
    const double baseline = options_.baseline_m;
    std::vector<int> per_label, per_instance;
    for (int attempt = 0; attempt < 300; ++attempt) {
        Pose p;
        p.position.z = uniform(0, 1) < 0.55 ? uniform(0.08, 0.35) : uniform(0.35, 1.4);
        p.position.x = uniform(0.25, s.width_m - 0.25);
        p.position.y = uniform(0.25, s.depth_m - 0.25);
        if (!clear_of_obstacles(p.position, 0.22)) continue;
        const double pick = uniform(0, 1);
        const std::vector<V3>& pool = !openings.empty() && pick < 0.5     ? openings
                                      : !negatives.empty() && pick < 0.7  ? negatives
                                      : !furniture.empty() && pick < 0.85 ? furniture
                                                                          : corners;
        const V3 target = pool[static_cast<std::size_t>(uniform(0, 0.999) * static_cast<double>(pool.size()))];
        p.yaw_deg = std::atan2(target.y - p.position.y, target.x - p.position.x) * 180 / kPi + uniform(-15, 15);
        p.pitch_deg = triangular(g, -5, 8, 20);
        p.roll_deg = uniform(-1.8, 1.8);
        const M3 R = p.rotation();
        const V3 right = p.position + R.column(0) * baseline;
        if (!clear_of_obstacles(right, 0.2)) continue;
        int near = 0, total = 0;
        renderer_->label_histogram(p.position, R, 10, per_label, per_instance, near, total);
        int walls_seen = 0;
        for (int w = 1; w <= 4; ++w) walls_seen += per_instance[static_cast<std::size_t>(w)] >= 0.02 * total;
        const double clutter = static_cast<double>(per_label[kClutter]) / total;
        const double near_frac = static_cast<double>(near) / total;
        const bool ok = walls_seen >= 1 && walls_seen <= 3 && near_frac < 0.08 && clutter <= 0.5;
        const double score = (ok ? 10.0 : 0.0) - near_frac * 10 - std::max(0.0, clutter - 0.5) * 10 + walls_seen * 0.1 +
                             uniform(0, 0.05);
        if (score > best_score) {
            best_score = score;
            start_ = p;
        }
        if (ok && attempt >= 3) break;  // a few candidates, then the first acceptable one
    }
    if (best_score == -1e9) {
        start_.position = {s.width_m / 2, s.depth_m / 2, 0.3};
        start_.yaw_deg = 90;
        start_.pitch_deg = 8;
    }
}

Pose SimCamera::advance(const Pose& current, int i) const {
    Pose p = current;
    if (!options_.trajectory) return p;
    // A robot-like drive: 3 cm forward and a slow turn per frame; at an obstacle it turns on the spot.
    const double yaw = deg(p.yaw_deg);
    const V3 next = p.position + V3(std::cos(yaw), std::sin(yaw), 0) * 0.03;
    const V3 next_right = next + p.rotation().column(0) * options_.baseline_m;
    if (clear_of_obstacles(next, 0.3) && clear_of_obstacles(next_right, 0.28)) {
        p.position = next;
        p.yaw_deg += 1.0;
    } else {
        p.yaw_deg += 4.0;
    }
    p.pitch_deg = start_.pitch_deg + 0.6 * std::sin(0.3 * (i + 1));
    return p;
}

Odometry SimCamera::odometry_step(const Pose& from, const Pose& to, int i, const Odometry& previous) const {
    const std::uint32_t seed = options_.scene.seed;
    // Standard normals from the step's index: the same run, the same drift.
    auto normal = [&](std::int32_t salt) { return gaussian(i, salt, seed); };
    const double scale = 1 + ((seed & 1u) != 0 ? 0.02 : -0.02);
    const double bias_rad_per_m = deg((seed & 2u) != 0 ? 1.5 : -1.5);
    const double dist = std::hypot(to.position.x - from.position.x, to.position.y - from.position.y);
    const double turn = std::remainder(deg(to.yaw_deg - from.yaw_deg), 2 * kPi);
    const double dist_odo = dist * scale * (1 + 0.01 * normal(7));
    const double turn_odo = turn + bias_rad_per_m * dist + deg(0.1) * normal(11);
    Odometry o = previous;
    o.valid = true;
    o.x_m += dist_odo * std::cos(previous.yaw_rad);  // the drive moves along its heading, then turns
    o.y_m += dist_odo * std::sin(previous.yaw_rad);
    o.yaw_rad += turn_odo;
    return o;
}

Odometry SimCamera::odometry(int k) const {
    Odometry o;
    o.valid = true;
    Pose p = start_;
    for (int i = 0; i < k && options_.trajectory; ++i) {
        const Pose next = advance(p, i);
        o = odometry_step(p, next, i, o);
        p = next;
    }
    return o;
}

Pose SimCamera::pose(int k) const {
    Pose p = start_;
    for (int i = 0; i < k && options_.trajectory; ++i) p = advance(p, i);
    return p;
}

void SimCamera::render_view(int k, bool right_view, cv::Mat& image, GroundTruth* truth) const {
    render_view_at(pose(k), k, right_view, image, truth);
}

void SimCamera::render_view_at(const Pose& p, int k, bool right_view, cv::Mat& image, GroundTruth* truth) const {
    const M3 R = p.rotation();
    const std::uint32_t seed = options_.scene.seed * 1000003u + static_cast<std::uint32_t>(k) * 2u;
    if (!right_view) {
        renderer_->render(p.position, R, exposure_, seed, image, truth ? &truth->labels : nullptr,
                          truth ? &truth->depth_mm : nullptr, truth ? &truth->instances : nullptr,
                          truth ? &truth->openings : nullptr);
        return;
    }
    // The right camera sits at +baseline along the left camera's x axis. An optional small
    // rectification error turns it a little about x and z, unknown to the calibration.
    const V3 origin = p.position + R.column(0) * options_.baseline_m;
    const double e = options_.rectification_error_deg;
    const M3 R_right = e > 0 ? R * rot_x(deg(e)) * rot_z(deg(e / 2)) : R;
    renderer_->render(origin, R_right, exposure_, seed + 1u, image, nullptr, truth ? &truth->depth_right_mm : nullptr);
}

void SimCamera::render_frame(int k, cv::Mat& left, cv::Mat& right, GroundTruth* truth) const {
    render_frame_at(pose(k), k, left, right, truth);
}

void SimCamera::render_frame_at(const Pose& p, int k, cv::Mat& left, cv::Mat& right, GroundTruth* truth) const {
    render_view_at(p, k, false, left, truth);
    render_view_at(p, k, true, right, truth);
}

StereoCalibration SimCamera::calibration() const {
    StereoCalibration c;
    c.source = "sim";
    c.format = "sim";
    c.image_size = {intrinsics_.width, intrinsics_.height};
    c.M1 = c.M2 = cv::Matx33d(intrinsics_.fx, 0, intrinsics_.cx, 0, intrinsics_.fy, intrinsics_.cy, 0, 0, 1);
    c.D1 = cv::Mat::zeros(1, 5, CV_64F);
    c.D2 = cv::Mat::zeros(1, 5, CV_64F);
    c.R = cv::Matx33d::eye();
    c.T = cv::Vec3d(-options_.baseline_m, 0, 0);
    c.has_rectification = true;
    c.R1 = c.R2 = cv::Matx33d::eye();
    c.P1 = cv::Matx34d(intrinsics_.fx, 0, intrinsics_.cx, 0, 0, intrinsics_.fy, intrinsics_.cy, 0, 0, 0, 1, 0);
    c.P2 = c.P1;
    c.P2(0, 3) = -intrinsics_.fx * options_.baseline_m;
    c.has_Q = true;
    c.Q = cv::Matx44d(1, 0, 0, -intrinsics_.cx, 0, 1, 0, -intrinsics_.cy, 0, 0, 0, intrinsics_.fx, 0, 0,
                      1.0 / options_.baseline_m, 0);
    return c;
}

}  // namespace roomsense::hal::sim
