#include "app/link/descriptor.hpp"

#include <algorithm>
#include <cmath>

namespace roomsense::app::link {
namespace {

std::uint32_t to_us(std::int64_t ns) {
    return static_cast<std::uint32_t>(std::clamp<std::int64_t>(ns / 1000, 0, 0xFFFFFFFF));
}

std::uint32_t permille(double fraction) {
    return static_cast<std::uint32_t>(std::lround(std::clamp(fraction, 0.0, 1.0) * 1000));
}

std::uint32_t percent(double fraction) { return static_cast<std::uint32_t>(std::lround(std::clamp(fraction, 0.0, 1.0) * 100)); }

roomsense_v1_Plane to_wire(const algo::RoomSurface& s) {
    roomsense_v1_Plane p = roomsense_v1_Plane_init_zero;
    p.normal_x_e4 = static_cast<std::int32_t>(std::lround(s.plane.n[0] * 1e4));
    p.normal_y_e4 = static_cast<std::int32_t>(std::lround(s.plane.n[1] * 1e4));
    p.normal_z_e4 = static_cast<std::int32_t>(std::lround(s.plane.n[2] * 1e4));
    p.distance_mm = static_cast<std::int32_t>(std::lround(std::clamp(s.plane.d, -2e6, 2e6) * 1e3));
    p.confidence_pct = percent(s.confidence);
    return p;
}

std::uint32_t to_mm(double m) { return m > 0 ? static_cast<std::uint32_t>(std::lround(std::min(m, 4e6) * 1e3)) : 0; }

// The room model: floor, ceiling, walls and the cuboid (a dimension not seen is 0).
void fill_room(const algo::RoomModel& room, roomsense_v1_RoomDescriptor& out) {
    if (room.has_floor) out.has_floor = true, out.floor = to_wire(room.floor);
    if (room.has_ceiling) out.has_ceiling = true, out.ceiling = to_wire(room.ceiling);
    constexpr auto kWireWalls = sizeof(out.walls) / sizeof(out.walls[0]);
    for (int i = 0; i < room.wall_count && out.walls_count < kWireWalls; ++i) out.walls[out.walls_count++] = to_wire(room.walls[i]);
    out.has_cuboid = true;
    out.cuboid.width_mm = to_mm(room.width_m);
    out.cuboid.depth_mm = to_mm(room.depth_m);
    out.cuboid.height_mm = to_mm(room.height_m);
    out.cuboid.yaw_cdeg = static_cast<std::int32_t>(std::lround(room.yaw_deg * 100));
}

roomsense_v1_RoomFunction to_wire(algo::RoomType type) {
    switch (type) {
        case algo::RoomType::hall: return roomsense_v1_RoomFunction_FUNCTION_HALL;
        case algo::RoomType::corridor: return roomsense_v1_RoomFunction_FUNCTION_CORRIDOR;
        case algo::RoomType::kitchen: return roomsense_v1_RoomFunction_FUNCTION_KITCHEN;
        case algo::RoomType::dining: return roomsense_v1_RoomFunction_FUNCTION_DINING;
        case algo::RoomType::bedroom: return roomsense_v1_RoomFunction_FUNCTION_BEDROOM;
        case algo::RoomType::bathroom: return roomsense_v1_RoomFunction_FUNCTION_BATHROOM;
        case algo::RoomType::unknown: break;
    }
    return roomsense_v1_RoomFunction_FUNCTION_UNKNOWN;
}

// Doors and openings: centre in mm in the camera frame, size, the wall they are in, what lies beyond.
void fill_doors(const algo::DoorList& doors, const algo::RoomFunction* beyond, roomsense_v1_RoomDescriptor& out) {
    constexpr auto kWireDoors = sizeof(out.doors) / sizeof(out.doors[0]);
    for (int i = 0; i < doors.count && out.doors_count < kWireDoors; ++i) {
        const algo::Door& d = doors.doors[i];
        roomsense_v1_Door& w = out.doors[out.doors_count++];
        w = roomsense_v1_Door_init_zero;
        w.state = d.state == algo::DoorState::closed ? roomsense_v1_DoorState_DOOR_CLOSED
                  : d.state == algo::DoorState::open ? roomsense_v1_DoorState_DOOR_OPEN
                                                     : roomsense_v1_DoorState_DOOR_OPEN_BOUNDARY;
        auto mm = [](double m) { return static_cast<std::int32_t>(std::lround(std::clamp(m, -2e6, 2e6) * 1e3)); };
        w.centre_x_mm = mm(d.centre[0]);
        w.centre_y_mm = mm(d.centre[1]);
        w.centre_z_mm = mm(d.centre[2]);
        w.width_mm = to_mm(d.width_m);
        w.height_mm = to_mm(d.height_m);
        w.confidence_pct = percent(d.confidence);
        w.wall = static_cast<std::uint32_t>(d.wall);
        if (beyond != nullptr) {
            w.beyond = to_wire(beyond[i].type);
            w.beyond_confidence_pct = percent(beyond[i].confidence);
        }
    }
}

}  // namespace

void fill_descriptor(const hal::StereoFrame& frame, bool valid, const algo::DescriptorFacts& stages,
                     const FrameFacts& facts, roomsense_v1_RoomDescriptor& out) {
    out = roomsense_v1_RoomDescriptor_init_zero;
    out.frame = facts.frame;
    out.source_sequence = frame.sequence;
    out.capture_t_ns = frame.t_ns;
    out.capture_clock = roomsense_v1_Clock_CLOCK_SOURCE;
    out.emit_t_ns = facts.emit_ns;
    out.valid = valid;
    out.total_us = to_us(facts.total_ns);
    const bool room = valid && stages.room != nullptr && stages.room->found;
    std::uint32_t flags = room ? 0u : static_cast<std::uint32_t>(roomsense_v1_StatusFlag_STATUS_NO_ROOM);
    if (facts.deadline_miss) flags |= roomsense_v1_StatusFlag_STATUS_DEADLINE_MISS;
    if (facts.source_gap) flags |= roomsense_v1_StatusFlag_STATUS_SOURCE_GAP;
    if (facts.source_stalled) flags |= roomsense_v1_StatusFlag_STATUS_SOURCE_STALLED;
    if (!valid || !stages.depth) flags |= roomsense_v1_StatusFlag_STATUS_NO_DEPTH;
    out.status_flags = flags;
    if (valid) {
        if (stages.dense_fraction >= 0) out.dense_permille = permille(stages.dense_fraction);
        if (stages.wall_fraction >= 0) out.wall_permille = permille(stages.wall_fraction);
    }
    if (room) fill_room(*stages.room, out);
    if (room && stages.doors != nullptr) fill_doors(*stages.doors, stages.beyond, out);
    if (room && stages.function != nullptr) {
        out.function = to_wire(stages.function->type);
        out.function_confidence_pct = percent(stages.function->confidence);
    }
}

void fill_status(const Telemetry& telemetry, const hal::ByteLinkStats& link, std::uint64_t source_drops,
                 std::int64_t uptime_ns, roomsense_v1_Status& out) {
    out = roomsense_v1_Status_init_zero;
    out.frames = telemetry.frames;
    out.invalid_frames = telemetry.invalid_frames;
    out.source_drops = source_drops;
    out.overruns = telemetry.deadline_misses;
    out.link_drops = link.frames_dropped;
    out.link_reopens = link.reopens;
    out.uptime_ms = static_cast<std::uint64_t>(std::max<std::int64_t>(0, uptime_ns / 1000000));
    out.degrade_level = static_cast<std::uint32_t>(telemetry.degrade_level);
    out.frames_skipped = telemetry.skipped_frames;
    const auto table = stage_table();
    constexpr auto kWireStages = sizeof(out.stages) / sizeof(out.stages[0]);
    for (std::size_t i = 0; i < table.size() && out.stages_count < kWireStages; ++i) {
        const LatencyHistogram& h = telemetry.stage(i);
        if (h.count() == 0 || table[i].wire == roomsense_v1_Stage_STAGE_UNSPECIFIED) continue;
        roomsense_v1_StageTiming& s = out.stages[out.stages_count++];
        s.stage = table[i].wire;
        s.p50_us = to_us(h.quantile_ns(0.5));
        s.p99_us = to_us(h.quantile_ns(0.99));
        s.max_us = to_us(h.max_ns());
    }
}

void LinkWriter::frame(const hal::StereoFrame& frame, bool valid, const algo::DescriptorFacts& stages,
                       const FrameFacts& facts, const Telemetry& telemetry, std::uint64_t source_drops,
                       std::int64_t uptime_ns) {
    fill_descriptor(frame, valid, stages, facts, descriptor_);
    const std::size_t n =
        encode_frame(MessageType::room_descriptor, sequence_++, &descriptor_, buffer_, sizeof buffer_);
    if (n > 0) link_.send(buffer_, n, facts.emit_ns);
    if (status_every_ > 0 && (facts.frame + 1) % static_cast<std::uint64_t>(status_every_) == 0)
        status(telemetry, source_drops, uptime_ns, facts.emit_ns);
}

void LinkWriter::status(const Telemetry& telemetry, std::uint64_t source_drops, std::int64_t uptime_ns,
                        std::int64_t now_ns) {
    fill_status(telemetry, link_.stats(), source_drops, uptime_ns, status_);
    const std::size_t n = encode_frame(MessageType::status, sequence_++, &status_, buffer_, sizeof buffer_);
    if (n > 0) link_.send(buffer_, n, now_ns);
}

}  // namespace roomsense::app::link
