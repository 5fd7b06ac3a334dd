// Mutated inputs (bit flips, truncations, inserted garbage) into every parser of outside bytes:
// each answer is a clean result or the parser's own one-line error, never a crash or a stray exception.
// (A smoke test with a fixed seed; the sanitizer build runs it too.)
#include "app/config.hpp"
#include "hal/calibration/calibration.hpp"
#include "hal/io/png_reader.hpp"
#include "hal/source/replay/replay_source.hpp"
#include "tests/support/test_support.hpp"

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include <fstream>
#include <random>
#include <sstream>

using roomsense::testing::data_dir;
using roomsense::testing::ScratchDir;

namespace {

std::string read_bytes(const std::filesystem::path& p) {
    std::ifstream in(p, std::ios::binary);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
}

void write_bytes(const std::filesystem::path& p, const std::string& bytes) {
    std::ofstream(p, std::ios::binary | std::ios::trunc) << bytes;
}

// One random damage: flip bits, cut the tail, splice garbage, or duplicate a slice.
std::string mutate(const std::string& in, std::mt19937& rng) {
    std::string s = in;
    if (s.empty()) return "x";
    std::uniform_int_distribution<std::size_t> pos(0, s.size() - 1);
    switch (rng() % 4) {
        case 0:
            for (int i = 0; i < 1 + static_cast<int>(rng() % 8); ++i)
                s[pos(rng)] = static_cast<char>(s[pos(rng)] ^ (1 << (rng() % 8)));
            break;
        case 1: s.resize(pos(rng)); break;
        case 2: {
            std::string junk(1 + rng() % 32, '\0');
            for (auto& c : junk) c = static_cast<char>(rng() % 256);
            s.insert(pos(rng), junk);
            break;
        }
        default: {
            const std::size_t a = pos(rng), n = std::min<std::size_t>(s.size() - a, 1 + rng() % 64);
            s.insert(pos(rng), s.substr(a, n));
            break;
        }
    }
    return s;
}

}  // namespace

TEST(Robustness, CalibrationParsersAnswerEveryMutation) {
    REQUIRE_SHARED_DATA();
    ScratchDir dir;
    std::mt19937 rng(1234);
    const std::vector<std::vector<std::filesystem::path>> sets{
        {data_dir() / "dev/d000/calib.yaml"},
        {data_dir() / "calib/orbslam2/EuRoC.yaml"},
        {data_dir() / "calib/ros_camera_info_640x480/left.yaml",
         data_dir() / "calib/ros_camera_info_640x480/right.yaml"},
        {data_dir() / "euroc_v1_01_easy/cam0/sensor.yaml", data_dir() / "euroc_v1_01_easy/cam1/sensor.yaml"},
        {data_dir() / "calib/opencv_stereo_yml_thaytan/intrinsics.yml",
         data_dir() / "calib/opencv_stereo_yml_thaytan/extrinsics-without-zero-disparity.yml"}};
    int accepted = 0, rejected = 0;
    for (const auto& files : sets) {
        std::vector<std::string> originals;
        for (const auto& f : files) originals.push_back(read_bytes(f));
        for (int trial = 0; trial < 60; ++trial) {
            std::vector<std::string> paths;
            for (std::size_t i = 0; i < files.size(); ++i) {
                std::string name = std::to_string(i);
                name += files[i].extension().string();
                const auto p = dir.path() / name;
                write_bytes(
                    p, i == static_cast<std::size_t>(trial) % files.size() ? mutate(originals[i], rng) : originals[i]);
                paths.push_back(p.string());
            }
            try {
                roomsense::hal::CalibrationOptions opt;
                opt.translation_scale_to_m = files[0].string().find("thaytan") != std::string::npos ? 0.001 : 1.0;
                roomsense::hal::read_calibration(paths, opt);
                ++accepted;
            } catch (const roomsense::hal::CalibrationError& e) {
                ++rejected;
                EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos) << e.what();
            } catch (const std::exception& e) {
                ADD_FAILURE() << "stray exception from " << files[0] << ": " << e.what();
            }
        }
    }
    EXPECT_GT(rejected, 0);
    std::printf("[ measured ] mutated calibrations: %d accepted, %d rejected with a message\n", accepted, rejected);
}

TEST(Robustness, ConfigParserAnswersEveryMutation) {
    ScratchDir dir;
    std::mt19937 rng(99);
    const std::string original = read_bytes(roomsense::testing::source_dir() / "config" / "default.yaml");
    int rejected = 0;
    for (int trial = 0; trial < 300; ++trial) {
        const auto p = dir.path() / "c.yaml";
        write_bytes(p, mutate(original, rng));
        try {
            roomsense::app::ConfigStore store;
            store.load_file(p.string());
            store.typed();
        } catch (const roomsense::app::ConfigError& e) {
            ++rejected;
            EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos) << e.what();
        } catch (const std::exception& e) {
            ADD_FAILURE() << "stray exception: " << e.what();
        }
    }
    EXPECT_GT(rejected, 0);
}

TEST(Robustness, PngReaderAnswersEveryMutation) {
    ScratchDir dir;
    std::mt19937 rng(7);
    cv::Mat image(60, 80, CV_8UC3);
    cv::randu(image, 0, 255);
    const auto good = dir.path() / "good.png";
    ASSERT_TRUE(cv::imwrite(good.string(), image));
    const std::string original = read_bytes(good);
    roomsense::hal::PngReader reader(80, 60);
    cv::Mat dst(60, 80, CV_8UC3);
    int failed = 0;
    for (int trial = 0; trial < 400; ++trial) {
        const auto p = dir.path() / "m.png";
        write_bytes(p, mutate(original, rng));
        char error[256] = {};
        if (!reader.read(p.string().c_str(), dst, error, sizeof error)) {
            ++failed;
            EXPECT_NE(error[0], '\0');
        }
    }
    EXPECT_GT(failed, 0);
    char error[256] = {};
    EXPECT_TRUE(reader.read(good.string().c_str(), dst, error, sizeof error)) << error;
}

TEST(Robustness, CaptureIndexAnswersEveryMutation) {
    REQUIRE_SHARED_DATA();
    ScratchDir dir;
    std::mt19937 rng(5);
    const auto src = data_dir() / "euroc_v1_01_easy";
    const std::string csv0 = read_bytes(src / "cam0/data.csv");
    for (int trial = 0; trial < 40; ++trial) {
        std::string name = std::to_string(trial);
        name.insert(0, 1, 'c');  // (not "c" + ...: GCC 12 warns falsely, -Wrestrict)
        const auto cap = dir.path() / name;
        for (const char* cam : {"cam0", "cam1"}) {
            std::filesystem::create_directories(cap / cam);
            std::filesystem::create_directory_symlink(src / cam / "data", cap / cam / "data");
            std::filesystem::copy_file(src / cam / "sensor.yaml", cap / cam / "sensor.yaml");
        }
        write_bytes(cap / "cam0/data.csv", mutate(csv0, rng));
        std::filesystem::copy_file(src / "cam1/data.csv", cap / "cam1/data.csv");
        roomsense::hal::ReplayOptions opt;
        opt.capture_path = cap.string();
        try {
            roomsense::hal::ReplaySource source(opt);
            roomsense::hal::StereoFrame frame;
            int n = 0;
            while (source.next(frame) == roomsense::hal::NextResult::Frame && n < 3) ++n;
        } catch (const roomsense::hal::CaptureError&) {
        } catch (const roomsense::hal::CalibrationError&) {
        } catch (const std::exception& e) {
            ADD_FAILURE() << "stray exception: " << e.what();
        }
    }
}
