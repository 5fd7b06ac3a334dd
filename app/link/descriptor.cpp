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
    std::uint32_t flags = roomsense_v1_StatusFlag_STATUS_NO_ROOM;  // no room stage in this build
    if (facts.deadline_miss) flags |= roomsense_v1_StatusFlag_STATUS_DEADLINE_MISS;
    if (facts.source_gap) flags |= roomsense_v1_StatusFlag_STATUS_SOURCE_GAP;
    if (!valid || !stages.depth) flags |= roomsense_v1_StatusFlag_STATUS_NO_DEPTH;
    out.status_flags = flags;
    if (valid) {
        if (stages.dense_fraction >= 0) out.dense_permille = permille(stages.dense_fraction);
        if (stages.wall_fraction >= 0) out.wall_permille = permille(stages.wall_fraction);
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
    const auto table = stage_table();
    for (std::size_t i = 0; i < table.size() && out.stages_count < 16; ++i) {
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
