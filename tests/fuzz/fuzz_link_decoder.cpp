// libFuzzer target: the link's stream decoder and payload decoding on arbitrary bytes. Whatever the
// input, the decoder must neither crash nor read out of bounds (ASan and UBSan watch), and every frame
// it accepts must carry a payload nanopb can be asked to decode.
#include "app/link/protocol.hpp"

#include <cstddef>
#include <cstdint>

namespace {

struct Sink : roomsense::app::link::StreamDecoder::Sink {
    void frame(const roomsense::app::link::DecodedFrame& f) override {
        roomsense_v1_RoomDescriptor d = roomsense_v1_RoomDescriptor_init_zero;
        roomsense_v1_Status s = roomsense_v1_Status_init_zero;
        if (f.type == roomsense::app::link::MessageType::room_descriptor) roomsense::app::link::decode_payload(f, &d);
        else
            roomsense::app::link::decode_payload(f, &s);
    }
    void damaged(const char*, std::size_t) override {}
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    Sink sink;
    roomsense::app::link::StreamDecoder decoder(sink);
    // Fed in uneven chunks, as a serial port delivers them.
    std::size_t i = 0, step = 1;
    while (i < size) {
        const std::size_t n = size - i < step ? size - i : step;
        decoder.feed(data + i, n);
        i += n;
        step = step * 3 % 97 + 1;
    }
    decoder.finish();
    return 0;
}
