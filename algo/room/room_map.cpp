#include "algo/room/room_map.hpp"

#include <algorithm>
#include <cmath>

namespace roomsense::algo {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kWeightCap = 20;  // frames a wall's or door's mean remembers, so that it can still move
const cv::Vec3d kUp(0, 0, 1);

// The map's horizontal directions: a wall of direction j has inward normal axis(j); along it runs axis(j + 1).
cv::Vec3d axis(int j) {
    switch (j & 3) {
        case 0: return {1, 0, 0};
        case 1: return {0, 1, 0};
        case 2: return {-1, 0, 0};
        default: return {0, -1, 0};
    }
}

// The map direction nearest a map-frame normal.
int direction_of(const cv::Vec3d& n_map) {
    int best = 0;
    for (int j = 1; j < 4; ++j)
        if (axis(j).dot(n_map) > axis(best).dot(n_map)) best = j;
    return best;
}

double wrap(double rad) { return std::remainder(rad, 2 * kPi); }

// Camera-to-map rotation with map x along `x_cam` (levelled) and map z along `up_cam`.
bool rotation_from(const cv::Vec3d& up_cam, const cv::Vec3d& x_cam, cv::Matx33d& R) {
    cv::Vec3d ex = x_cam - up_cam * up_cam.dot(x_cam);
    const double n = cv::norm(ex);
    if (n < 1e-6) return false;
    ex /= n;
    const cv::Vec3d ey = up_cam.cross(ex);
    R = cv::Matx33d(ex[0], ex[1], ex[2], ey[0], ey[1], ey[2], up_cam[0], up_cam[1], up_cam[2]);
    return true;
}

// A rotation by `rad` about the map's vertical (counter-clockwise seen from above).
cv::Matx33d turn_about_up(double rad) {
    const double c = std::cos(rad), s = std::sin(rad);
    return cv::Matx33d(c, -s, 0, s, c, 0, 0, 0, 1);
}

// Of a full array (walls or doors), the one to make room: seen in fewest frames, longest ago.
template <class T>
int least_seen(const T* items, int count) {
    int out = 0;
    for (int h = 1; h < count; ++h)
        if (items[h].frames < items[out].frames ||
            (items[h].frames == items[out].frames && items[h].last_frame < items[out].last_frame))
            out = h;
    return out;
}

double heading_of(const cv::Matx33d& R) {
    const cv::Vec3d f = R * cv::Vec3d(0, 0, 1);
    return std::atan2(f[1], f[0]);
}

}  // namespace

int RoomMap::room_path_start() const {
    const long first_kept = path_total_ - path_count_;
    return room_begin_ < first_kept ? -1 : static_cast<int>(room_begin_ - first_kept);
}

bool RoomMap::register_frame(const RoomModel& room, const OdometryPose& odometry, MapPose& out) const {
    out = MapPose{};
    out.R = pose_.R;
    out.position = pose_.position;
    out.heading_rad = pose_.heading_rad;
    // The prediction: the last pose, moved by the odometry's motion since the last frame (in the robot's
    // own frame, turned into the map by the last heading).
    const bool odo = cfg_.use_odometry && have_pose_ && odometry.valid && last_odometry_.valid;
    if (odo) {
        const double dx = odometry.x_m - last_odometry_.x_m, dy = odometry.y_m - last_odometry_.y_m;
        const double c = std::cos(last_odometry_.yaw_rad), s = std::sin(last_odometry_.yaw_rad);
        const double forward = c * dx + s * dy, left = -s * dx + c * dy;
        const double h = pose_.heading_rad;
        out.position +=
            cv::Vec3d(std::cos(h) * forward - std::sin(h) * left, std::sin(h) * forward + std::cos(h) * left, 0);
        const double turn = wrap(odometry.yaw_rad - last_odometry_.yaw_rad);
        out.heading_rad = wrap(h + turn);
        // The rotation turned with it, levelled by the frame's own up where it measured one.
        out.R = turn_about_up(turn) * pose_.R;
        cv::Matx33d levelled;
        const cv::Vec3d x_cam = out.R.t() * cv::Vec3d(1, 0, 0);
        if (room.up_measured && rotation_from(room.up / cv::norm(room.up), x_cam, levelled)) out.R = levelled;
        if (room.has_floor) out.position[2] = room.floor.plane.d;
        out.predicted = true;
    } else if (have_pose_) {  // no odometry: turning on as in the last steps (a position is not carried on: too noisy)
        out.heading_rad = wrap(out.heading_rad + turn_rad_);
    }
    const double step_sigma =
        odo ? cfg_.odometry_step_sigma_m + cfg_.odometry_step_sigma_rel * cv::norm(out.position - pose_.position)
            : cfg_.motion_sigma_m;
    for (int a = 0; a < 2; ++a) out.position_var_m2[a] = pose_.position_var_m2[a] + step_sigma * step_sigma;
    const double turn_sigma = (odo ? cfg_.odometry_turn_sigma_deg : cfg_.turn_sigma_deg) * kPi / 180;
    out.heading_var_rad2 = pose_.heading_var_rad2 + turn_sigma * turn_sigma;
    if (!room.found || room.wall_count == 0) {
        out.reason = "no wall in the frame";
        return false;
    }
    const cv::Vec3d up = room.up / cv::norm(room.up);
    // The rotation: the frame's Manhattan direction whose heading is nearest the predicted one.
    int best = -1;
    double best_turn = 1e9;
    cv::Matx33d R;
    for (int k = 0; k < 4; ++k) {
        cv::Matx33d Rk;
        if (!rotation_from(up, room.directions[k], Rk)) continue;
        const double turn = have_pose_ ? std::abs(wrap(heading_of(Rk) - out.heading_rad)) : (k == 0 ? 0.0 : 1.0);
        if (turn < best_turn) best_turn = turn, best = k, R = Rk;
    }
    if (best < 0) {
        out.reason = "the room's directions are degenerate";
        return false;
    }
    const double meas_var = std::pow(cfg_.heading_sigma_deg * kPi / 180, 2);
    if (have_pose_ &&
        (best_turn > cfg_.turn_max_deg * kPi / 180 || best_turn > 3 * std::sqrt(out.heading_var_rad2 + meas_var))) {
        out.reason = "its walls' directions are too far from the predicted heading";
        out.refused_heading_rad = heading_of(R);
        return false;
    }
    // The heading: the prediction and the frame's, weighted by their variances (the first frame's is its own).
    const double measured = heading_of(R);
    double heading = measured, var = meas_var;
    if (have_pose_) {
        const double innovation = wrap(measured - out.heading_rad);
        const double gain = out.heading_var_rad2 / (out.heading_var_rad2 + meas_var);
        heading = wrap(out.heading_rad + gain * innovation);
        var = (1 - gain) * out.heading_var_rad2;
        out.innovation_rad = innovation;
        // The rotation turned about the vertical to that heading.
        R = turn_about_up(wrap(heading - measured)) * R;
    }
    // The translation: each frame wall matched to the map's wall of its direction measures the camera's
    // position along that direction (axis j is +-x for even j, +-y for odd); each corrects the prediction
    // by the weights of the two (a Kalman update per axis), a match beyond three sigmas is none.
    cv::Vec3d p = have_pose_ ? out.position : cv::Vec3d(0, 0, 0);
    for (int i = 0; i < room.wall_count; ++i) {
        const int j = direction_of(R * room.walls[i].plane.n);
        const int a = j & 1;
        const double sign = j < 2 ? 1.0 : -1.0;
        const double sigma = cfg_.wall_sigma_m + cfg_.wall_sigma_rel * room.walls[i].plane.d;
        const double gate = std::min(cfg_.match_m, 3 * std::sqrt(out.position_var_m2[a] + sigma * sigma));
        const double offset = room.walls[i].plane.d - axis(j).dot(p);
        int match = -1;
        for (int h = 0; h < wall_count_; ++h)
            if (walls_[h].direction == j && walls_[h].frames >= 2 && std::abs(walls_[h].offset_m - offset) < gate &&
                (match < 0 || std::abs(walls_[h].offset_m - offset) < std::abs(walls_[match].offset_m - offset)))
                match = h;
        if (match < 0) continue;
        // axis(j) . delta = offset - map offset.
        const double r = sign * (offset - walls_[match].offset_m);
        const double gain = out.position_var_m2[a] / (out.position_var_m2[a] + sigma * sigma);
        p[a] += gain * r;
        out.position_var_m2[a] *= 1 - gain;
        ++out.walls_matched;
    }
    if (room.has_floor) p[2] = room.floor.plane.d;
    out.registered = true;
    out.predicted = false;
    out.R = R;
    out.position = p;
    out.heading_rad = heading;
    out.heading_var_rad2 = var;
    return true;
}

void RoomMap::merge_wall(int direction, double offset_m, double confidence, std::uint64_t frame_index) {
    int match = -1;
    for (int h = 0; h < wall_count_; ++h)
        if (walls_[h].direction == direction && std::abs(walls_[h].offset_m - offset_m) < cfg_.match_m &&
            (match < 0 || std::abs(walls_[h].offset_m - offset_m) < std::abs(walls_[match].offset_m - offset_m)))
            match = h;
    if (match < 0) {
        if (wall_count_ == kMaxWalls) {
            walls_[least_seen(walls_, wall_count_)] = walls_[wall_count_ - 1];
            --wall_count_;
            ++stats_.walls_dropped;
        }
        walls_[wall_count_++] = Wall{direction, offset_m, 1, 1, confidence, frame_index};
        return;
    }
    Wall& w = walls_[match];
    w.offset_m = (w.offset_m * w.weight + offset_m) / (w.weight + 1);
    w.confidence = (w.confidence * w.frames + confidence) / (w.frames + 1);
    w.weight = std::min(kWeightCap, w.weight + 1);
    ++w.frames;
    w.last_frame = frame_index;
    // Two hypotheses of one direction that came within merge_m are one wall.
    for (int h = 0; h < wall_count_; ++h) {
        if (h == match || walls_[h].direction != direction || std::abs(walls_[h].offset_m - w.offset_m) >= cfg_.merge_m)
            continue;
        Wall& o = walls_[h];
        w.offset_m = (w.offset_m * w.weight + o.offset_m * o.weight) / (w.weight + o.weight);
        w.confidence = (w.confidence * w.frames + o.confidence * o.frames) / (w.frames + o.frames);
        w.weight = std::min(kWeightCap, w.weight + o.weight);
        w.frames += o.frames;
        w.last_frame = std::max(w.last_frame, o.last_frame);
        walls_[h] = walls_[--wall_count_];
        return;  // `w` may have moved: one merge a frame is enough
    }
}

int RoomMap::chosen_wall(int direction) const {
    // Seed 000's convexity over the sequence: the farthest wall seen in enough frames (and in a good share
    // of the most-seen one's); until one is, the one seen in most frames. (Leaving out hypotheses with the
    // room's points measured behind them, the points' reach, kept fewer true walls on simulated drives than
    // the false ones it removed: docs/results.md.)
    int most = -1;
    for (int h = 0; h < wall_count_; ++h) {
        const Wall& w = walls_[h];
        if (w.direction != direction) continue;
        if (most < 0 || w.frames > walls_[most].frames ||
            (w.frames == walls_[most].frames && w.offset_m > walls_[most].offset_m))
            most = h;
    }
    if (most < 0) return -1;
    const double enough = std::max<double>(cfg_.wall_frames_min, cfg_.wall_support_ratio * walls_[most].frames);
    int far = -1;
    for (int h = 0; h < wall_count_; ++h) {
        const Wall& w = walls_[h];
        if (w.direction == direction && w.frames >= enough && (far < 0 || w.offset_m > walls_[far].offset_m)) far = h;
    }
    return far >= 0 ? far : most;
}

bool RoomMap::passed_through_opening() const {
    const cv::Vec3d& p = pose_.position;
    for (int i = 0; i < door_count_; ++i) {
        const MapDoor& d = doors_[i];
        if (d.votes[0] + d.votes[2] <= d.votes[1]) continue;  // mostly closed
        const double inside = axis(d.direction).dot(p) + d.offset_m;
        const double along = axis(d.direction + 1).dot(p);
        if (inside < -cfg_.new_room_past_door_m && along > d.along0_m - 0.1 && along < d.along1_m + 0.1) return true;
    }
    return false;
}

void RoomMap::drop_walls_behind_camera() {
    for (int h = 0; h < wall_count_;) {
        if (axis(walls_[h].direction).dot(pose_.position) + walls_[h].offset_m < -cfg_.outside_wall_m) {
            walls_[h] = walls_[--wall_count_];
            ++stats_.walls_dropped;
        } else {
            ++h;
        }
    }
}

void RoomMap::begin_room() {
    ++stats_.rooms;
    stats_.room_id = stats_.rooms - 1;
    stats_.frames_fused = 0;
    wall_count_ = door_count_ = 0;
    has_floor_ = false;
    ceiling_height_m_ = 0;
    ceiling_frames_ = 0;
    for (double& r : reach_bound_m_) r = -1e9;
    room_begin_ = path_total_;
}

void RoomMap::merge(const RoomModel& room, const DoorList& doors, std::uint64_t frame_index) {
    const cv::Matx33d& R = pose_.R;
    const cv::Vec3d& p = pose_.position;
    int wall_direction[kMaxRoomWalls] = {};
    for (int i = 0; i < room.wall_count; ++i) {
        const int j = direction_of(R * room.walls[i].plane.n);
        wall_direction[i] = j;
        merge_wall(j, room.walls[i].plane.d - axis(j).dot(p), room.walls[i].confidence, frame_index);
    }
    has_floor_ = has_floor_ || room.has_floor;
    if (room.has_ceiling && has_floor_) {
        const double h = room.ceiling.plane.d + p[2];
        ceiling_height_m_ = (ceiling_height_m_ * std::min<double>(ceiling_frames_, kWeightCap) + h) /
                            (std::min<double>(ceiling_frames_, kWeightCap) + 1);
        ++ceiling_frames_;
    }
    for (int i = 0; i < doors.count; ++i) {
        const Door& fd = doors.doors[i];
        if (fd.wall < 0 || fd.wall >= room.wall_count) continue;
        const int j = wall_direction[fd.wall];
        const double offset = room.walls[fd.wall].plane.d - axis(j).dot(p);
        const cv::Vec3d t = axis(j + 1);
        double a0 = t.dot(R * fd.corners[0] + p), a1 = t.dot(R * fd.corners[1] + p);
        if (a0 > a1) std::swap(a0, a1);
        // Its foot: the floor where the frame has one, else where the doors stage placed it (below its head).
        const double bottom = room.has_floor ? 0.0 : kUp.dot(R * fd.corners[0] + p);
        const int state = fd.state == DoorState::open ? 0 : fd.state == DoorState::closed ? 1 : 2;
        int match = -1;
        for (int h = 0; h < door_count_; ++h) {
            const MapDoor& d = doors_[h];
            if (d.direction == j && std::abs(d.offset_m - offset) < cfg_.match_m &&
                std::abs(0.5 * (d.along0_m + d.along1_m) - 0.5 * (a0 + a1)) < cfg_.door_match_m)
                match = h;
        }
        if (match < 0) {
            if (door_count_ == kMaxDoors) {
                doors_[least_seen(doors_, door_count_)] = doors_[door_count_ - 1];
                --door_count_;
                ++stats_.doors_dropped;
            }
            MapDoor& d = doors_[door_count_++];
            d = MapDoor{};
            d.direction = j, d.offset_m = offset, d.along0_m = a0, d.along1_m = a1, d.height_m = fd.height_m;
            d.bottom_m = bottom;
            d.recess_m = fd.recess_m, d.recess_samples = fd.recess_samples;
            d.votes[state] = 1;
            d.confidence = fd.confidence;
            d.frames = 1;
            d.top_seen = fd.top_seen;
            d.last_frame = frame_index;
            continue;
        }
        MapDoor& d = doors_[match];
        const double w = std::min<double>(d.frames, kWeightCap);
        d.offset_m = (d.offset_m * w + offset) / (w + 1);
        d.along0_m = (d.along0_m * w + a0) / (w + 1);
        d.along1_m = (d.along1_m * w + a1) / (w + 1);
        d.bottom_m = (d.bottom_m * w + bottom) / (w + 1);
        if (fd.recess_samples > 0) {
            const double total = static_cast<double>(d.recess_samples) + fd.recess_samples;
            d.recess_m = (d.recess_m * d.recess_samples + fd.recess_m * fd.recess_samples) / total;
            d.recess_samples = static_cast<int>(std::min(total, 1e9));
        }
        // The head: where it was seen, its mean. An unseen head gives only a lower bound (what the view
        // took in of the height, less as the camera comes nearer): the largest one, until a frame sees it.
        if (fd.top_seen && d.top_seen) d.height_m = (d.height_m * w + fd.height_m) / (w + 1);
        else if (fd.top_seen)
            d.height_m = fd.height_m;
        else if (!d.top_seen)
            d.height_m = std::max(d.height_m, fd.height_m);
        d.top_seen = d.top_seen || fd.top_seen;
        d.confidence = (d.confidence * d.frames + fd.confidence) / (d.frames + 1);
        ++d.votes[state];
        ++d.frames;
        d.last_frame = frame_index;
    }
    ++stats_.frames_fused;
}

void RoomMap::write_fused(const RoomModel& room, const RectifiedGeometry& g, RoomModel& fused, DoorList& fused_doors,
                          double fused_reach_m[4]) const {
    const cv::Matx33d Rt = pose_.R.t();
    const cv::Vec3d& p = pose_.position;
    RoomModel f;
    f.up = Rt * kUp;
    f.up_measured = room.up_measured || has_floor_ || ceiling_frames_ > 0;
    for (int j = 0; j < 4; ++j) f.directions[j] = Rt * axis(j);
    f.has_floor = has_floor_;
    if (f.has_floor) {
        f.floor.plane = CameraPlane{f.up, p[2]};
        f.floor.confidence = room.has_floor ? room.floor.confidence : 0.5;
        f.floor.source_plane = room.has_floor ? room.floor.source_plane : -1;
        f.floor.support = room.has_floor ? room.floor.support : 0;
    }
    if (has_floor_ && ceiling_frames_ > 0) {
        f.has_ceiling = true;
        f.ceiling.plane = CameraPlane{-f.up, ceiling_height_m_ - p[2]};
        f.ceiling.confidence = room.has_ceiling ? room.ceiling.confidence : 0.5;
        f.ceiling.source_plane = room.has_ceiling ? room.ceiling.source_plane : -1;
        f.height_m = ceiling_height_m_;
    } else if (!has_floor_ && room.has_ceiling) {  // no floor to hold its height: the frame's own, as seen
        f.has_ceiling = true;
        f.ceiling = room.ceiling;
        f.ceiling.plane = CameraPlane{-f.up, room.ceiling.plane.d};
    }
    int fused_index[kMaxWalls];
    double offset[4] = {-1, -1, -1, -1};
    for (int j = 0; j < 4; ++j) {
        fused_reach_m[j] = 0;
        const int h = chosen_wall(j);
        if (h < 0) {
            if (reach_bound_m_[j] > -1e8) fused_reach_m[j] = std::max(0.0, reach_bound_m_[j] + axis(j).dot(p));
            continue;
        }
        fused_index[h] = f.wall_count;
        offset[j] = walls_[h].offset_m;
        RoomSurface& s = f.walls[f.wall_count];
        s.plane = CameraPlane{f.directions[j], walls_[h].offset_m + axis(j).dot(p)};
        s.support = walls_[h].frames;
        s.confidence = walls_[h].confidence;
        f.wall_direction[f.wall_count++] = j;
    }
    const int across = std::abs(f.directions[0][0]) >= std::abs(f.directions[1][0]) ? 0 : 1;
    auto extent = [&](int j) { return offset[j] > -1 && offset[j + 2] > -1 ? offset[j] + offset[j + 2] : -1.0; };
    f.width_m = extent(across);
    f.depth_m = extent(1 - across);
    f.found = f.has_floor || f.wall_count > 0;
    set_camera_angles(f);
    if (f.has_floor) f.camera_height_m = p[2];
    fused = f;
    // Doors on the room's walls (a door on a hypothesis that is not the room's wall is left out).
    fused_doors.count = 0;
    fused_doors.candidates = 0;
    for (int i = 0; i < door_count_ && fused_doors.count < static_cast<int>(std::size(fused_doors.doors)); ++i) {
        const MapDoor& md = doors_[i];
        const int h = chosen_wall(md.direction);
        if (h < 0 || std::abs(walls_[h].offset_m - md.offset_m) >= cfg_.match_m) continue;
        Door& d = fused_doors.doors[fused_doors.count++];
        d = Door{};
        const int most = md.votes[1] > md.votes[0] && md.votes[1] >= md.votes[2] ? 1
                         : md.votes[2] > md.votes[0]                             ? 2
                                                                                 : 0;
        d.state = most == 0 ? DoorState::open : most == 1 ? DoorState::closed : DoorState::boundary;
        d.wall = fused_index[h];
        d.width_m = md.along1_m - md.along0_m;
        d.height_m = md.height_m;
        d.top_seen = md.top_seen;
        d.confidence = md.confidence;
        d.along0_m = md.along0_m, d.along1_m = md.along1_m;
        d.recess_m = md.recess_m, d.recess_samples = md.recess_samples;
        const cv::Vec3d base = -walls_[h].offset_m * axis(md.direction) + md.bottom_m * kUp, t = axis(md.direction + 1);
        const cv::Vec3d corner_map[4] = {base + md.along0_m * t, base + md.along1_m * t,
                                         base + md.along1_m * t + md.height_m * kUp,
                                         base + md.along0_m * t + md.height_m * kUp};
        for (int c = 0; c < 4; ++c) d.corners[c] = Rt * (corner_map[c] - p);
        d.centre = 0.25 * (d.corners[0] + d.corners[1] + d.corners[2] + d.corners[3]);
        d.in_view = set_image_box(d, g);
    }
}

void RoomMap::update(const RoomModel& room, const DoorList& doors, const OdometryPose& odometry,
                     std::uint64_t frame_index) {
    placed_ = false;
    if (!room.found && !odometry.valid) {  // nothing to register or place (also start-up's blank frame)
        pose_.registered = pose_.predicted = false;
        pose_.reason = "no room in the frame";
        return;
    }
    if (stats_.rooms == 0) begin_room();
    MapPose next;
    bool registered = register_frame(room, odometry, next);
    bool placed = registered;
    // Frames refused for their heading that agree with each other, as many as the map's evidence: the map's
    // heading was wrong (its first frames misread the room's directions). Its walls go; this frame starts it.
    if (!registered && next.refused_heading_rad != 0) {
        const double moved = next.heading_rad - pose_.heading_rad;  // the odometry's turn since the last frame
        const bool agrees =
            heading_failures_ == 0 || std::abs(std::remainder(next.refused_heading_rad - (failed_heading_rad_ + moved),
                                                              kPi / 2)) < 3 * cfg_.heading_sigma_deg * kPi / 180;
        heading_failures_ = agrees ? heading_failures_ + 1 : 1;
        failed_heading_rad_ = next.refused_heading_rad;
        if (heading_failures_ >= std::max(cfg_.restart_after_frames, stats_.frames_fused / 2)) {
            const cv::Vec3d position = pose_.position;
            const int id = stats_.room_id, rooms = stats_.rooms;
            begin_room();
            stats_.room_id = id, stats_.rooms = rooms;
            ++stats_.restarts;
            have_pose_ = false;  // this frame's heading is taken as it is
            pose_.position = position;
            heading_failures_ = 0;
            registered = register_frame(room, odometry, next);
            if (registered) next.position = cv::Vec3d(position[0], position[1], next.position[2]);
        }
    } else if (registered) {
        heading_failures_ = 0;
    }
    if (registered) {
        // The recent turn per frame (for frames without odometry), smoothed; none across a frame that did not register.
        const bool follows = have_pose_ && pose_.registered;
        turn_rad_ = follows ? 0.5 * turn_rad_ + 0.5 * wrap(next.heading_rad - pose_.heading_rad) : 0.0;
        pose_ = next;
        have_pose_ = true;
        if (passed_through_opening()) begin_room();
        drop_walls_behind_camera();
        merge(room, doors, frame_index);
        pose_.reason = "";
    } else {
        ++stats_.unregistered;
        if (next.predicted) {  // placed by odometry alone: the map is kept, not grown
            pose_ = next;
            placed = true;
            if (passed_through_opening()) begin_room();
        } else {
            pose_.registered = pose_.predicted = false;
            turn_rad_ = 0;
        }
        pose_.reason = next.reason;
        pose_.registered = false;
    }
    if (odometry.valid) last_odometry_ = odometry;
    if (placed) {
        path_[(path_start_ + path_count_) % kPathLength] = pose_.position;
        if (path_count_ < kPathLength) ++path_count_;
        else
            path_start_ = (path_start_ + 1) % kPathLength;
        ++path_total_;
    }
    stats_.walls_kept = wall_count_;
    stats_.doors_kept = door_count_;
    placed_ = placed;
}

cv::Vec3d RoomMap::direction_in_camera(int j) const { return pose_.R.t() * axis(j); }

void RoomMap::add_reach(const double reach_m[4]) {
    if (!placed_) return;
    for (int j = 0; j < 4; ++j)
        if (reach_m[j] > 0) reach_bound_m_[j] = std::max(reach_bound_m_[j], reach_m[j] - axis(j).dot(pose_.position));
}

void RoomMap::write(const RoomModel& room, const DoorList& doors, const double own_reach_m[4],
                    const RectifiedGeometry& g, RoomModel& fused, DoorList& fused_doors,
                    double fused_reach_m[4]) const {
    if (!hands_back_fused()) {  // nothing to hand back but the frame's own room
        fused = room;
        fused_doors = doors;
        for (int k = 0; k < 4; ++k) fused_reach_m[k] = own_reach_m[k];
        return;
    }
    write_fused(room, g, fused, fused_doors, fused_reach_m);
}

}  // namespace roomsense::algo
