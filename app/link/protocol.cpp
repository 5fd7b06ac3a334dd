#include "app/link/protocol.hpp"

#include <pb_decode.h>
#include <pb_encode.h>
#include <zlib.h>

#include <cstring>

namespace roomsense::app::link {
namespace {

const pb_msgdesc_t* fields_of(MessageType type) {
    switch (type) {
        case MessageType::room_descriptor: return roomsense_v1_RoomDescriptor_fields;
        case MessageType::status: return roomsense_v1_Status_fields;
    }
    return nullptr;
}

}  // namespace

const char* message_name(MessageType type) {
    switch (type) {
        case MessageType::room_descriptor: return "roomsense.v1.RoomDescriptor";
        case MessageType::status: return "roomsense.v1.Status";
    }
    return "unknown";
}

std::uint32_t crc32_iso_hdlc(const std::uint8_t* data, std::size_t n) {
    return static_cast<std::uint32_t>(::crc32(::crc32(0L, Z_NULL, 0), data, static_cast<uInt>(n)));
}

std::size_t cobs_encode(const std::uint8_t* in, std::size_t n, std::uint8_t* out) {
    std::size_t code_at = 0, o = 1;
    std::uint8_t code = 1;
    for (std::size_t i = 0; i < n; ++i) {
        if (in[i] == 0) {
            out[code_at] = code;
            code_at = o++;
            code = 1;
            continue;
        }
        out[o++] = in[i];
        if (++code == 0xFF) {
            out[code_at] = code;
            code_at = o++;
            code = 1;
        }
    }
    out[code_at] = code;
    return o;
}

std::size_t cobs_decode(const std::uint8_t* in, std::size_t n, std::uint8_t* out) {
    std::size_t i = 0, o = 0;
    while (i < n) {
        const std::uint8_t code = in[i++];
        if (code == 0 || i + code - 1 > n) return 0;
        for (std::uint8_t k = 1; k < code; ++k) {
            if (in[i] == 0) return 0;
            out[o++] = in[i++];
        }
        if (code != 0xFF && i < n) out[o++] = 0;
    }
    return o;
}

std::size_t encode_frame(MessageType type, std::uint32_t sequence, const void* message, std::uint8_t* frame,
                         std::size_t capacity) {
    std::uint8_t raw[kMaxRawBytes];
    raw[0] = kVersion;
    raw[1] = static_cast<std::uint8_t>(type);
    for (int k = 0; k < 4; ++k) raw[2 + k] = static_cast<std::uint8_t>(sequence >> (8 * k));
    pb_ostream_t stream = pb_ostream_from_buffer(raw + kHeaderBytes, kMaxPayloadBytes);
    if (!pb_encode(&stream, fields_of(type), message)) return 0;
    const std::size_t body = kHeaderBytes + stream.bytes_written;
    const std::uint32_t crc = crc32_iso_hdlc(raw, body);
    for (int k = 0; k < 4; ++k) raw[body + static_cast<std::size_t>(k)] = static_cast<std::uint8_t>(crc >> (8 * k));
    const std::size_t raw_bytes = body + kCrcBytes;
    if (capacity < raw_bytes + raw_bytes / 254 + 2) return 0;
    const std::size_t n = cobs_encode(raw, raw_bytes, frame);
    frame[n] = 0;
    return n + 1;
}

void StreamDecoder::feed(const std::uint8_t* data, std::size_t n) {
    for (std::size_t i = 0; i < n; ++i) {
        if (data[i] == 0) {
            end_of_frame();
            continue;
        }
        if (length_ < sizeof encoded_) encoded_[length_++] = data[i];
        else
            overflow_ = true;
    }
}

void StreamDecoder::finish() {
    if (length_ > 0 || overflow_) sink_.damaged("truncated: no delimiter at the end of the stream", length_);
    length_ = 0;
    overflow_ = false;
}

void StreamDecoder::end_of_frame() {
    const std::size_t n = length_;
    length_ = 0;
    if (overflow_) {
        overflow_ = false;
        sink_.damaged("longer than any frame", n);
        return;
    }
    if (n == 0) return;  // back-to-back delimiters: nothing between them
    const std::size_t raw_bytes = cobs_decode(encoded_, n, raw_);
    if (raw_bytes == 0) return sink_.damaged("not valid COBS", n);
    if (raw_bytes < kHeaderBytes + kCrcBytes) return sink_.damaged("shorter than a header and a CRC", n);
    const std::size_t body = raw_bytes - kCrcBytes;
    std::uint32_t crc = 0;
    for (int k = 0; k < 4; ++k) crc |= static_cast<std::uint32_t>(raw_[body + static_cast<std::size_t>(k)]) << (8 * k);
    if (crc != crc32_iso_hdlc(raw_, body)) return sink_.damaged("CRC mismatch", n);
    if (raw_[0] != kVersion) return sink_.damaged("unknown version", n);
    if (raw_[1] != static_cast<std::uint8_t>(MessageType::room_descriptor) &&
        raw_[1] != static_cast<std::uint8_t>(MessageType::status))
        return sink_.damaged("unknown message type", n);
    DecodedFrame f;
    f.type = static_cast<MessageType>(raw_[1]);
    for (int k = 0; k < 4; ++k) f.sequence |= static_cast<std::uint32_t>(raw_[2 + k]) << (8 * k);
    f.payload = raw_ + kHeaderBytes;
    f.payload_bytes = body - kHeaderBytes;
    sink_.frame(f);
}

bool decode_payload(const DecodedFrame& f, void* message) {
    pb_istream_t stream = pb_istream_from_buffer(f.payload, f.payload_bytes);
    return pb_decode(&stream, fields_of(f.type), message);
}

}  // namespace roomsense::app::link
