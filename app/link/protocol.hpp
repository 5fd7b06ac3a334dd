// The descriptor link's wire format (docs/interface.md, "The descriptor link"):
//   frame = COBS( version u8 | type u8 | sequence u32 LE | payload | CRC-32 u32 LE ) 0x00
// payload: one nanopb-encoded message of `type`; CRC-32/ISO-HDLC (zlib's crc32: poly 0x04C11DB7
// reflected, init and xor-out 0xFFFFFFFF, check value 0xCBF43926) over version..payload. COBS leaves
// no 0x00 inside a frame, so a receiver resynchronises at the next 0x00 after any damage.
#pragma once

#include "roomsense.pb.h"

#include <cstddef>
#include <cstdint>

namespace roomsense::app::link {

inline constexpr std::uint8_t kVersion = 1;
enum class MessageType : std::uint8_t { room_descriptor = 1, status = 2 };
inline constexpr std::size_t kHeaderBytes = 6, kCrcBytes = 4;
inline constexpr std::size_t kMaxPayloadBytes = roomsense_v1_RoomDescriptor_size > roomsense_v1_Status_size
                                                    ? roomsense_v1_RoomDescriptor_size
                                                    : roomsense_v1_Status_size;
inline constexpr std::size_t kMaxRawBytes = kHeaderBytes + kMaxPayloadBytes + kCrcBytes;
// COBS adds one byte per 254 and one more; then the delimiter.
inline constexpr std::size_t kMaxFrameBytes = kMaxRawBytes + kMaxRawBytes / 254 + 2;
inline constexpr std::size_t kFrameBufferBytes = 1024;
static_assert(kMaxFrameBytes <= kFrameBufferBytes, "the largest message must fit the link's frame buffer");

const char* message_name(MessageType type);  // "roomsense.v1.RoomDescriptor", ...

std::uint32_t crc32_iso_hdlc(const std::uint8_t* data, std::size_t n);

// COBS: returns the encoded length (no delimiter), out holds at least n + n / 254 + 1 bytes.
std::size_t cobs_encode(const std::uint8_t* in, std::size_t n, std::uint8_t* out);
// Returns the decoded length, or 0 when the input is not valid COBS (a zero byte, a code past the end).
std::size_t cobs_decode(const std::uint8_t* in, std::size_t n, std::uint8_t* out);

// Encodes one message into a whole frame (delimiter included); returns its length, 0 if it does not fit.
std::size_t encode_frame(MessageType type, std::uint32_t sequence, const void* message, std::uint8_t* frame,
                         std::size_t capacity);

// A frame out of a byte stream.
struct DecodedFrame {
    MessageType type = MessageType::room_descriptor;
    std::uint32_t sequence = 0;
    const std::uint8_t* payload = nullptr;
    std::size_t payload_bytes = 0;
};

// Splits a byte stream at 0x00 delimiters and checks each frame. Feed it any chunks; it calls back
// for every intact frame and every damaged one (with the reason), in stream order. No allocation.
class StreamDecoder {
public:
    struct Sink {
        virtual ~Sink() = default;
        virtual void frame(const DecodedFrame& f) = 0;
        virtual void damaged(const char* reason, std::size_t bytes) = 0;
    };
    explicit StreamDecoder(Sink& sink) : sink_(sink) {}
    void feed(const std::uint8_t* data, std::size_t n);
    // At the end of the stream: bytes after the last delimiter are a truncated frame.
    void finish();

private:
    void end_of_frame();
    Sink& sink_;
    std::uint8_t encoded_[kFrameBufferBytes];
    std::uint8_t raw_[kFrameBufferBytes];
    std::size_t length_ = 0;
    bool overflow_ = false;
};

// Decodes a frame's payload into the message of its type (roomsense_v1_RoomDescriptor or _Status).
bool decode_payload(const DecodedFrame& f, void* message);

}  // namespace roomsense::app::link
