// The firmware's configuration: one YAML file, a schema that documents and checks every key, and
// the typed struct the rest of the program reads. Unknown keys and bad values fail at start-up.
// Each key is declared once, beside what it sets: a stage's keys by describe() in the stage's own
// header (algo/core/keys.hpp), the app's own sections below; the schema is built from those calls.
#pragma once

#include "algo/core/keys.hpp"
#include "algo/dense/diffusion.hpp"
#include "algo/dense/edge_regions.hpp"
#include "algo/depth/hysteresis_filter.hpp"
#include "algo/depth/rectifier.hpp"
#include "algo/depth/stereo_matcher.hpp"
#include "algo/geometry/depth_edges.hpp"
#include "algo/image/reflectance.hpp"
#include "algo/image/segmenter.hpp"
#include "algo/image/texture.hpp"
#include "algo/room/doors.hpp"
#include "algo/room/room_function.hpp"
#include "algo/room/room_map.hpp"
#include "algo/geometry/plane_segmentation.hpp"
#include "algo/room/room_model.hpp"

#include <cstdint>
#include <map>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace roomsense::app {

using algo::Choices;
using algo::Range;

class ConfigError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

// The simulated camera (hal/sim), for 'roomsense run' with source sim and 'roomsense simulate'.
struct SimConfig {
    int seed = 1;
    std::string kind = "auto";
    std::string motion = "trajectory";
    int width = 640, height = 480;
    double hfov_deg = 75;
    double baseline_m = 0.06;
    double frame_period_ms = 100;
    std::string lighting = "auto";
    int doors = -1;
    double rectification_error_deg = 0;
    bool odometry = true;
};
template <class V>
void describe(SimConfig& c, V& v) {
    v("seed", c.seed, Range{.min = 0, .max = 2147483647}, "",
      "Seed of the simulated room: the same seed gives the same room, pose and noise.");
    v("kind", c.kind, Choices{"auto|hall|corridor|kitchen|dining|bedroom|bathroom"},
      "Room function of the simulated room; auto = drawn from the seed.");
    v("motion", c.motion, Choices{"trajectory|static"},
      "trajectory = a robot-like drive (3 cm and 1 degree per frame, turning at obstacles); static = one pose.");
    v("width", c.width, Range{.min = 64, .max = 4096}, "px", "Width of the simulated images.");
    v("height", c.height, Range{.min = 48, .max = 4096}, "px", "Height of the simulated images.");
    v("hfov_deg", c.hfov_deg, Range{.min = 30, .max = 120}, "deg",
      "Horizontal field of view of the simulated cameras (sets fx = fy).");
    v("baseline_m", c.baseline_m, Range{.min = 0.01, .max = 0.5}, "m",
      "Stereo baseline of the simulated head (a small robot head: 5-12 cm).");
    v("frame_period_ms", c.frame_period_ms, Range{.min = 1, .max = 10000}, "ms",
      "Time between simulated frames (their timestamps; rendering runs as fast as it can).");
    v("lighting", c.lighting, Choices{"auto|normal|dim"},
      "Lighting of the simulated room; auto = dim in about 1 of 5 rooms.");
    v("doors", c.doors, Range{.min = -1, .max = 3}, "", "Doors in the simulated room; -1 = as its kind usually has.");
    v("rectification_error_deg", c.rectification_error_deg, Range{.min = 0, .max = 2}, "deg",
      "Turns the right simulated camera by this much, unknown to its calibration (a small rectification error).");
    v("odometry", c.odometry,
      "The simulated drive reports wheel odometry with a robot's drift (2 % scale, 1.5 deg/m heading bias, random "
      "error per step); 'simulate' writes it as odometry/data.csv.");
}

// Replay of a recorded capture (hal/source/replay).
struct ReplayConfig {
    std::string path;
    double frame_period_ms = 50;
    double max_skew_ms = 2;
    bool realtime = false;
    bool loop = false;
};
template <class V>
void describe(ReplayConfig& c, V& v) {
    v("path", c.path,
      "Capture directory replayed by 'run' with source replay ('roomsense replay CAPTURE' overrides it).");
    v("frame_period_ms", c.frame_period_ms, Range{.min = 0.001, .max = 100000}, "ms",
      "A frame sequence without timestamps.csv (and a single frame directory): frame k is stamped k times this "
      "period.");
    v("max_skew_ms", c.max_skew_ms, Range{.min = 0, .max = 1000}, "ms",
      "ASL captures: a right image further than this in time from the left one makes no pair.");
    v("realtime", c.realtime,
      "Deliver frames at the pace of their timestamps, as the camera did; false = as fast as the loop runs.");
    v("loop", c.loop,
      "At the end of the capture start again from its first frame, times and sequence numbers going on (for "
      "soak runs); --frames stops it.");
}

// V4L2 cameras (hal/source/v4l2): two nodes, or one node with both views side by side.
struct V4l2Config {
    std::string layout = "two_nodes";
    std::string left_device = "/dev/video0";
    std::string right_device = "/dev/video1";
    int width = 640;
    int height = 480;
    std::string pixel_format = "auto";
    bool colour = false;
    double frame_rate_hz = 20;
    int buffers = 4;
    double max_skew_ms = 5;
    int stall_periods = 5;
    int reopen_backoff_ms = 250;
    int reopen_backoff_max_ms = 4000;
    std::string exposure = "auto";
    double exposure_ms = 10;
    std::string gain = "auto";
    int gain_value = 32;
};
template <class V>
void describe(V4l2Config& c, V& v) {
    v("layout", c.layout, Choices{"two_nodes|side_by_side"},
      "two_nodes = a left and a right capture node; side_by_side = one node whose frame is 2*width x height, the "
      "left view in its left half (common USB stereo cameras).");
    v("left_device", c.left_device, "The left camera's node (side_by_side: the one node).");
    v("right_device", c.right_device, "The right camera's node (two_nodes only).");
    v("width", c.width, Range{.min = 16, .max = 8192, .multiple_of = 2}, "px",
      "Width of one view; the camera must offer it (roomsense devices lists what it does).");
    v("height", c.height, Range{.min = 16, .max = 8192}, "px", "Height of one view.");
    v("pixel_format", c.pixel_format, Choices{"auto|grey|yuyv|mjpeg"},
      "The cameras' format; auto takes the first of GREY, YUYV, MJPEG offered at the size (MJPEG costs a decode "
      "per frame).");
    v("colour", c.colour,
      "YUYV and MJPEG: deliver the left view in colour, for the colour segmentation; false = grey.");
    v("frame_rate_hz", c.frame_rate_hz, Range{.min = 0.1, .max = 1000}, "Hz",
      "Frame rate asked of the cameras (VIDIOC_S_PARM); the start-up report says what they chose.");
    v("buffers", c.buffers, Range{.min = 2, .max = 32}, "buffers",
      "Memory-mapped buffers per node, requested once at start-up.");
    v("max_skew_ms", c.max_skew_ms, Range{.min = 0, .max = 1000}, "ms",
      "Left and right buffers whose timestamps differ by more than this make no pair (two_nodes).");
    v("stall_periods", c.stall_periods, Range{.min = 1, .max = 1000}, "frame periods",
      "No frame for this many frame periods: an invalid frame flagged as a stalled camera.");
    v("reopen_backoff_ms", c.reopen_backoff_ms, Range{.min = 1, .max = 60000}, "ms",
      "An unplugged camera (ENODEV) is reopened after this, doubling up to reopen_backoff_max_ms.");
    v("reopen_backoff_max_ms", c.reopen_backoff_max_ms, Range{.min = 1, .max = 600000}, "ms",
      "The longest wait between reopen attempts.");
    v("exposure", c.exposure, Choices{"auto|fixed|leave"},
      "auto = the camera's automatic exposure; fixed = exposure_ms (an error where the camera has no such "
      "control); leave = as the camera is set.");
    v("exposure_ms", c.exposure_ms, Range{.min = 0.1, .max = 1000}, "ms", "The fixed exposure time.");
    v("gain", c.gain, Choices{"auto|fixed|leave"}, "auto, fixed (gain_value) or leave, as for exposure.");
    v("gain_value", c.gain_value, Range{.min = 0, .max = 100000}, "",
      "The fixed gain, in the camera's own units (V4L2_CID_GAIN; roomsense devices shows its range).");
}

// libcamera cameras (hal/source/libcamera): two of them, through the roomsense_libcamera.so module.
struct LibcameraConfig {
    std::string module;
    std::string left_camera = "0";
    std::string right_camera = "1";
    int width = 640;
    int height = 480;
    double frame_rate_hz = 20;
    int buffers = 4;
    double max_skew_ms = 5;
    int stall_periods = 5;
    std::string exposure = "auto";
    double exposure_ms = 10;
    double analogue_gain = 1;
};
template <class V>
void describe(LibcameraConfig& c, V& v) {
    v("module", c.module, "The libcamera module to load; empty = roomsense_libcamera.so beside the executable.");
    v("left_camera", c.left_camera, "The left camera: its index in libcamera's list (roomsense devices) or its id.");
    v("right_camera", c.right_camera, "The right camera, as left_camera.");
    v("width", c.width, Range{.min = 16, .max = 8192, .multiple_of = 2}, "px", "Width of each camera's stream.");
    v("height", c.height, Range{.min = 16, .max = 8192, .multiple_of = 2}, "px", "Height of each camera's stream.");
    v("frame_rate_hz", c.frame_rate_hz, Range{.min = 0.1, .max = 1000}, "Hz",
      "Frame rate asked of the cameras (FrameDurationLimits).");
    v("buffers", c.buffers, Range{.min = 2, .max = 32}, "buffers", "Buffers (and requests) per camera, made once.");
    v("max_skew_ms", c.max_skew_ms, Range{.min = 0, .max = 1000}, "ms",
      "Left and right frames whose sensor timestamps differ by more than this make no pair.");
    v("stall_periods", c.stall_periods, Range{.min = 1, .max = 1000}, "frame periods",
      "No pair for this many frame periods: an invalid frame flagged as a stalled camera.");
    v("exposure", c.exposure, Choices{"auto|fixed"},
      "auto = the cameras' automatic exposure and gain; fixed = exposure_ms and analogue_gain.");
    v("exposure_ms", c.exposure_ms, Range{.min = 0.01, .max = 1000}, "ms", "The fixed exposure time.");
    v("analogue_gain", c.analogue_gain, Range{.min = 1, .max = 64}, "", "The fixed analogue gain.");
}

// Which calibration files, and how their translation is read (hal/calibration).
struct CalibrationConfig {
    std::string path;
    std::string extrinsics_path;
    double translation_scale_to_m = 1;
    double min_baseline_m = 0.005;
    double max_baseline_m = 1;
};
template <class V>
void describe(CalibrationConfig& c, V& v) {
    v("path", c.path,
      "Calibration file used instead of the capture's own (calib.yaml, intrinsics.yml, sensor.yaml, ...); empty "
      "= the capture's.");
    v("extrinsics_path", c.extrinsics_path,
      "Second calibration file where the format has two (extrinsics.yml, cam1 sensor.yaml, right camera_info).");
    v("translation_scale_to_m", c.translation_scale_to_m, Range{.min = 1e-6, .max = 1000}, "",
      "Factor that turns the file's T into metres (0.001 for a T in millimetres).");
    v("min_baseline_m", c.min_baseline_m, Range{.min = 0.0001, .max = 10}, "m",
      "Smallest plausible stereo baseline; a smaller one is reported as a unit error.");
    v("max_baseline_m", c.max_baseline_m, Range{.min = 0.001, .max = 100}, "m",
      "Largest plausible stereo baseline; a larger one is reported as a unit error.");
}

// The descriptor link (hal/byte_link).
struct LinkConfig {
    std::string path;  // "" = no link
    int baud = 115200;
    int queue_bytes = 8192;
    int status_every_frames = 10;
    int reopen_backoff_ms = 200;
};
template <class V>
void describe(LinkConfig& c, V& v) {
    v("path", c.path,
      "Where the descriptor link goes: a tty (serial port), a pty, a FIFO or a regular file; empty = no link "
      "(--link PATH overrides).");
    v("baud", c.baud, Range{.min = 9600, .max = 3000000}, "baud",
      "Serial ports: the line rate (8N1, raw); one of the standard rates.");
    v("queue_bytes", c.queue_bytes, Range{.min = 2048, .max = 1048576}, "bytes",
      "Frames waiting for a slow reader; a frame that does not fit is dropped and counted (writes never block).");
    v("status_every_frames", c.status_every_frames, Range{.min = 0, .max = 100000}, "frames",
      "A Status message after every this many frames (0 = only at the end of a run).");
    v("reopen_backoff_ms", c.reopen_backoff_ms, Range{.min = 1, .max = 60000}, "ms",
      "After EIO, EPIPE or a hang-up (or a FIFO without a reader) the link is reopened after this, doubling up "
      "to 5 s.");
}

struct MemoryConfig {
    int arena_mb = 128;
    int scratch_fill = -1;
};
template <class V>
void describe(MemoryConfig& c, V& v) {
    v("arena_mb", c.arena_mb, Range{.min = 1, .max = 4096}, "MiB",
      "The most memory the pipeline's stages may take their buffers from at start-up (too little fails "
      "start-up, naming the stage); what they do not take is given back, so the arena is what they claim.");
    v("scratch_fill", c.scratch_fill, Range{.min = -1, .max = 255}, "",
      "A check for tests, off (-1) on a board: before every stage, and after the last, the stages' shared "
      "scratch memory is filled with this byte, so a stage that reads scratch it did not write in the same "
      "run (or a later reader of it) changes the output. Costs a fill of the scratch per stage.");
}

// The frame budget's degradation (app/frame_budget.hpp).
struct DegradeConfig {
    std::string mode = "auto";
    double recover_ratio = 0.7;
    int recover_frames = 30;
    int max_level = 4;
    int min_level = 0;
};
template <class V>
void describe(DegradeConfig& c, V& v) {
    v("mode", c.mode, Choices{"auto|on|off"},
      "Shed work when frames run over budget_ms (docs/design.md, \"The frame budget\"): on, off, or auto = on for "
      "cameras (v4l2, libcamera), off for replays and the simulator, whose results must not depend on the machine.");
    v("recover_ratio", c.recover_ratio, Range{.min = 0.1, .max = 1}, "",
      "A frame whose work is under this share of budget_ms counts towards coming down a level.");
    v("recover_frames", c.recover_frames, Range{.min = 1, .max = 100000}, "frames",
      "Frames in a row under recover_ratio before the level comes down one step (doubled after a try that missed).");
    v("max_level", c.max_level, Range{.min = 0, .max = 4}, "",
      "The highest level used: 1 no segmentation, 2 no hysteresis filter and fewer diffusion iterations, 3 "
      "half-resolution matching, 4 every other frame skipped.");
    v("min_level", c.min_level, Range{.min = 0, .max = 4}, "",
      "The lowest level: a board that always runs degraded starts and stays at or above it (at most max_level).");
}

// The loop's process on the board (hal/os/realtime).
struct RealtimeConfig {
    bool warm_start = true;
    bool lock_memory = true;
    int priority = 0;
    int cpu = -1;
};
template <class V>
void describe(RealtimeConfig& c, V& v) {
    v("warm_start", c.warm_start,
      "At start-up, touch every arena page the stages took and run one blank pair through the stages, so that "
      "the first frame costs what a later one does.");
    v("lock_memory", c.lock_memory,
      "mlockall: the pages the loop has touched stay in memory (a one-line warning where not permitted).");
    v("priority", c.priority, Range{.min = 0, .max = 99}, "",
      "SCHED_FIFO at this priority (1..99; needs CAP_SYS_NICE, else a warning); 0 = the normal scheduler.");
    v("cpu", c.cpu, Range{.min = -1, .max = 1023}, "", "Pin the loop to this CPU; -1 = any.");
}

struct TelemetryConfig {
    int warmup_frames = 3;
};
template <class V>
void describe(TelemetryConfig& c, V& v) {
    v("warmup_frames", c.warmup_frames, Range{.min = 0, .max = 1000}, "frames",
      "Frames at the start excluded from the steady-state heap-allocation figure.");
}

struct Config {
    double budget_ms = 100;
    std::string source = "sim";
    DegradeConfig degrade;
    SimConfig sim;
    ReplayConfig replay;
    V4l2Config v4l2;
    LibcameraConfig libcamera;
    CalibrationConfig calibration;
    algo::RectifierConfig rectify;
    algo::StereoMatcherConfig stereo;
    algo::FilterConfig filter;
    algo::ReflectanceConfig reflectance;
    algo::SegmenterConfig segment;
    algo::TextureConfig texture;
    algo::EdgeRegionsConfig regions;
    algo::DiffusionConfig diffusion;
    algo::EdgesConfig edges;
    algo::PlanesConfig planes;
    algo::RoomConfig room;
    algo::DoorsConfig doors;
    algo::FuseConfig fuse;
    algo::FunctionConfig function;
    LinkConfig link;
    MemoryConfig memory;
    RealtimeConfig realtime;
    TelemetryConfig telemetry;
};

// The whole config, in the order of --print-config and config/default.yaml.
template <class V>
void describe(Config& c, V& v) {
    v("budget_ms", c.budget_ms, Range{.min = 1, .max = 10000}, "ms",
      "Frame budget: a frame whose work (total less the wait for the frame, acquire) exceeds it is a deadline "
      "miss.");
    v("source", c.source, Choices{"sim|replay|v4l2|libcamera"},
      "Where 'roomsense run' takes stereo pairs from: sim = the simulated camera (sim.*), replay = a recorded "
      "capture (replay.path), v4l2 or libcamera = cameras (v4l2.* or libcamera.*, with calibration.path).");
    v.section("degrade", c.degrade);
    v.section("sim", c.sim);
    v.section("replay", c.replay);
    v.section("v4l2", c.v4l2);
    v.section("libcamera", c.libcamera);
    v.section("calibration", c.calibration);
    v.section("rectify", c.rectify);
    v.section("stereo", c.stereo);
    v.section("filter", c.filter);
    v.section("reflectance", c.reflectance);
    v.section("segment", c.segment);
    v.section("texture", c.texture);
    v.section("regions", c.regions);
    v.section("diffusion", c.diffusion);
    v.section("edges", c.edges);
    v.section("planes", c.planes);
    v.section("room", c.room);
    v.section("doors", c.doors);
    v.section("fuse", c.fuse);
    v.section("function", c.function);
    v.section("link", c.link);
    v.section("memory", c.memory);
    v.section("realtime", c.realtime);
    v.section("telemetry", c.telemetry);
}

enum class KeyType { Integer, Real, Boolean, Text, Choice };

// One documented key of the schema, as the describe() calls declared it.
struct ConfigKey {
    std::string path;  // dotted: "stereo.num_disparities"
    KeyType type = KeyType::Text;
    std::string default_value;  // as written in YAML
    double min = 0, max = 0;    // Integer, Real: inclusive range
    int multiple_of = 0;        // Integer: 0 = any
    bool odd = false;           // Integer: only odd values
    std::string choices;        // Choice: "a|b|c"
    std::string unit;           // "ms", "m", "px", "" for none
    std::string doc;            // one sentence: what it does
};

std::span<const ConfigKey> config_schema();

// The effective configuration: the schema's defaults, then a file, then --set overrides.
class ConfigStore {
public:
    ConfigStore();  // the defaults

    // Reads a YAML file; every key must be in the schema with a valid value. Throws ConfigError.
    void load_file(const std::string& path);
    // Applies one "KEY=VALUE" override, validated like the file. Throws ConfigError.
    void apply_set(const std::string& assignment);

    Config typed() const;
    // The effective configuration as YAML, every key commented with unit, range and default.
    std::string to_yaml() const;

private:
    void set_value(const ConfigKey& key, const std::string& text, const std::string& origin);
    std::map<std::string, std::string, std::less<>> text_;  // path -> YAML text of the value
};

// Loads defaults + optional file + overrides; throws ConfigError.
ConfigStore load_config(const std::string& file, const std::vector<std::string>& sets);

}  // namespace roomsense::app
