// The allocation-free PNG decoder against OpenCV's, and its answers to bad files.
#include "app/heap_counter.hpp"
#include "algo/core/arena.hpp"
#include "hal/io/png_reader.hpp"
#include "hal/io/png_writer.hpp"
#include "tests/support/test_support.hpp"

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <unistd.h>

#include <filesystem>
#include <fstream>

using roomsense::hal::PngInfo;
using roomsense::hal::PngReader;
using roomsense::testing::ScratchDir;

namespace {

cv::Mat random_image(cv::Size size, int type, int seed) {
    cv::Mat m(size, type);
    cv::RNG rng(static_cast<std::uint64_t>(seed));
    rng.fill(m, cv::RNG::UNIFORM, 0, CV_MAT_DEPTH(type) == CV_16U ? 65535 : 255);
    return m;
}

std::string read_error(PngReader& reader, const std::string& path, cv::Mat& dst) {
    char error[256] = {};
    EXPECT_FALSE(reader.read(path.c_str(), dst, error, sizeof error)) << path;
    return error;
}

}  // namespace

TEST(PngReader, DecodesLikeOpenCV) {
    ScratchDir dir;
    PngReader reader(640, 480);
    int seed = 1;
    for (int type : {CV_8UC1, CV_8UC3, CV_16UC1}) {
        const cv::Mat image = random_image({173, 91}, type, seed++);
        const std::string path = (dir.path() / ("img" + std::to_string(type) + ".png")).string();
        ASSERT_TRUE(cv::imwrite(path, image));
        PngInfo info;
        char error[256] = {};
        ASSERT_TRUE(reader.probe(path.c_str(), info, error, sizeof error)) << error;
        EXPECT_EQ(info.width, 173);
        EXPECT_EQ(info.height, 91);
        EXPECT_EQ(info.cv_type(), type);
        cv::Mat decoded(91, 173, type);
        ASSERT_TRUE(reader.read(path.c_str(), decoded, error, sizeof error)) << error;
        EXPECT_EQ(cv::norm(decoded, cv::imread(path, cv::IMREAD_UNCHANGED), cv::NORM_INF), 0.0);
    }
}

TEST(PngReader, DropsAlphaAndKeepsBgrOrder) {
    ScratchDir dir;
    cv::Mat bgra = random_image({64, 32}, CV_8UC4, 9);
    const std::string path = (dir.path() / "a.png").string();
    ASSERT_TRUE(cv::imwrite(path, bgra));
    PngReader reader(64, 32);
    cv::Mat bgr(32, 64, CV_8UC3);
    char error[256] = {};
    ASSERT_TRUE(reader.read(path.c_str(), bgr, error, sizeof error)) << error;
    cv::Mat expected;
    cv::cvtColor(bgra, expected, cv::COLOR_BGRA2BGR);
    EXPECT_EQ(cv::norm(bgr, expected, cv::NORM_INF), 0.0);
}

// Caught by the promise check of tests/fuzz/fuzz_png_reader: a palette image with transparency (tRNS)
// came out with 4 channels, against the header's promise of grey or BGR. Its transparency is dropped now.
TEST(PngReader, PaletteWithTransparencyIsBgr) {
    // 2x2, palette red and green, red half transparent; rows: red green / green red.
    const unsigned char png[] = {
        0x89, 0x50, 0x4e, 0x47, 0x0d, 0x0a, 0x1a, 0x0a, 0x00, 0x00, 0x00, 0x0d, 0x49, 0x48, 0x44, 0x52, 0x00,
        0x00, 0x00, 0x02, 0x00, 0x00, 0x00, 0x02, 0x08, 0x03, 0x00, 0x00, 0x00, 0x45, 0x68, 0xfd, 0x16, 0x00,
        0x00, 0x00, 0x06, 0x50, 0x4c, 0x54, 0x45, 0xff, 0x00, 0x00, 0x00, 0xff, 0x00, 0xd2, 0x87, 0xef, 0x71,
        0x00, 0x00, 0x00, 0x01, 0x74, 0x52, 0x4e, 0x53, 0x80, 0xad, 0x5e, 0x5b, 0x46, 0x00, 0x00, 0x00, 0x0c,
        0x49, 0x44, 0x41, 0x54, 0x78, 0x9c, 0x63, 0x60, 0x60, 0x04, 0x42, 0x00, 0x00, 0x0c, 0x00, 0x03, 0x2b,
        0x63, 0xcb, 0x50, 0x00, 0x00, 0x00, 0x00, 0x49, 0x45, 0x4e, 0x44, 0xae, 0x42, 0x60, 0x82,
    };
    ScratchDir dir;
    const std::string path = (dir.path() / "palette.png").string();
    std::ofstream(path, std::ios::binary).write(reinterpret_cast<const char*>(png), sizeof png);
    PngReader reader(2, 2);
    PngInfo info;
    char error[256] = {};
    ASSERT_TRUE(reader.probe(path.c_str(), info, error, sizeof error)) << error;
    EXPECT_EQ(info.channels, 3);
    EXPECT_EQ(info.cv_type(), CV_8UC3);
    cv::Mat bgr(2, 2, CV_8UC3);
    ASSERT_TRUE(reader.read(path.c_str(), bgr, error, sizeof error)) << error;
    const cv::Vec3b red(0, 0, 255), green(0, 255, 0);
    EXPECT_EQ(bgr.at<cv::Vec3b>(0, 0), red);
    EXPECT_EQ(bgr.at<cv::Vec3b>(0, 1), green);
    EXPECT_EQ(bgr.at<cv::Vec3b>(1, 0), green);
    EXPECT_EQ(bgr.at<cv::Vec3b>(1, 1), red);
}

TEST(PngReader, BadFilesAreRefusedWithAReason) {
    ScratchDir dir;
    const cv::Mat image = random_image({200, 100}, CV_8UC3, 3);
    const std::string good = (dir.path() / "good.png").string();
    ASSERT_TRUE(cv::imwrite(good, image));
    std::ifstream in(good, std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    auto write = [&](const std::string& name, const std::string& content) {
        const std::string p = (dir.path() / name).string();
        std::ofstream(p, std::ios::binary) << content;
        return p;
    };
    PngReader reader(640, 480);
    cv::Mat dst(100, 200, CV_8UC3);

    const std::string truncated = write("truncated.png", bytes.substr(0, bytes.size() / 2));
    EXPECT_NE(read_error(reader, truncated, dst).find("truncated"), std::string::npos);

    std::string flipped = bytes;
    flipped[flipped.size() / 2] = static_cast<char>(flipped[flipped.size() / 2] ^ 0x5a);
    const std::string corrupt = write("corrupt.png", flipped);
    const std::string corrupt_msg = read_error(reader, corrupt, dst);
    EXPECT_NE(corrupt_msg.find("corrupt.png: "), std::string::npos) << corrupt_msg;

    EXPECT_NE(read_error(reader, write("text.png", "this is not an image"), dst).find("not a PNG"), std::string::npos);
    EXPECT_NE(read_error(reader, write("empty.png", ""), dst).find("empty"), std::string::npos);
    EXPECT_NE(read_error(reader, (dir.path() / "missing.png").string(), dst).find("cannot open"), std::string::npos);

    cv::Mat wrong_size(100, 201, CV_8UC3);
    EXPECT_NE(read_error(reader, good, wrong_size).find("image is 200x100 8-bit BGR, expected 201x100 8-bit BGR"),
              std::string::npos);
    cv::Mat wrong_type(100, 200, CV_8UC1);
    EXPECT_NE(read_error(reader, good, wrong_type).find("expected 200x100 8-bit grey"), std::string::npos);

    // After all that, a good file still decodes.
    char error[256] = {};
    EXPECT_TRUE(reader.read(good.c_str(), dst, error, sizeof error)) << error;
    EXPECT_EQ(cv::norm(dst, image, cv::NORM_INF), 0.0);
}

TEST(PngReader, DecodingTakesNoHeapMemory) {
    if (!roomsense::app::heap_counting_enabled()) GTEST_SKIP() << "heap counting is off in this build";
    ScratchDir dir;
    const std::string path = (dir.path() / "f.png").string();
    ASSERT_TRUE(cv::imwrite(path, random_image({752, 480}, CV_8UC1, 5)));
    PngReader reader(752, 480);
    cv::Mat dst(480, 752, CV_8UC1);
    char error[256] = {};
    ASSERT_TRUE(reader.read(path.c_str(), dst, error, sizeof error));
    const auto before = roomsense::app::heap_allocation_count();
    for (int i = 0; i < 5; ++i) ASSERT_TRUE(reader.read(path.c_str(), dst, error, sizeof error));
    EXPECT_EQ(roomsense::app::heap_allocation_count() - before, 0u);
}

TEST(PngWriter, WritesWhatTheReaderAndOpenCvReadBack) {
    // 8-bit grey, BGR and BGRA, 16-bit grey and BGR: OpenCV's order and PNG's byte order kept.
    const auto dir = std::filesystem::temp_directory_path() / ("roomsense_png_writer_" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir);
    cv::RNG rng(5);
    for (const int type : {CV_8UC1, CV_8UC3, CV_8UC4, CV_16UC1, CV_16UC3}) {
        cv::Mat image(13, 21, type);
        rng.fill(image, cv::RNG::UNIFORM, 0, CV_MAT_DEPTH(type) == CV_16U ? 65535 : 255);
        const std::string path = (dir / "image.png").string();
        std::string error;
        ASSERT_TRUE(roomsense::hal::write_png(path, image, error)) << error;
        const cv::Mat back = cv::imread(path, cv::IMREAD_UNCHANGED);
        ASSERT_EQ(back.type(), type);
        EXPECT_EQ(cv::norm(back, image, cv::NORM_INF), 0.0) << "type " << type;
    }
    std::string error;
    EXPECT_FALSE(roomsense::hal::write_png((dir / "f.png").string(), cv::Mat(4, 4, CV_32FC1, cv::Scalar(0)), error));
    EXPECT_NE(error.find("f.png: cannot write a PNG of this image type"), std::string::npos) << error;
    EXPECT_FALSE(roomsense::hal::write_png((dir / "no" / "such" / "g.png").string(), cv::Mat(4, 4, CV_8UC1), error));
    EXPECT_NE(error.find("g.png: cannot write"), std::string::npos) << error;
    std::filesystem::remove_all(dir);
}

TEST(Arena, ClaimsAreSummedByNameAndTrimKeepsOnlyThem) {
    roomsense::algo::Arena arena(std::size_t{64} << 20, "memory.arena_mb");
    arena.array<float>(1000, "a");
    arena.array<std::uint8_t>(10, "b");
    arena.array<float>(1000, "a");
    std::size_t summed = 0;
    for (int i = 0; i < arena.claim_names(); ++i) summed += arena.claims()[i].bytes;
    ASSERT_EQ(arena.claim_names(), 2);
    EXPECT_STREQ(arena.claims()[0].what, "a");
    EXPECT_EQ(arena.claims()[0].count, 2);
    EXPECT_EQ(summed, arena.used_bytes()) << "the claims (with their alignment) are the whole use";
    const std::size_t pages = (arena.used_bytes() + 4095) / 4096 * 4096;
    arena.trim();
    EXPECT_EQ(arena.capacity_bytes(), pages) << "the used bytes rounded up to a page";
    EXPECT_THROW(arena.array<std::uint8_t>(8192, "d"), roomsense::algo::ArenaExhausted);
}

TEST(Arena, StagesShareOneScratchRegionAsLargeAsTheLargestStages) {
    roomsense::algo::Arena arena(std::size_t{4} << 20, "memory.arena_mb");
    auto* own = arena.array<float>(1000, "own");
    arena.begin_scratch();
    auto* first = arena.scratch_array<float>(100000, "first stage");
    auto* first_more = arena.scratch_array<float>(1000, "first stage");
    arena.end_scratch();
    arena.begin_scratch();
    auto* second = arena.scratch_array<std::uint8_t>(1000, "second stage");
    arena.end_scratch();
    EXPECT_EQ(static_cast<void*>(first), static_cast<void*>(second)) << "each stage's scratch starts the region";
    EXPECT_NE(static_cast<void*>(first_more), static_cast<void*>(first));
    EXPECT_GE(arena.scratch_bytes(), 101000 * sizeof(float));
    EXPECT_LT(arena.scratch_bytes(), 101000 * sizeof(float) + 64) << "the largest stage's, not the sum";
    EXPECT_EQ(arena.used_bytes(), 1000 * sizeof(float) + arena.scratch_bytes());
    // The stages' own claims never overlap the scratch.
    auto* own_bytes = reinterpret_cast<std::byte*>(own);
    auto* scratch_bytes = reinterpret_cast<std::byte*>(first);
    EXPECT_TRUE(own_bytes + 1000 * sizeof(float) <= scratch_bytes ||
                scratch_bytes + arena.scratch_bytes() <= own_bytes);
    // Outside a stage's bracket a scratch claim is an ordinary one (a stage built alone).
    const std::size_t before = arena.used_bytes(), scratch_before = arena.scratch_bytes();
    arena.scratch_array<float>(10, "alone");
    EXPECT_EQ(arena.scratch_bytes(), scratch_before);
    EXPECT_GT(arena.used_bytes(), before);
    arena.fill_scratch(0xA5);
    EXPECT_EQ(reinterpret_cast<std::uint8_t*>(second)[999], 0xA5);
    int scratch_names = 0;
    for (int i = 0; i < arena.claim_names(); ++i) scratch_names += arena.claims()[i].scratch;
    EXPECT_EQ(scratch_names, 2) << "the two stages' scratch claims, by name";
    arena.trim();
    EXPECT_EQ(arena.capacity_bytes() % 4096, 0u);
    EXPECT_GE(arena.capacity_bytes(), arena.used_bytes());
}

TEST(Arena, TheBudgetHoldsTheOwnClaimsAndTheScratchTogether) {
    roomsense::algo::Arena arena(std::size_t{1} << 20, "memory.arena_mb");
    arena.array<std::uint8_t>(600 << 10, "own");
    arena.begin_scratch();
    try {
        arena.scratch_array<std::uint8_t>(600 << 10, "scratch");
        FAIL() << "1.2 MiB taken from a 1 MiB budget";
    } catch (const roomsense::algo::ArenaExhausted& e) {
        EXPECT_NE(std::string(e.what()).find("memory.arena_mb"), std::string::npos) << e.what();
        EXPECT_NE(std::string(e.what()).find("scratch"), std::string::npos) << e.what();
    }
    arena.scratch_array<std::uint8_t>(300 << 10, "scratch");
    arena.end_scratch();
    EXPECT_THROW(arena.array<std::uint8_t>(200 << 10, "own again"), roomsense::algo::ArenaExhausted);
}
