// The simulated camera: its ground truth must agree with its own geometry and images.
#include "hal/source/replay/replay_source.hpp"
#include "hal/source/sim/capture_writer.hpp"
#include "hal/source/sim/sim_camera.hpp"
#include "hal/source/sim/sim_source.hpp"
#include "tests/support/test_support.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <vector>

using nlohmann::json;
using roomsense::hal::sim::ExistingOutput;
using roomsense::hal::sim::SimCamera;
using roomsense::hal::sim::SimOptions;
using roomsense::testing::ScratchDir;
namespace fs = std::filesystem;

namespace {

struct Frame {
    json scene;
    cv::Mat left, right, depth, depth_right, labels, instances;
};

Frame simulate(const ScratchDir& dir, std::uint32_t seed, const std::string& kind = "auto", int width = 320) {
    SimOptions o;
    o.scene.seed = seed;
    o.scene.kind = kind;
    o.width = width;
    o.height = width * 3 / 4;
    const SimCamera camera(o);
    std::string name = std::to_string(seed);
    name.insert(0, 1, 's');  // (not "s" + ...: GCC 12 warns falsely about that, -Wrestrict)
    name += '-';
    name += kind;  // one capture per directory: write_sim_capture refuses a non-empty one
    const std::string out = (dir.path() / name).string();
    roomsense::hal::sim::write_sim_capture(camera, 1, out);
    Frame f;
    std::ifstream in(fs::path(out) / "scene.json");
    f.scene = json::parse(in);
    auto read = [&](const char* file) { return cv::imread((fs::path(out) / file).string(), cv::IMREAD_UNCHANGED); };
    f.left = read("left.png");
    f.right = read("right.png");
    f.depth = read("depth.png");
    f.depth_right = read("depth_right.png");
    f.labels = read("labels.png");
    f.instances = read("instances.png");
    return f;
}

cv::Vec3d back_project(const json& s, int x, int y, double z_m) {
    return {(x - s["cx"].get<double>()) / s["fx"].get<double>() * z_m,
            (y - s["cy"].get<double>()) / s["fy"].get<double>() * z_m, z_m};
}

double plane_residual(const json& plane, const cv::Vec3d& X) {
    const auto& n = plane["n"];
    return n[0].get<double>() * X[0] + n[1].get<double>() * X[1] + n[2].get<double>() * X[2] + plane["d"].get<double>();
}

double median(std::vector<double> v) {
    if (v.empty()) return 1e9;
    std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
    return v[v.size() / 2];
}

const std::uint32_t kSeeds[] = {1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12};

}  // namespace

TEST(Sim, DepthBackProjectsOntoTheScenePlanes) {
    ScratchDir dir;
    double worst = 0;
    int surfaces_checked = 0;
    for (std::uint32_t seed : kSeeds) {
        const Frame f = simulate(dir, seed);
        const json& s = f.scene;
        std::vector<std::pair<int, const json*>> surfaces;  // instance -> plane
        for (const auto& w : s["walls"]) surfaces.emplace_back(w["inst"].get<int>(), &w);
        surfaces.emplace_back(s["floor"]["inst"].get<int>(), &s["floor"]);
        surfaces.emplace_back(s["ceiling"]["inst"].get<int>(), &s["ceiling"]);
        for (const auto& [inst, plane] : surfaces) {
            std::vector<double> residual_mm;
            for (int y = 0; y < f.depth.rows; ++y)
                for (int x = 0; x < f.depth.cols; ++x) {
                    if (f.instances.at<std::uint16_t>(y, x) != inst) continue;
                    const double z = f.depth.at<std::uint16_t>(y, x) / 1000.0;
                    residual_mm.push_back(std::abs(plane_residual(*plane, back_project(s, x, y, z))) * 1000);
                }
            if (residual_mm.size() < 50) continue;
            const double m = median(residual_mm);
            EXPECT_LT(m, 2.0) << "seed " << seed << " instance " << inst;
            worst = std::max(worst, m);
            ++surfaces_checked;
        }
    }
    std::printf("[ measured ] plane residual of depth: worst per-surface median %.3f mm over %d surfaces\n", worst,
                surfaces_checked);
}

TEST(Sim, PairIsStereoConsistent) {
    ScratchDir dir;
    double sum_true = 0, sum_shift = 0;
    for (std::uint32_t seed : {1u, 4u, 6u, 9u}) {
        const Frame f = simulate(dir, seed);
        const double fx = f.scene["fx"].get<double>(), baseline = f.scene["baseline_m"].get<double>();
        // Warp right -> left with the true disparity, and with it shifted by 3 px as a control; only
        // pixels the right camera sees too (its depth agrees) count.
        double err_true = 0, err_shift = 0;
        int n = 0;
        cv::Mat lg, rg;
        cv::cvtColor(f.left, lg, cv::COLOR_BGR2GRAY);
        cv::cvtColor(f.right, rg, cv::COLOR_BGR2GRAY);
        for (int y = 0; y < lg.rows; ++y)
            for (int x = 0; x < lg.cols; ++x) {
                const double z = f.depth.at<std::uint16_t>(y, x) / 1000.0;
                if (z <= 0) continue;
                const double d = fx * baseline / z;
                const int xr = static_cast<int>(std::lround(x - d));
                if (xr < 3 || xr >= lg.cols - 3) continue;
                const double zr = f.depth_right.at<std::uint16_t>(y, xr) / 1000.0;
                if (std::abs(zr - z) > 0.01 * z + 0.002) continue;  // occluded in the right view
                const double l = lg.at<std::uint8_t>(y, x);
                err_true += std::abs(l - rg.at<std::uint8_t>(y, xr));
                err_shift += std::abs(l - rg.at<std::uint8_t>(y, xr - 3));
                ++n;
            }
        ASSERT_GT(n, lg.total() / 2) << "seed " << seed;
        err_true /= n;
        err_shift /= n;
        // Low-texture dim rooms differ little under a shift (the hard case for stereo): per room the true
        // disparity must still win clearly, and by far over the rooms together.
        EXPECT_LT(err_true, 0.8 * err_shift) << "seed " << seed << ": true " << err_true << " shifted " << err_shift;
        sum_true += err_true;
        sum_shift += err_shift;
        std::printf(
            "[ measured ] seed %u: mean |left - warped right| %.2f DN with the true disparity, %.2f DN shifted 3 px\n",
            seed, err_true, err_shift);
    }
    EXPECT_LT(sum_true, 0.5 * sum_shift);
}

TEST(Sim, DoorCornersProjectInsideTheirBox) {
    ScratchDir dir;
    int checked = 0;
    for (std::uint32_t seed : kSeeds) {
        const Frame f = simulate(dir, seed);
        const double W = f.scene["width"].get<double>(), H = f.scene["height"].get<double>();
        for (const char* key : {"doors", "open_boundaries", "windows"})
            for (const auto& d : f.scene[key]) {
                if (d["bbox"].is_null()) continue;
                const auto& b = d["bbox"];
                EXPECT_GE(b[0].get<double>(), 0.0);
                EXPECT_LE(b[2].get<double>(), W - 1);
                for (const auto& c : d["corners_px"]) {
                    if (c.is_null()) continue;
                    const double u = c[0].get<double>(), v = c[1].get<double>();
                    if (u < 0 || v < 0 || u > W - 1 || v > H - 1) continue;
                    EXPECT_GE(u, b[0].get<double>() - 1e-6) << d["id"];
                    EXPECT_LE(u, b[2].get<double>() + 1e-6) << d["id"];
                    EXPECT_GE(v, b[1].get<double>() - 1e-6) << d["id"];
                    EXPECT_LE(v, b[3].get<double>() + 1e-6) << d["id"];
                    ++checked;
                }
                // The centre is the mean of the corners; the width is the bottom edge's length.
                const auto& cs = d["corners"];
                cv::Vec3d bl(cs[0][0], cs[0][1], cs[0][2]), br(cs[1][0], cs[1][1], cs[1][2]);
                EXPECT_NEAR(cv::norm(br - bl), d["width_m"].get<double>(), 1e-9);
            }
    }
    EXPECT_GT(checked, 10);
}

TEST(Sim, LabelsAgreeWithGeometry) {
    ScratchDir dir;
    for (std::uint32_t seed : kSeeds) {
        const Frame f = simulate(dir, seed);
        const json& s = f.scene;
        const double height = s["room"]["height_m"].get<double>();
        // Room-frame height of each pixel: floor pixels at 0 (rugs 4 mm), ceiling pixels at H.
        const auto& T = s["camera"]["T_room_cam"];
        int floor_bad = 0, ceiling_bad = 0, floor_n = 0, ceiling_n = 0, through_bad = 0, through_n = 0;
        for (int y = 0; y < f.depth.rows; ++y)
            for (int x = 0; x < f.depth.cols; ++x) {
                const int label = f.labels.at<std::uint8_t>(y, x);
                const double z = f.depth.at<std::uint16_t>(y, x) / 1000.0;
                const cv::Vec3d X = back_project(s, x, y, z);
                const double zr = T[2][0].get<double>() * X[0] + T[2][1].get<double>() * X[1] +
                                  T[2][2].get<double>() * X[2] + T[2][3].get<double>();
                if (label == 2) ++floor_n, floor_bad += std::abs(zr) > 0.012;
                if (label == 3) ++ceiling_n, ceiling_bad += std::abs(zr - height) > 0.012;
                if (label == 4) {
                    // Seen through an opening: behind the plane of some wall it pierces.
                    ++through_n;
                    bool behind = false;
                    for (const auto& w : s["walls"]) behind |= plane_residual(w, X) < 1e-3;
                    through_bad += !behind;
                }
            }
        EXPECT_LE(floor_bad, floor_n / 100 + 2) << "seed " << seed;
        EXPECT_LE(ceiling_bad, ceiling_n / 100 + 2) << "seed " << seed;
        EXPECT_EQ(through_bad, 0) << "seed " << seed << " of " << through_n;
        // Class fractions add up to the image.
        double total = 0;
        for (const auto& [k, v] : s["label_fractions"].items()) total += v.get<double>();
        EXPECT_NEAR(total, 1.0, 1e-9);
    }
}

TEST(Sim, EveryKindAndDeterministic) {
    ScratchDir dir;
    for (const char* kind : {"hall", "corridor", "kitchen", "dining", "bedroom", "bathroom"}) {
        const Frame f = simulate(dir, 21, kind, 160);
        const auto& room = f.scene["room"];
        EXPECT_EQ(room["type"], kind);
        const double w = room["width_m"], d = room["depth_m"], h = room["height_m"];
        EXPECT_GE(h, 2.4);
        EXPECT_LE(h, 3.0);
        if (std::string(kind) == "corridor") {
            EXPECT_TRUE(w >= 1.0 && w <= 1.8 && d >= 4 && d <= 10) << w << "x" << d;
        }
        if (std::string(kind) == "hall") {
            EXPECT_TRUE(w >= 4 && w <= 7 && d <= 9) << w << "x" << d;
        }
        if (std::string(kind) == "dining") {
            EXPECT_GE(f.scene["open_boundaries"].size(), 1u);
        }
        for (const auto& door : f.scene["doors"]) {
            EXPECT_GE(door["width_m"].get<double>(), 0.7 - 1e-9);
            EXPECT_LE(door["width_m"].get<double>(), 1.2 + 1e-9);
            EXPECT_GE(door["height_m"].get<double>(), 2.0 - 1e-9);
        }
    }
    // Same seed, same pixels.
    ScratchDir a, b;
    const Frame fa = simulate(a, 5), fb = simulate(b, 5);
    EXPECT_EQ(cv::norm(fa.left, fb.left, cv::NORM_INF), 0.0);
    const Frame fc = simulate(a, 6);
    EXPECT_GT(cv::norm(fa.left, fc.left, cv::NORM_L1), 0.0);
}

TEST(Sim, CaptureReplaysAndCalibrationIsConsistent) {
    ScratchDir dir;
    SimOptions o;
    o.scene.seed = 3;
    o.width = 160;
    o.height = 120;
    const SimCamera camera(o);
    roomsense::hal::sim::write_sim_capture(camera, 3, dir.str());
    roomsense::hal::ReplayOptions ro;
    ro.capture_path = dir.str();
    roomsense::hal::ReplaySource source(ro);  // reads calib.yaml and checks Q against P1/P2
    EXPECT_EQ(source.frame_size(), cv::Size(160, 120));
    roomsense::hal::StereoFrame frame;
    int n = 0;
    while (source.next(frame) == roomsense::hal::NextResult::Frame) {
        EXPECT_TRUE(frame.valid) << frame.reason;
        ++n;
    }
    EXPECT_EQ(n, 3);
    std::ifstream in(dir.path() / "000002" / "scene.json");
    const json s = json::parse(in);
    EXPECT_EQ(s["sequence"]["frames"], 3);
    EXPECT_EQ(s["sequence"]["frame"], 2);
}

TEST(Sim, SourceFramesEqualTheCaptureFrames) {
    // The source advances its pose one step per frame; the capture writer recomputes it from frame 0.
    SimOptions o;
    o.scene.seed = 8;
    o.width = 96;
    o.height = 72;
    roomsense::hal::sim::SimSource source(o);
    const SimCamera& camera = source.camera();
    roomsense::hal::StereoFrame frame;
    cv::Mat left(72, 96, CV_8UC3), right(72, 96, CV_8UC3);
    for (int k = 0; k < 6; ++k) {
        ASSERT_EQ(source.next(frame), roomsense::hal::NextResult::Frame);
        camera.render_frame(k, left, right, nullptr);
        EXPECT_EQ(cv::norm(frame.left, left, cv::NORM_INF), 0.0) << "frame " << k;
        EXPECT_EQ(cv::norm(frame.right, right, cv::NORM_INF), 0.0) << "frame " << k;
    }
}

namespace {

SimOptions small_sim() {
    SimOptions o;
    o.scene.seed = 3;
    o.width = 96;
    o.height = 72;
    return o;
}

std::string write_error(const SimCamera& camera, int frames, const std::string& out, ExistingOutput existing) {
    try {
        roomsense::hal::sim::write_sim_capture(camera, frames, out, existing);
    } catch (const std::exception& e) {
        return e.what();
    }
    return "";
}

}  // namespace

TEST(Sim, SequenceReplaysAtTheSimulatedFramePeriod) {
    // Rendered at sim.frame_period_ms; replayed at that period, not at replay.frame_period_ms.
    ScratchDir dir;
    SimOptions o = small_sim();
    o.frame_period_ns = 120'000'000;
    const SimCamera camera(o);
    roomsense::hal::sim::write_sim_capture(camera, 3, dir.str());
    EXPECT_TRUE(fs::is_regular_file(dir.path() / "timestamps.csv"));
    roomsense::hal::ReplayOptions ro;
    ro.capture_path = dir.str();
    ro.frame_period_ns = 50'000'000;
    roomsense::hal::ReplaySource source(ro);
    roomsense::hal::StereoFrame frame;
    std::vector<std::int64_t> stamps;
    while (source.next(frame) == roomsense::hal::NextResult::Frame) {
        EXPECT_TRUE(frame.valid) << frame.reason;
        stamps.push_back(frame.t_ns);
    }
    EXPECT_EQ(stamps, (std::vector<std::int64_t>{0, 120'000'000, 240'000'000}));
    // The same stamps as the simulated camera gives its frames.
    roomsense::hal::sim::SimSource live(o);
    for (std::int64_t t : stamps) {
        ASSERT_EQ(live.next(frame), roomsense::hal::NextResult::Frame);
        EXPECT_EQ(frame.t_ns, t);
    }
}

TEST(Sim, CaptureRefusesANonEmptyDirectory) {
    ScratchDir dir;
    const SimCamera camera(small_sim());
    const std::string out = (dir.path() / "room").string();
    roomsense::hal::sim::write_sim_capture(camera, 1, out);
    // A sequence over a single frame would leave left.png beside 000000/: refused, nothing written.
    const std::string message = write_error(camera, 3, out, ExistingOutput::Refuse);
    EXPECT_NE(message.find(out), std::string::npos) << message;
    EXPECT_NE(message.find("is not empty"), std::string::npos) << message;
    EXPECT_NE(message.find("--overwrite"), std::string::npos) << message;
    EXPECT_EQ(message.find('\n'), std::string::npos) << message;
    EXPECT_FALSE(fs::exists(fs::path(out) / "000000"));
    // Asked to, it replaces the capture: nothing of the old one is left.
    roomsense::hal::sim::write_sim_capture(camera, 3, out, ExistingOutput::Overwrite);
    for (const char* old : {"left.png", "right.png", "calib.yaml", "depth.png", "depth_right.png", "labels.png",
                            "instances.png", "scene.json"})
        EXPECT_FALSE(fs::exists(fs::path(out) / old)) << old;
    {
        roomsense::hal::ReplayOptions ro;
        ro.capture_path = out;
        roomsense::hal::ReplaySource source(ro);
        EXPECT_EQ(source.frame_count(), 3u);
    }
    roomsense::hal::sim::write_sim_capture(camera, 2, out, ExistingOutput::Overwrite);
    EXPECT_FALSE(fs::exists(fs::path(out) / "000002"));
    EXPECT_TRUE(fs::exists(fs::path(out) / "000001" / "left.png"));
    // An empty directory, or none, is fine without asking.
    fs::create_directories(dir.path() / "empty");
    EXPECT_EQ(write_error(camera, 1, (dir.path() / "empty").string(), ExistingOutput::Refuse), "");
    EXPECT_EQ(write_error(camera, 1, (dir.path() / "new" / "room").string(), ExistingOutput::Refuse), "");
}

TEST(Sim, OverwriteRemovesNothingButACapture) {
    ScratchDir dir;
    const SimCamera camera(small_sim());
    const std::string out = dir.str();
    roomsense::hal::sim::write_sim_capture(camera, 2, out);
    { std::ofstream(dir.path() / "notes.txt") << "mine\n"; }
    std::string message = write_error(camera, 1, out, ExistingOutput::Overwrite);
    EXPECT_NE(message.find(out), std::string::npos) << message;
    EXPECT_NE(message.find("notes.txt"), std::string::npos) << message;
    EXPECT_EQ(message.find('\n'), std::string::npos) << message;
    EXPECT_TRUE(fs::exists(dir.path() / "000000" / "left.png")) << "nothing is removed when something is refused";
    EXPECT_TRUE(fs::exists(dir.path() / "notes.txt"));
    fs::remove(dir.path() / "notes.txt");
    { std::ofstream(dir.path() / "000001" / "remarks.txt") << "mine\n"; }
    message = write_error(camera, 1, out, ExistingOutput::Overwrite);
    EXPECT_NE(message.find("remarks.txt"), std::string::npos) << message;
    EXPECT_TRUE(fs::exists(dir.path() / "000001" / "remarks.txt"));
    EXPECT_TRUE(fs::exists(dir.path() / "000000" / "left.png"));
    // A file where the directory should be.
    { std::ofstream(dir.path() / "plain") << "x\n"; }
    message = write_error(camera, 1, (dir.path() / "plain").string(), ExistingOutput::Overwrite);
    EXPECT_NE(message.find("not a directory"), std::string::npos) << message;
}

TEST(Sim, OdometryFollowsTheDriveWithARobotsDrift) {
    SimOptions o;
    o.scene.seed = 12;
    o.scene.kind = "hall";
    o.width = 64, o.height = 48;
    const SimCamera camera(o);
    // Over 100 steps: the odometry's path length and turn against the drive's own.
    double true_length = 0, true_turn = 0;
    roomsense::hal::sim::Pose p = camera.pose(0);
    for (int i = 0; i < 100; ++i) {
        const roomsense::hal::sim::Pose next = camera.advance(p, i);
        true_length += std::hypot(next.position.x - p.position.x, next.position.y - p.position.y);
        true_turn += (next.yaw_deg - p.yaw_deg) * 3.14159265358979323846 / 180;
        p = next;
    }
    const auto odo = camera.odometry(100);
    ASSERT_TRUE(odo.valid);
    ASSERT_GT(true_length, 1.0);
    // Drift: the 2 % scale error and the heading bias show, but the odometry stays a robot's (within 5 % and
    // 3 degrees a metre), and it is the same run after run.
    EXPECT_NEAR(odo.yaw_rad, true_turn, 3 * 3.14159265358979323846 / 180 * true_length);
    EXPECT_GT(std::abs(odo.yaw_rad - true_turn), 1e-4);
    const auto again = camera.odometry(100);
    EXPECT_EQ(again.x_m, odo.x_m);
    EXPECT_EQ(again.yaw_rad, odo.yaw_rad);
    const auto start = camera.odometry(0);
    EXPECT_TRUE(start.valid);
    EXPECT_EQ(start.x_m, 0);
    EXPECT_EQ(start.yaw_rad, 0);
    // The odometry's step lengths add up to the drive's, less or more the scale error.
    double odo_length = 0;
    roomsense::hal::Odometry prev = start;
    p = camera.pose(0);
    for (int i = 0; i < 100; ++i) {
        const roomsense::hal::sim::Pose next = camera.advance(p, i);
        const auto o2 = camera.odometry_step(p, next, i, prev);
        odo_length += std::hypot(o2.x_m - prev.x_m, o2.y_m - prev.y_m);
        prev = o2, p = next;
    }
    EXPECT_NEAR(odo_length / true_length, 1.0, 0.05);
    EXPECT_GT(std::abs(odo_length / true_length - 1.0), 0.005);
}
