// What the loop puts on the link: a RoomDescriptor per frame and a Status every few frames, built
// from the frame's result and the telemetry: the room stage's floor, ceiling, walls and cuboid, or
// STATUS_NO_ROOM when it found no floor and no wall.
#pragma once

#include "app/link/protocol.hpp"
#include "app/pipeline.hpp"
#include "app/telemetry.hpp"
#include "hal/io/byte_link.hpp"
#include "hal/stereo_source.hpp"

#include <cstdint>

namespace roomsense::app::link {

struct FrameFacts {
    std::uint64_t frame = 0;
    bool deadline_miss = false;
    bool source_gap = false;
    bool source_stalled = false;
    std::int64_t total_ns = 0;
    std::int64_t emit_ns = 0;
};

// `stages`: what the pipeline's stages said of this frame (Pipeline::facts), for a valid frame.
void fill_descriptor(const hal::StereoFrame& frame, bool valid, const algo::DescriptorFacts& stages,
                     const FrameFacts& facts, roomsense_v1_RoomDescriptor& out);
void fill_status(const Telemetry& telemetry, const hal::ByteLinkStats& link, std::uint64_t source_drops,
                 std::int64_t uptime_ns, roomsense_v1_Status& out);

// The link end of the loop: encodes and sends (no allocation; the frame buffer is its own).
class LinkWriter {
public:
    LinkWriter(hal::ByteLink& link, int status_every_frames) : link_(link), status_every_(status_every_frames) {}
    void frame(const hal::StereoFrame& frame, bool valid, const algo::DescriptorFacts& stages, const FrameFacts& facts,
               const Telemetry& telemetry, std::uint64_t source_drops, std::int64_t uptime_ns);
    void status(const Telemetry& telemetry, std::uint64_t source_drops, std::int64_t uptime_ns, std::int64_t now_ns);
    hal::ByteLink& link() { return link_; }

private:
    hal::ByteLink& link_;
    int status_every_;
    std::uint32_t sequence_ = 0;
    std::uint8_t buffer_[kFrameBufferBytes];
    roomsense_v1_RoomDescriptor descriptor_ = roomsense_v1_RoomDescriptor_init_zero;
    roomsense_v1_Status status_ = roomsense_v1_Status_init_zero;
};

}  // namespace roomsense::app::link
