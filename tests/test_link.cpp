// The descriptor link: CRC and COBS against their standard vectors, frames round-trip, a receiver
// resynchronises after garbage, truncation and bit flips, and the serial HAL never blocks the loop.
#include "app/link/descriptor.hpp"
#include "app/link/protocol.hpp"
#include "hal/clock.hpp"
#include "hal/io/byte_link.hpp"
#include "tests/support/test_support.hpp"

#include <gtest/gtest.h>

#include <fcntl.h>
#include <pty.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <random>
#include <string>
#include <vector>

namespace lk = roomsense::app::link;
using roomsense::hal::ByteLink;
using roomsense::hal::ByteLinkOptions;

namespace {

struct Collector : lk::StreamDecoder::Sink {
    std::vector<std::uint32_t> sequences;
    std::vector<std::string> reasons;
    void frame(const lk::DecodedFrame& f) override {
        roomsense_v1_RoomDescriptor d = roomsense_v1_RoomDescriptor_init_zero;
        ASSERT_TRUE(lk::decode_payload(f, &d));
        EXPECT_EQ(d.frame, f.sequence);  // the tests below number both alike
        sequences.push_back(f.sequence);
    }
    void damaged(const char* reason, std::size_t) override { reasons.emplace_back(reason); }
};

std::vector<std::uint8_t> frame_bytes(std::uint32_t seq) {
    roomsense_v1_RoomDescriptor d = roomsense_v1_RoomDescriptor_init_zero;
    d.frame = seq;
    d.capture_t_ns = 1403715273262142976 + seq;
    d.valid = true;
    d.status_flags = roomsense_v1_StatusFlag_STATUS_NO_ROOM;
    d.walls_count = 3;
    for (int i = 0; i < 3; ++i) d.walls[i].distance_mm = 1000 * (i + 1);
    std::vector<std::uint8_t> out(lk::kFrameBufferBytes);
    out.resize(lk::encode_frame(lk::MessageType::room_descriptor, seq, &d, out.data(), out.size()));
    return out;
}

}  // namespace

TEST(LinkProtocol, Crc32IsoHdlcCheckValue) {
    const char* check = "123456789";
    EXPECT_EQ(lk::crc32_iso_hdlc(reinterpret_cast<const std::uint8_t*>(check), 9), 0xCBF43926u);
}

TEST(LinkProtocol, CobsStandardVectors) {
    // The vectors of Cheshire and Baker's paper as commonly listed (delimiter not included).
    const std::vector<std::pair<std::vector<std::uint8_t>, std::vector<std::uint8_t>>> vectors = {
        {{0x00}, {0x01, 0x01}},
        {{0x00, 0x00}, {0x01, 0x01, 0x01}},
        {{0x00, 0x11, 0x00}, {0x01, 0x02, 0x11, 0x01}},
        {{0x11, 0x22, 0x00, 0x33}, {0x03, 0x11, 0x22, 0x02, 0x33}},
        {{0x11, 0x22, 0x33, 0x44}, {0x05, 0x11, 0x22, 0x33, 0x44}},
        {{0x11, 0x00, 0x00, 0x00}, {0x02, 0x11, 0x01, 0x01, 0x01}},
    };
    for (const auto& [raw, coded] : vectors) {
        std::vector<std::uint8_t> enc(raw.size() + 4), dec(raw.size() + 4);
        enc.resize(lk::cobs_encode(raw.data(), raw.size(), enc.data()));
        EXPECT_EQ(enc, coded);
        dec.resize(lk::cobs_decode(coded.data(), coded.size(), dec.data()));
        EXPECT_EQ(dec, raw);
    }
    // 254 non-zero bytes: one full block (0xFF) and an empty last block.
    std::vector<std::uint8_t> raw(254), enc(260), dec(260);
    for (int i = 0; i < 254; ++i) raw[static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(i + 1);
    enc.resize(lk::cobs_encode(raw.data(), raw.size(), enc.data()));
    ASSERT_EQ(enc.size(), 256u);
    EXPECT_EQ(enc[0], 0xFF);
    EXPECT_EQ(enc[255], 0x01);
    dec.resize(lk::cobs_decode(enc.data(), enc.size(), dec.data()));
    EXPECT_EQ(dec, raw);
    const std::uint8_t bad[] = {0x05, 0x11};  // a code past the end
    EXPECT_EQ(lk::cobs_decode(bad, sizeof bad, dec.data()), 0u);
}

TEST(LinkProtocol, FramesRoundTripAndFitTheBudget) {
    Collector c;
    lk::StreamDecoder decoder(c);
    for (std::uint32_t s = 0; s < 20; ++s) {
        const auto f = frame_bytes(s);
        EXPECT_LE(f.size(), 128u) << "a typical descriptor";
        EXPECT_EQ(std::count(f.begin(), f.end(), 0), 1) << "one delimiter, at the end";
        decoder.feed(f.data(), f.size());
    }
    decoder.finish();
    EXPECT_EQ(c.sequences.size(), 20u);
    EXPECT_TRUE(c.reasons.empty());
    EXPECT_LE(lk::kMaxFrameBytes, lk::kFrameBufferBytes);
}

TEST(LinkProtocol, ResynchronisesAfterGarbageTruncationAndBitFlips) {
    std::mt19937 rng(7);
    std::vector<std::uint8_t> stream;
    std::vector<bool> intact;
    for (std::uint32_t s = 0; s < 300; ++s) {
        auto f = frame_bytes(s);
        const int damage = static_cast<int>(rng() % 5);
        if (damage == 1) f[1 + rng() % (f.size() - 2)] ^= static_cast<std::uint8_t>(1u << (rng() % 8));  // a bit flip
        if (damage == 2) f.resize(f.size() / 2), f.push_back(0);                                         // truncated
        if (damage == 3) {  // garbage first
            for (int k = 0; k < 40; ++k) stream.push_back(static_cast<std::uint8_t>(rng()));
            stream.push_back(0);
        }
        intact.push_back(damage == 0 || damage == 3 || damage == 4);
        stream.insert(stream.end(), f.begin(), f.end());
    }
    Collector c;
    lk::StreamDecoder decoder(c);
    for (std::size_t i = 0; i < stream.size(); i += 37)
        decoder.feed(stream.data() + i, std::min<std::size_t>(37, stream.size() - i));
    decoder.finish();
    std::vector<std::uint32_t> expected;
    for (std::uint32_t s = 0; s < 300; ++s)
        if (intact[s]) expected.push_back(s);
    EXPECT_EQ(c.sequences, expected) << "every intact frame decoded, every damaged one rejected";
    EXPECT_GT(c.reasons.size(), 0u);
}

TEST(ByteLink, APtyNobodyReadsNeverBlocksAndCountsDrops) {
    int master = -1, slave = -1;
    char name[128];
    if (openpty(&master, &slave, name, nullptr, nullptr) != 0)
        GTEST_SKIP() << "no pseudo-terminals in this environment (openpty: " << std::strerror(errno) << ")";
    ByteLinkOptions o;
    o.path = name;
    ByteLink link(o);
    ASSERT_TRUE(link.open());
    const auto f = frame_bytes(1);
    const std::int64_t start = roomsense::hal::monotonic_ns();
    for (int i = 0; i < 5000; ++i) link.send(f.data(), f.size(), roomsense::hal::monotonic_ns());
    const double ms = static_cast<double>(roomsense::hal::monotonic_ns() - start) / 1e6;
    EXPECT_GT(link.stats().frames_dropped, 0u) << "the pty buffer and the queue fill up";
    EXPECT_EQ(link.stats().frames_sent + link.stats().frames_dropped + link.frames_in_queue(), 5000u);
    // Sent and written agree: every sent frame's bytes were written, and at most one frame is part-written.
    EXPECT_GE(link.stats().bytes_written, link.stats().frames_sent * f.size());
    EXPECT_LT(link.stats().bytes_written, (link.stats().frames_sent + 1) * f.size());
    std::printf("[ measured ] 5000 sends to an unread pty: %.1f ms, %llu dropped\n", ms,
                static_cast<unsigned long long>(link.stats().frames_dropped));
    // A slow reader now takes some: later sends succeed again and what it reads decodes.
    Collector c;
    lk::StreamDecoder decoder(c);
    std::uint8_t buf[65536];
    ::fcntl(master, F_SETFL, O_NONBLOCK);
    for (int round = 0; round < 50; ++round) {
        const ssize_t n = ::read(master, buf, sizeof buf);
        if (n > 0) decoder.feed(buf, static_cast<std::size_t>(n));
        link.send(f.data(), f.size(), roomsense::hal::monotonic_ns());
    }
    EXPECT_GT(c.sequences.size(), 10u);
    ::close(master);
    // The other end gone: writes fail, the link closes and reopens with backoff, nothing blocks.
    for (int i = 0; i < 100; ++i) link.send(f.data(), f.size(), roomsense::hal::monotonic_ns());
    ::close(slave);
}

TEST(ByteLink, AFifoWithoutAReaderIsRetriedNotFatal) {
    roomsense::testing::ScratchDir dir;
    const std::string fifo = (dir.path() / "link.fifo").string();
    ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
    ByteLinkOptions o;
    o.path = fifo;
    o.reopen_backoff_ms = 1;
    ByteLink link(o);
    EXPECT_FALSE(link.open());
    const auto f = frame_bytes(2);
    EXPECT_FALSE(link.send(f.data(), f.size(), roomsense::hal::monotonic_ns()));
    EXPECT_EQ(link.stats().frames_dropped, 1u);
    const int reader = ::open(fifo.c_str(), O_RDONLY | O_NONBLOCK);
    ASSERT_GE(reader, 0);
    ::usleep(3000);
    EXPECT_TRUE(link.send(f.data(), f.size(), roomsense::hal::monotonic_ns()));
    std::uint8_t buf[256];
    EXPECT_EQ(::read(reader, buf, sizeof buf), static_cast<ssize_t>(f.size()));
    ::close(reader);
}

TEST(ByteLink, ADirectoryIsNotALink) {
    roomsense::testing::ScratchDir dir;
    ByteLinkOptions o;
    o.path = dir.str();
    try {
        ByteLink link(o);
        FAIL() << "expected an error";
    } catch (const std::runtime_error& e) {
        EXPECT_NE(std::string(e.what()).find(dir.str()), std::string::npos);
        EXPECT_NE(std::string(e.what()).find("directory"), std::string::npos);
    }
}

// Issue: '--link /dev/ttyUSB0' without the adapter created a regular file in /dev.
TEST(ByteLink, AMissingSerialDeviceIsNeverCreatedAndIsRetried) {
    const std::string path = "/dev/ttyRoomsenseTest0";
    ASSERT_NE(::access(path.c_str(), F_OK), 0) << path << " exists already";
    ByteLinkOptions o;
    o.path = path;
    o.reopen_backoff_ms = 1;
    ByteLink link(o);  // not an error: an unplugged adapter is retried
    EXPECT_FALSE(link.open());
    EXPECT_NE(link.describe().find("device absent"), std::string::npos) << link.describe();
    const auto f = frame_bytes(3);
    for (int i = 0; i < 5; ++i) {
        EXPECT_FALSE(link.send(f.data(), f.size(), roomsense::hal::monotonic_ns()));
        ::usleep(2000);
    }
    EXPECT_NE(::access(path.c_str(), F_OK), 0) << "the link created " << path;
    EXPECT_EQ(link.stats().frames_dropped, 5u);
    EXPECT_GE(link.stats().failed_opens, 2u) << "retried with its backoff";
}

// The same for a device-like name outside /dev: never created either.
TEST(ByteLink, AttyNamedPathIsNotCreated) {
    roomsense::testing::ScratchDir dir;
    const std::string path = (dir.path() / "ttyUSB7").string();
    ByteLinkOptions o;
    o.path = path;
    ByteLink link(o);
    EXPECT_FALSE(link.open());
    EXPECT_NE(::access(path.c_str(), F_OK), 0);
}

// Issue: '/dev/full' as the link reported "3 messages sent, 0 bytes written".
TEST(ByteLink, SentAndWrittenAgreeOnAFullDevice) {
    if (::access("/dev/full", W_OK) != 0) GTEST_SKIP() << "no /dev/full";
    ByteLinkOptions o;
    o.path = "/dev/full";
    o.reopen_backoff_ms = 1;
    ByteLink link(o);
    const auto f = frame_bytes(4);
    for (int i = 0; i < 20; ++i) {
        link.send(f.data(), f.size(), roomsense::hal::monotonic_ns());
        ::usleep(1500);
    }
    EXPECT_EQ(link.stats().bytes_written, 0u);
    EXPECT_EQ(link.stats().frames_sent, 0u) << "no byte was written, so no message was sent";
    EXPECT_EQ(link.stats().frames_dropped + link.frames_in_queue(), 20u);
    EXPECT_GT(link.stats().write_errors, 0u);
    EXPECT_GT(link.stats().reopens, 0u);
}

// A FIFO whose reader leaves: EPIPE closes it, the frames in the queue are dropped, and when a reader
// comes back the link reopens and what it reads decodes.
TEST(ByteLink, AFifoWhoseReaderLeavesIsReopenedWhenOneReturns) {
    roomsense::testing::ScratchDir dir;
    const std::string fifo = (dir.path() / "link.fifo").string();
    ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
    int reader = ::open(fifo.c_str(), O_RDONLY | O_NONBLOCK);
    ASSERT_GE(reader, 0);
    ByteLinkOptions o;
    o.path = fifo;
    o.reopen_backoff_ms = 1;
    ByteLink link(o);
    ASSERT_TRUE(link.open());
    const auto f = frame_bytes(5);
    EXPECT_TRUE(link.send(f.data(), f.size(), roomsense::hal::monotonic_ns()));
    ::close(reader);  // the reader leaves
    for (int i = 0; i < 5; ++i) link.send(f.data(), f.size(), roomsense::hal::monotonic_ns());
    EXPECT_FALSE(link.open());
    EXPECT_GT(link.stats().write_errors, 0u);
    reader = ::open(fifo.c_str(), O_RDONLY | O_NONBLOCK);
    ASSERT_GE(reader, 0);
    ::usleep(3000);
    EXPECT_TRUE(link.send(f.data(), f.size(), roomsense::hal::monotonic_ns()));
    EXPECT_GE(link.stats().reopens, 1u);
    Collector c;
    lk::StreamDecoder decoder(c);
    std::uint8_t buf[4096];
    const ssize_t n = ::read(reader, buf, sizeof buf);
    ASSERT_GT(n, 0);
    decoder.feed(buf, static_cast<std::size_t>(n));
    EXPECT_EQ(c.sequences.size(), 1u);
    ::close(reader);
}
