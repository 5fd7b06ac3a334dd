#include "algo/room/room_function.hpp"

#include <algorithm>
#include <cmath>

namespace roomsense::algo {

const char* room_type_name(RoomType type) {
    switch (type) {
        case RoomType::hall: return "hall";
        case RoomType::corridor: return "corridor";
        case RoomType::kitchen: return "kitchen";
        case RoomType::dining: return "dining";
        case RoomType::bedroom: return "bedroom";
        case RoomType::bathroom: return "bathroom";
        case RoomType::unknown: break;
    }
    return "unknown";
}

const char* function_rule_name(FunctionRule rule) {
    switch (rule) {
        case FunctionRule::corridor: return "corridor";
        case FunctionRule::hall_area: return "hall_area";
        case FunctionRule::hall_doors: return "hall_doors";
        case FunctionRule::boundary: return "boundary";
        case FunctionRule::single_door: return "single_door";
        case FunctionRule::small_room: return "small_room";
        case FunctionRule::none: break;
    }
    return "none";
}

RoomEvidence room_evidence(const RoomModel& room, const DoorList& doors, const double reach_lower_m[4]) {
    RoomEvidence e;
    for (int k = 0; k < 4; ++k) e.reach_m[k] = std::max(0.0, reach_lower_m[k]);
    for (int i = 0; i < room.wall_count; ++i) {
        const int k = room.wall_direction[i];
        e.reach_m[k] = room.walls[i].plane.d;
        e.wall_seen[k] = true;
    }
    for (int a = 0; a < 2; ++a) {
        e.extent_m[a] = e.reach_m[a] + e.reach_m[a + 2];
        e.extent_closed[a] = e.wall_seen[a] && e.wall_seen[a + 2];
    }
    e.area_m2 = e.extent_m[0] * e.extent_m[1];
    e.height_m = room.height_m;
    e.floor_seen = room.has_floor;
    e.walls_seen = room.wall_count;
    for (int i = 0; i < doors.count; ++i) {
        const Door& d = doors.doors[i];
        if (d.state == DoorState::open) ++e.open_doors;
        else if (d.state == DoorState::closed)
            ++e.closed_doors;
        else {
            ++e.boundaries;
            e.boundary_width_max_m = std::max(e.boundary_width_max_m, d.width_m);
        }
    }
    return e;
}

RoomFunction classify_room(const RoomEvidence& e, const FunctionConfig& cfg) {
    RoomFunction out;
    auto take = [&](RoomType type, double confidence, FunctionRule rule) {
        out.rule = rule;
        out.guess = type;
        out.confidence = std::clamp(confidence, 0.0, 1.0);
        out.type = out.confidence >= cfg.type_conf_min ? type : RoomType::unknown;
        return out;
    };
    const int doors = e.open_doors + e.closed_doors;
    const bool area_closed = e.extent_closed[0] && e.extent_closed[1];
    // The seed's rules, most specific first. Confidences: a rule on measured extents counts more than one
    // on lower bounds, and each further cue the seed names for the type adds to it.
    if (cfg.rule_corridor) {
        for (int a = 0; a < 2; ++a) {
            const double width = e.extent_m[a], length = e.extent_m[1 - a];
            if (!e.extent_closed[a] || width < cfg.corridor_width_min_m || width > cfg.corridor_width_max_m) continue;
            if (length < cfg.corridor_length_ratio_min * width) continue;
            // "... and open boundaries in orthogonal directions": openings along it add to it.
            return take(RoomType::corridor, 0.6 + (doors + e.boundaries > 0 ? 0.2 : 0.0), FunctionRule::corridor);
        }
    }
    if (cfg.rule_hall) {
        if (cfg.hall_area_min_m2 > 0 && e.area_m2 >= cfg.hall_area_min_m2) {
            const double margin = std::min(1.0, (e.area_m2 - cfg.hall_area_min_m2) / cfg.hall_area_min_m2);
            return take(RoomType::hall, 0.5 + 0.2 * margin + (doors > 1 ? 0.15 : 0.0) + (area_closed ? 0.1 : 0.0),
                        FunctionRule::hall_area);
        }
        if (doors > 1 && e.area_m2 >= cfg.hall_doors_area_min_m2)
            return take(RoomType::hall, 0.5 + (area_closed ? 0.1 : 0.0), FunctionRule::hall_doors);
    }
    if (cfg.rule_boundary && e.boundaries > 0) {
        if (e.boundary_width_max_m >= cfg.dining_boundary_min_m)
            return take(RoomType::dining, 0.55, FunctionRule::boundary);
        return take(RoomType::kitchen, 0.45, FunctionRule::boundary);
    }
    // Bedroom or bathroom by area and depth: a bathroom is small on both axes (or short on one with a small
    // area bound); a room whose lower-bound area is already larger is not one.
    double shortest_closed = -1;
    for (int a = 0; a < 2; ++a)
        if (e.extent_closed[a] && (shortest_closed < 0 || e.extent_m[a] < shortest_closed)) shortest_closed = e.extent_m[a];
    const bool small = (area_closed && e.area_m2 <= cfg.bathroom_area_max_m2) ||
                       (shortest_closed > 0 && shortest_closed <= cfg.bathroom_depth_max_m &&
                        e.area_m2 <= cfg.bathroom_area_max_m2);
    const bool large = e.area_m2 > cfg.bathroom_area_max_m2;
    if (cfg.rule_single_door && doors == 1 && e.boundaries == 0) {
        if (large) return take(RoomType::bedroom, 0.5 + (area_closed ? 0.15 : 0.0), FunctionRule::single_door);
        if (small) return take(RoomType::bathroom, 0.5 + (area_closed ? 0.15 : 0.0), FunctionRule::single_door);
        // One door and no size: the seed's cue is half there.
        return take(RoomType::bedroom, 0.25, FunctionRule::single_door);
    }
    if (cfg.rule_small_room && area_closed && e.area_m2 > 0 && e.area_m2 <= cfg.bathroom_area_max_m2)
        return take(RoomType::bathroom, 0.4, FunctionRule::small_room);
    return out;
}

RoomFunction guess_beyond(RoomType here, const Door& opening, double beyond_depth_m, const FunctionConfig& cfg) {
    RoomFunction out;
    auto take = [&](RoomType type, double confidence) {
        out.guess = type;
        out.confidence = confidence;
        out.type = confidence >= cfg.type_conf_min ? type : RoomType::unknown;
        return out;
    };
    if (opening.state == DoorState::closed) return out;
    if (opening.state == DoorState::boundary) {
        // Seed 000: kitchens and dining areas adjoin a hall through open boundaries; from the hall, the
        // boundary's size tells which.
        if (here == RoomType::hall)
            return take(opening.width_m >= cfg.dining_boundary_min_m ? RoomType::dining : RoomType::kitchen, 0.4);
        return take(RoomType::hall, 0.5);
    }
    if (beyond_depth_m < cfg.beyond_depth_min_m) return out;
    // Through a doorway: from a bedroom or bathroom the way out (the hall); from elsewhere a bedroom or a
    // bath by the depth seen (the seed's example: "hall and adjoining rooms as bedroom and bath").
    if (here == RoomType::bedroom || here == RoomType::bathroom) return take(RoomType::hall, 0.35);
    if (beyond_depth_m <= cfg.bathroom_depth_max_m) return take(RoomType::bathroom, 0.35);
    return take(RoomType::bedroom, 0.45);
}

double FunctionGatherer::quantile_of(const int* histogram, int total, double q) const {
    if (total <= 0) return 0;
    const int want = static_cast<int>(std::ceil(q * total));
    int seen = 0;
    for (int b = 0; b < kBins; ++b) {
        seen += histogram[b];
        if (seen >= want) return (b + 0.5) * kBinM;
    }
    return kBins * kBinM;
}

namespace {

bool in_room(std::uint8_t label) {
    return label == kLabelWall || label == kLabelFloor || label == kLabelCeiling || label == kLabelDoor ||
           label == kLabelClutter;
}

}  // namespace

void FunctionGatherer::reach(const RoomModel& room, const RectifiedGeometry& g, const cv::Mat& depth_mm,
                             const cv::Mat& labels, double quantile, double out_m[4]) {
    bool wall[4] = {};
    for (int i = 0; i < room.wall_count; ++i) wall[room.wall_direction[i]] = true;
    int totals[4] = {};
    for (auto& h : histogram_) std::fill(std::begin(h), std::end(h), 0);
    for (int k = 0; k < 4; ++k) out_m[k] = 0;
    if (depth_mm.empty() || labels.size() != depth_mm.size()) return;
    // Every other row and column: the quantile needs no more.
    for (int y = 0; y < depth_mm.rows; y += 2) {
        const auto* z_mm = depth_mm.ptr<std::uint16_t>(y);
        const auto* label = labels.ptr<std::uint8_t>(y);
        const double ry = (y - g.cy) / g.fy;
        for (int x = 0; x < depth_mm.cols; x += 2) {
            if (z_mm[x] == 0 || !in_room(label[x])) continue;
            const double z = z_mm[x] * 1e-3;
            const cv::Vec3d p((x - g.cx) / g.fx * z, ry * z, z);
            for (int k = 0; k < 4; ++k) {
                if (wall[k]) continue;
                const double s = -room.directions[k].dot(p);
                if (s <= 0) continue;
                ++histogram_[k][std::min(kBins - 1, static_cast<int>(s / kBinM))];
                ++totals[k];
            }
        }
    }
    for (int k = 0; k < 4; ++k)
        if (!wall[k]) out_m[k] = quantile_of(histogram_[k], totals[k], quantile);
}

double FunctionGatherer::beyond_depth(const RoomModel& room, const Door& opening, const RectifiedGeometry& g,
                                      const cv::Mat& depth_mm, const cv::Mat& labels, double quantile) {
    constexpr int kMinSamples = 20;
    if (opening.wall < 0 || opening.wall >= room.wall_count || depth_mm.empty() || labels.size() != depth_mm.size())
        return -1;
    const CameraPlane& wall = room.walls[opening.wall].plane;
    int* h = histogram_[0];
    std::fill(h, h + kBins, 0);
    int total = 0;
    const int x0 = std::clamp(static_cast<int>(std::floor(opening.bbox[0])), 0, depth_mm.cols - 1);
    const int x1 = std::clamp(static_cast<int>(std::ceil(opening.bbox[2])), 0, depth_mm.cols - 1);
    const int y0 = std::clamp(static_cast<int>(std::floor(opening.bbox[1])), 0, depth_mm.rows - 1);
    const int y1 = std::clamp(static_cast<int>(std::ceil(opening.bbox[3])), 0, depth_mm.rows - 1);
    for (int y = y0; y <= y1; ++y) {
        const auto* z_mm = depth_mm.ptr<std::uint16_t>(y);
        const auto* label = labels.ptr<std::uint8_t>(y);
        const double ry = (y - g.cy) / g.fy;
        for (int x = x0; x <= x1; ++x) {
            if (z_mm[x] == 0 || label[x] != kLabelBeyond) continue;
            const double z = z_mm[x] * 1e-3;
            const double behind = -(wall.n.dot(cv::Vec3d((x - g.cx) / g.fx * z, ry * z, z)) + wall.d);
            if (behind <= 0) continue;
            ++h[std::min(kBins - 1, static_cast<int>(behind / kBinM))];
            ++total;
        }
    }
    return total >= kMinSamples ? quantile_of(h, total, quantile) : -1;
}

}  // namespace roomsense::algo
