// Replay of both capture formats, on real captures and on damaged copies.
#include "hal/clock.hpp"
#include "hal/source/replay/replay_source.hpp"
#include "tests/support/synthetic_capture.hpp"
#include "tests/support/test_support.hpp"

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <functional>
#include <thread>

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

// A frame sequence's timestamps.csv: the header, then the rows as given.
void write_timestamps(const fs::path& dir, const std::vector<std::string>& rows) {
    std::ofstream out(dir / "timestamps.csv");
    out << "#timestamp [ns],frame\n";
    for (const auto& r : rows) out << r << "\n";
}

std::string startup_error(const ReplayOptions& o) {
    try {
        ReplaySource s(o);
    } catch (const std::exception& e) {
        return e.what();
    }
    return "";
}

roomsense::testing::SyntheticRig small_rig() {
    roomsense::testing::SyntheticRig rig;
    rig.size = {160, 120};
    rig.fx = rig.fy = 110;
    return rig;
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

TEST(Replay, ALoopedReplayGoesOnInTimeAndNumbering) {
    REQUIRE_SHARED_DATA();
    ReplayOptions o = options((data_dir() / "euroc_v1_01_easy").string());
    o.loop = true;
    ReplaySource source(o);
    StereoFrame frame;
    std::vector<std::int64_t> t;
    std::vector<std::uint64_t> sequence;
    cv::Mat first;
    for (int k = 0; k < 85; ++k) {
        ASSERT_EQ(source.next(frame), NextResult::Frame);
        ASSERT_TRUE(frame.valid) << frame.reason;
        if (k == 0) first = frame.left.clone();
        if (k == 40 || k == 80) {
            EXPECT_EQ(cv::norm(frame.left, first, cv::NORM_INF), 0.0) << "the first frame again";
        }
        t.push_back(frame.t_ns);
        sequence.push_back(frame.sequence);
    }
    for (int k = 1; k < 85; ++k) {
        EXPECT_EQ(sequence[k], sequence[k - 1] + 1) << k;
        EXPECT_GT(t[k], t[k - 1]) << k;
    }
    // The step over the end is the capture's mean frame period (EuRoC: 50 ms).
    EXPECT_NEAR(static_cast<double>(t[40] - t[39]), 50e6, 1e6);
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
    fs::remove_all(dir.path() / "000002");                                                  // a missing frame
    fs::resize_file(dir.path() / "000003" / "left.png", 200);                               // truncated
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
    EXPECT_NE(
        message(options((dir.path() / "cap").string())).find("image size 640x480 does not match the frames, 160x120"),
        std::string::npos);
    fs::remove(dir.path() / "cap" / "000000" / "calib.yaml");
    EXPECT_NE(message(options((dir.path() / "cap").string())).find("no calibration"), std::string::npos);
}

TEST(Replay, AslPairsBeyondMaxSkewAreNamedAtStartup) {
    REQUIRE_SHARED_DATA();
    ScratchDir dir;
    // Every cam1 image stamped 5 ms after its cam0 image: pairs exist, but none within 1 ms.
    const std::string path = make_asl_copy(dir, 4, [](std::vector<std::string>& lines) {
        for (std::size_t i = 1; i < lines.size(); ++i) {
            const auto comma = lines[i].find(',');
            lines[i] = std::to_string(std::stoll(lines[i].substr(0, comma)) + 5'000'000) + lines[i].substr(comma);
        }
    });
    ReplayOptions o = options(path);
    o.max_skew_ns = 1'000'000;
    const std::string message = startup_error(o);
    EXPECT_NE(message.find("4 pairs found with cam1 5.000 ms from cam0, beyond replay.max_skew_ms (1 ms): raise it "
                           "(--set replay.max_skew_ms=6) or check the capture's timestamps"),
              std::string::npos)
        << message;
    EXPECT_EQ(message.find('\n'), std::string::npos) << message;
    // The value it suggests replays the capture.
    o.max_skew_ns = 6'000'000;
    ReplaySource source(o);
    const auto frames = replay_all(source);
    ASSERT_EQ(frames.size(), 4u);
    for (const auto& f : frames) {
        EXPECT_TRUE(f.valid) << f.reason;
        EXPECT_EQ(f.skew_ns, 5'000'000);
    }
}

TEST(Replay, AslFrameBeyondMaxSkewSaysHowFarItsNearestImageIs) {
    REQUIRE_SHARED_DATA();
    ScratchDir dir;
    // cam1 row 2 stamped 5 ms late: frame 1 has no cam1 image within 1 ms, the others pair.
    const std::string path = make_asl_copy(dir, 3, [](std::vector<std::string>& lines) {
        const auto comma = lines[2].find(',');
        lines[2] = std::to_string(std::stoll(lines[2].substr(0, comma)) + 5'000'000) + lines[2].substr(comma);
    });
    ReplayOptions o = options(path);
    o.max_skew_ns = 1'000'000;
    ReplaySource source(o);
    const auto frames = replay_all(source);
    ASSERT_EQ(frames.size(), 3u);
    EXPECT_TRUE(frames[0].valid);
    EXPECT_FALSE(frames[1].valid);
    EXPECT_NE(std::string(frames[1].reason).find("no cam1 image within 1.000 ms of cam0 t_ns"), std::string::npos)
        << frames[1].reason;
    EXPECT_NE(std::string(frames[1].reason).find("the nearest is 5.000 ms away"), std::string::npos)
        << frames[1].reason;
    EXPECT_TRUE(frames[2].valid);
}

TEST(Replay, FrameSequenceTakesItsTimestampsFromTimestampsCsv) {
    ScratchDir dir;
    std::string error;
    ASSERT_TRUE(roomsense::testing::write_capture(dir.str(), small_rig(), 4, error)) << error;
    write_timestamps(dir.path(), {"5000000000,000000", "5100000000,000001", "5250000000,000002", "5300000000,000003"});
    {
        ReplaySource source(options(dir.str()));  // replay.frame_period_ms (50 ms) does not apply
        EXPECT_NE(std::string(source.description()).find("timestamps.csv"), std::string::npos) << source.description();
        const auto frames = replay_all(source);
        ASSERT_EQ(frames.size(), 4u);
        const std::int64_t expected[] = {5'000'000'000, 5'100'000'000, 5'250'000'000, 5'300'000'000};
        for (std::size_t i = 0; i < 4; ++i) {
            EXPECT_TRUE(frames[i].valid) << frames[i].reason;
            EXPECT_EQ(frames[i].t_ns, expected[i]) << "frame " << i;
            EXPECT_EQ(frames[i].sequence, i);
        }
    }
    // A frame the recorder lost has neither a directory nor a row: a gap in the sequence, not an invalid frame.
    fs::remove_all(dir.path() / "000001");
    write_timestamps(dir.path(), {"5000000000,000000", "5250000000,000002", "5300000000,000003"});
    {
        ReplaySource source(options(dir.str()));
        const auto frames = replay_all(source);
        ASSERT_EQ(frames.size(), 3u);
        EXPECT_EQ(frames[1].sequence, 2u);
        EXPECT_EQ(frames[1].t_ns, 5'250'000'000);
        for (const auto& f : frames) EXPECT_TRUE(f.valid) << f.reason;
    }
    // Without the file, frame k is stamped k periods.
    fs::remove(dir.path() / "timestamps.csv");
    ReplaySource source(options(dir.str()));
    const auto frames = replay_all(source);
    ASSERT_EQ(frames.size(), 4u);
    EXPECT_EQ(frames[3].t_ns, 150'000'000);
}

TEST(Replay, OdometryIsInterpolatedAtEachFramesTime) {
    ScratchDir dir;
    std::string error;
    ASSERT_TRUE(roomsense::testing::write_capture(dir.str(), small_rig(), 4, error)) << error;
    write_timestamps(dir.path(), {"1000,000000", "2000,000001", "3000,000002", "9000,000003"});
    fs::create_directories(dir.path() / "odometry");
    {
        std::ofstream odo(dir.path() / "odometry" / "data.csv");
        // Samples between the frames; the yaw crosses +-pi from 3.1 to 3.2 (-3.0832), the short way round.
        odo << "#timestamp [ns],x [m],y [m],yaw [rad]\n500,0,0,3.0\n1500,1,0,3.0\n2000,1,2,3.1\n4000,3,2,-3.0832\n";
    }
    ReplaySource source(options(dir.str()));
    EXPECT_NE(std::string(source.description()).find("odometry from"), std::string::npos) << source.description();
    const auto frames = replay_all(source);
    ASSERT_EQ(frames.size(), 4u);
    EXPECT_TRUE(frames[0].odometry.valid);
    EXPECT_NEAR(frames[0].odometry.x_m, 0.5, 1e-9);
    EXPECT_NEAR(frames[1].odometry.y_m, 2, 1e-9);  // a sample at the frame's own time
    EXPECT_NEAR(frames[2].odometry.x_m, 2, 1e-9);
    EXPECT_NEAR(frames[2].odometry.yaw_rad, 3.15, 1e-3);  // halfway, not the long way round
    EXPECT_FALSE(frames[3].odometry.valid);  // after the last sample: none
    // Without the file, no frame has odometry.
    fs::remove_all(dir.path() / "odometry");
    ReplaySource plain(options(dir.str()));
    for (const auto& f : replay_all(plain)) EXPECT_FALSE(f.odometry.valid);
}

TEST(Replay, TimestampsCsvMustCoverTheSequence) {
    ScratchDir dir;
    std::string error;
    ASSERT_TRUE(roomsense::testing::write_capture(dir.str(), small_rig(), 3, error)) << error;
    const std::string csv = (dir.path() / "timestamps.csv").string();
    write_timestamps(dir.path(), {"0,000000", "200000000,000002"});
    EXPECT_NE(startup_error(options(dir.str())).find(csv + ": no row for frame directory 000001"), std::string::npos)
        << startup_error(options(dir.str()));
    write_timestamps(dir.path(), {"0,000000", "garbage", "200000000,000002"});
    EXPECT_NE(startup_error(options(dir.str())).find(csv + ":3: expected '<timestamp ns>,<frame directory>'"),
              std::string::npos)
        << startup_error(options(dir.str()));
    write_timestamps(dir.path(), {"0,000000", "100000000,frame1", "200000000,000002"});
    EXPECT_NE(startup_error(options(dir.str())).find(csv + ":3: expected a 6-digit frame directory"), std::string::npos)
        << startup_error(options(dir.str()));
    write_timestamps(dir.path(), {"0,000000", "100000000,000001", "100000000,000002"});
    EXPECT_NE(startup_error(options(dir.str())).find(csv + ":4: timestamp 100000000 of 000002 is not after"),
              std::string::npos)
        << startup_error(options(dir.str()));
    write_timestamps(dir.path(), {"0,000000", "200000000,000002", "100000000,000001"});
    EXPECT_NE(startup_error(options(dir.str())).find(csv + ":4: 000001 comes after 000002"), std::string::npos)
        << startup_error(options(dir.str()));
    // A row whose directory is gone is an invalid frame, at its own time.
    write_timestamps(dir.path(), {"0,000000", "100000000,000001", "200000000,000002", "300000000,000003"});
    ReplaySource source(options(dir.str()));
    const auto frames = replay_all(source);
    ASSERT_EQ(frames.size(), 4u);
    EXPECT_FALSE(frames[3].valid);
    EXPECT_EQ(frames[3].t_ns, 300'000'000);
    EXPECT_NE(std::string(frames[3].reason).find("frame directory 000003 is missing"), std::string::npos)
        << frames[3].reason;
}

namespace {

struct Delivery {
    std::uint64_t sequence;
    std::int64_t asked_ns, got_ns;  // monotonic, relative to the first call
};

// Replays `source` with a loop that takes `work` per frame; what came when.
std::vector<Delivery> paced_run(ReplaySource& source, std::chrono::milliseconds work) {
    std::vector<Delivery> out;
    StereoFrame f;
    const std::int64_t origin = roomsense::hal::monotonic_ns();
    for (;;) {
        const std::int64_t asked = roomsense::hal::monotonic_ns() - origin;
        if (source.next(f) != NextResult::Frame) break;
        EXPECT_TRUE(f.valid) << f.reason;
        out.push_back({f.sequence, asked, roomsense::hal::monotonic_ns() - origin});
        std::this_thread::sleep_for(work);
    }
    return out;
}

}  // namespace

TEST(Replay, RealtimeReplayThatFallsBehindTakesTheNewestFrame) {
    // 11 frames 40 ms apart (0.4 s), a loop that takes 90 ms a frame: as a camera would, the source
    // hands over the newest frame that has arrived and the ones in between are lost (sequence gaps).
    ScratchDir dir;
    std::string error;
    ASSERT_TRUE(roomsense::testing::write_capture(dir.str(), small_rig(), 11, error)) << error;
    ReplayOptions o = options(dir.str());
    o.frame_period_ns = 40'000'000;
    o.realtime = true;
    ReplaySource source(o);
    const std::int64_t start = roomsense::hal::monotonic_ns();
    const auto got = paced_run(source, std::chrono::milliseconds(90));
    const double elapsed_s = static_cast<double>(roomsense::hal::monotonic_ns() - start) / 1e9;
    ASSERT_FALSE(got.empty());
    EXPECT_EQ(got.front().sequence, 0u);
    EXPECT_EQ(got.back().sequence, 10u) << "the last frame is always delivered";
    EXPECT_LE(got.size(), 7u) << "a loop at 90 ms a frame over 40 ms frames keeps about every second one";
    const std::int64_t period = o.frame_period_ns, slack = 5'000'000;
    for (std::size_t i = 0; i < got.size(); ++i) {
        const std::int64_t s = static_cast<std::int64_t>(got[i].sequence);
        if (i > 0) {
            EXPECT_GT(got[i].sequence, got[i - 1].sequence);
        }
        EXPECT_GE(got[i].got_ns + slack, s * period) << "frame " << s << " delivered before its time";
        if (s < 10) {
            EXPECT_GT((s + 1) * period + slack, got[i].asked_ns)
                << "frame " << s << " delivered though frame " << s + 1 << " had arrived";
        }
    }
    // 0.4 s of capture plus the last frame's work; falling behind would take 11 x 90 ms.
    EXPECT_LT(elapsed_s, 0.8);
    std::printf("[ measured ] realtime replay of 0.40 s at 90 ms a frame: %.3f s, %zu of 11 frames delivered\n",
                elapsed_s, got.size());
}

TEST(Replay, RealtimeReplayThatKeepsUpDeliversEveryFrameOnTime) {
    ScratchDir dir;
    std::string error;
    ASSERT_TRUE(roomsense::testing::write_capture(dir.str(), small_rig(), 6, error)) << error;
    ReplayOptions o = options(dir.str());
    o.frame_period_ns = 40'000'000;
    o.realtime = true;
    ReplaySource source(o);
    const auto got = paced_run(source, std::chrono::milliseconds(5));
    ASSERT_EQ(got.size(), 6u);
    for (std::size_t i = 0; i < got.size(); ++i) {
        EXPECT_EQ(got[i].sequence, i);
        EXPECT_GE(got[i].got_ns + 5'000'000, static_cast<std::int64_t>(i) * o.frame_period_ns);
    }
    EXPECT_GE(got.back().got_ns, 5 * o.frame_period_ns - 5'000'000);
}
