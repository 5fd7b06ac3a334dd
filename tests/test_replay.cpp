// Replay of both capture formats, on real captures and on damaged copies.
#include "hal/replay_source.hpp"
#include "tests/support/synthetic_capture.hpp"
#include "tests/support/test_support.hpp"

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <functional>

using roomsense::hal::CaptureError;
using roomsense::hal::NextResult;
using roomsense::hal::ReplayOptions;
using roomsense::hal::ReplaySource;
using roomsense::hal::StereoFrame;
using roomsense::testing::data_dir;
using roomsense::testing::ScratchDir;
namespace fs = std::filesystem;

namespace {

std::vector<StereoFrame> replay_all(ReplaySource& source) {
    std::vector<StereoFrame> frames;
    StereoFrame f;
    while (source.next(f) == NextResult::Frame) {
        StereoFrame copy = f;
        copy.left = f.left.clone();
        frames.push_back(copy);
    }
    return frames;
}

ReplayOptions options(const std::string& path) {
    ReplayOptions o;
    o.capture_path = path;
    return o;
}

// A small ASL capture: the first `n` EuRoC frames, with cam1's data.csv rewritten by `edit`.
std::string make_asl_copy(const ScratchDir& dir, int n, const std::function<void(std::vector<std::string>&)>& edit) {
    const fs::path src = data_dir() / "euroc_v1_01_easy";
    const fs::path dst = dir.path() / "asl";
    for (const char* cam : {"cam0", "cam1"}) {
        fs::create_directories(dst / cam / "data");
        fs::copy_file(src / cam / "sensor.yaml", dst / cam / "sensor.yaml");
        std::ifstream in(src / cam / "data.csv");
        std::vector<std::string> lines;
        std::string line;
        while (std::getline(in, line)) lines.push_back(line);
        lines.resize(static_cast<std::size_t>(n + 1));  // header + n rows
        for (std::size_t i = 1; i < lines.size(); ++i) {
            const std::string file = lines[i].substr(lines[i].find(',') + 1);
            fs::copy_file(src / cam / "data" / file, dst / cam / "data" / file);
        }
        if (std::string(cam) == "cam1") edit(lines);
        std::ofstream out(dst / cam / "data.csv");
        for (const auto& l : lines) out << l << "\n";
    }
    return dst.string();
}

}  // namespace

TEST(Replay, EuRoCCaptureReplaysEveryFrame) {
    REQUIRE_SHARED_DATA();
    ReplaySource source(options((data_dir() / "euroc_v1_01_easy").string()));
    EXPECT_EQ(source.frame_size(), cv::Size(752, 480));
    EXPECT_EQ(source.left_type(), CV_8UC1);
    EXPECT_EQ(source.calibration().format, "asl-sensor");
    const auto frames = replay_all(source);
    ASSERT_EQ(frames.size(), 40u);
    for (const auto& f : frames) {
        EXPECT_TRUE(f.valid) << f.reason;
        EXPECT_EQ(f.skew_ns, 0);
    }
    EXPECT_EQ(frames[0].t_ns, 1403715273262142976LL);
    EXPECT_EQ(frames[39].sequence, 39u);
    EXPECT_GT(cv::norm(frames[0].left), 0.0);
}

TEST(Replay, AslPairingSkewAndMissingRightImage) {
    REQUIRE_SHARED_DATA();
    ScratchDir dir;
    const std::string path = make_asl_copy(dir, 4, [](std::vector<std::string>& lines) {
        // Row 2: cam1 stamped 1 ms late (within max skew). Row 3: cam1 row gone.
        const auto comma = lines[2].find(',');
        const long long t = std::stoll(lines[2].substr(0, comma)) + 1'000'000;
        lines[2] = std::to_string(t) + lines[2].substr(comma);
        lines.erase(lines.begin() + 3);
    });
    ReplaySource source(options(path));
    const auto frames = replay_all(source);
    ASSERT_EQ(frames.size(), 4u);
    EXPECT_TRUE(frames[0].valid);
    EXPECT_TRUE(frames[1].valid) << frames[1].reason;
    EXPECT_EQ(frames[1].skew_ns, 1'000'000);
    EXPECT_FALSE(frames[2].valid);
    EXPECT_NE(std::string(frames[2].reason).find("no cam1 image within 2.000 ms"), std::string::npos)
        << frames[2].reason;
    EXPECT_TRUE(frames[3].valid);
}

TEST(Replay, AslMissingOrTruncatedImageIsAnInvalidFrame) {
    REQUIRE_SHARED_DATA();
    ScratchDir dir;
    const std::string path = make_asl_copy(dir, 3, [](std::vector<std::string>&) {});
    // Remove frame 1's left image; truncate frame 2's right image.
    const fs::path cam0 = fs::path(path) / "cam0" / "data", cam1 = fs::path(path) / "cam1" / "data";
    std::vector<fs::path> left, right;
    for (auto& e : fs::directory_iterator(cam0)) left.push_back(e.path());
    for (auto& e : fs::directory_iterator(cam1)) right.push_back(e.path());
    std::sort(left.begin(), left.end());
    std::sort(right.begin(), right.end());
    fs::remove(left[1]);
    fs::resize_file(right[2], fs::file_size(right[2]) / 3);
    ReplaySource source(options(path));
    const auto frames = replay_all(source);
    ASSERT_EQ(frames.size(), 3u);
    EXPECT_TRUE(frames[0].valid);
    EXPECT_FALSE(frames[1].valid);
    EXPECT_NE(std::string(frames[1].reason).find("left image"), std::string::npos) << frames[1].reason;
    EXPECT_NE(std::string(frames[1].reason).find("cannot open"), std::string::npos) << frames[1].reason;
    EXPECT_FALSE(frames[2].valid);
    EXPECT_NE(std::string(frames[2].reason).find("right image"), std::string::npos) << frames[2].reason;
    EXPECT_NE(std::string(frames[2].reason).find("truncated"), std::string::npos) << frames[2].reason;
}

TEST(Replay, AslCorruptIndexIsAStartupError) {
    REQUIRE_SHARED_DATA();
    ScratchDir dir;
    const std::string path = make_asl_copy(dir, 2, [](std::vector<std::string>& lines) { lines[1] = "garbage line"; });
    try {
        ReplaySource source(options(path));
        ADD_FAILURE() << "corrupt data.csv accepted";
    } catch (const CaptureError& e) {
        EXPECT_NE(std::string(e.what()).find("cam1/data.csv:2: expected '<timestamp ns>,<filename>'"),
                  std::string::npos)
            << e.what();
    }
}

TEST(Replay, DevFrameDirectory) {
    REQUIRE_SHARED_DATA();
    ReplaySource source(options((data_dir() / "dev" / "d000").string()));
    EXPECT_EQ(source.frame_size(), cv::Size(640, 480));
    EXPECT_EQ(source.left_type(), CV_8UC3);
    const auto frames = replay_all(source);
    ASSERT_EQ(frames.size(), 1u);
    EXPECT_TRUE(frames[0].valid) << frames[0].reason;
}

TEST(Replay, FrameSequenceWithDamage) {
    ScratchDir dir;
    roomsense::testing::SyntheticRig rig;
    rig.size = {160, 120};
    rig.fx = rig.fy = 110;
    std::string error;
    ASSERT_TRUE(roomsense::testing::write_capture(dir.str(), rig, 6, error)) << error;
    fs::remove_all(dir.path() / "000002");                                              // a missing frame
    fs::resize_file(dir.path() / "000003" / "left.png", 200);                            // truncated
    cv::imwrite((dir.path() / "000004" / "right.png").string(), cv::Mat(60, 80, CV_8UC3));  // wrong size
    ReplayOptions o = options(dir.str());
    o.frame_period_ns = 100'000'000;
    ReplaySource source(o);
    const auto frames = replay_all(source);
    ASSERT_EQ(frames.size(), 6u);
    EXPECT_TRUE(frames[0].valid);
    EXPECT_TRUE(frames[1].valid);
    EXPECT_EQ(frames[1].t_ns, 100'000'000);
    EXPECT_FALSE(frames[2].valid);
    EXPECT_NE(std::string(frames[2].reason).find("frame directory 000002 is missing"), std::string::npos);
    EXPECT_FALSE(frames[3].valid);
    EXPECT_NE(std::string(frames[3].reason).find("truncated"), std::string::npos) << frames[3].reason;
    EXPECT_FALSE(frames[4].valid);
    EXPECT_NE(std::string(frames[4].reason).find("image is 80x60 8-bit BGR, expected 160x120 8-bit BGR"),
              std::string::npos)
        << frames[4].reason;
    EXPECT_TRUE(frames[5].valid);
}

TEST(Replay, StartupErrorsNameTheProblem) {
    ScratchDir dir;
    auto message = [](const ReplayOptions& o) -> std::string {
        try {
            ReplaySource s(o);
        } catch (const std::exception& e) {
            return e.what();
        }
        return "";
    };
    EXPECT_NE(message(options((dir.path() / "nope").string())).find("no such capture directory"), std::string::npos);
    EXPECT_NE(message(options(dir.str())).find("not a capture"), std::string::npos);
    // Frames 160x120 against a calibration for 640x480.
    roomsense::testing::SyntheticRig rig;
    rig.size = {160, 120};
    rig.fx = rig.fy = 110;
    std::string error;
    ASSERT_TRUE(roomsense::testing::write_capture((dir.path() / "cap").string(), rig, 1, error));
    roomsense::testing::SyntheticRig big;
    ASSERT_TRUE(roomsense::testing::write_calibration((dir.path() / "cap" / "000000" / "calib.yaml").string(), big));
    EXPECT_NE(message(options((dir.path() / "cap").string())).find("image size 640x480 does not match the frames, 160x120"),
              std::string::npos);
    fs::remove(dir.path() / "cap" / "000000" / "calib.yaml");
    EXPECT_NE(message(options((dir.path() / "cap").string())).find("no calibration"), std::string::npos);
}
