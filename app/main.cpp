// roomsense: the firmware's entry point and command line (docs/interface.md, "Commands").
// Start-up errors print one line naming the file, key or value and exit with status 2.
#include "app/bench.hpp"
#include "app/config.hpp"
#include "app/decode.hpp"
#include "app/devices.hpp"
#include "app/record.hpp"
#include "app/heap_counter.hpp"
#include "app/link/descriptor.hpp"
#include "app/session.hpp"
#include "app/signals.hpp"
#include "app/version.hpp"
#include "hal/calibration/calibration.hpp"
#include "hal/io/byte_link.hpp"
#include "hal/io/image_writer.hpp"
#include "hal/os/realtime.hpp"
#include "hal/source/sim/capture_writer.hpp"

#include <CLI/CLI.hpp>

#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>

namespace {

using namespace roomsense;

struct ConfigArgs {
    std::string file;
    std::vector<std::string> sets;
    bool print = false;
};

void add_config_options(CLI::App& cmd, ConfigArgs& args) {
    cmd.add_option("--config", args.file, "YAML config file (keys: roomsense --print-config)");
    cmd.add_option("--set", args.sets, "override one key, KEY=VALUE (dotted path), validated like the file");
    cmd.add_flag("--print-config", args.print, "print the effective config and exit");
}

struct LoopArgs {
    std::string link;
    std::string json;
    std::string labels;
    std::string dump;
    long long frames = 0;
};

// The options given before the subcommand ('roomsense --config F run') apply as if given after it;
// a config file named on both sides is refused rather than one of them silently ignored.
ConfigArgs merge_config_args(const ConfigArgs& top, const ConfigArgs& sub) {
    if (!top.file.empty() && !sub.file.empty() && top.file != sub.file)
        throw std::runtime_error("--config given twice ('" + top.file + "' before the subcommand, '" + sub.file +
                                 "' after it): give one");
    ConfigArgs merged;
    merged.file = sub.file.empty() ? top.file : sub.file;
    merged.sets = top.sets;
    merged.sets.insert(merged.sets.end(), sub.sets.begin(), sub.sets.end());
    merged.print = top.print || sub.print;
    return merged;
}

// An output file's folder must exist and be writable; checked before anything is set up, so a typo
// costs no calibration and no arena.
void check_output_file(const std::string& option, const std::string& path) {
    namespace fs = std::filesystem;
    if (path.empty() || path == "-") return;
    std::error_code ec;
    if (fs::is_directory(path, ec))
        throw std::runtime_error(option + " " + path + ": is a directory (expected a file)");
    const fs::path parent = fs::path(path).parent_path();
    const fs::path folder = parent.empty() ? fs::path(".") : parent;
    if (!fs::is_directory(folder, ec))
        throw std::runtime_error(option + " " + path + ": folder " + folder.string() + " does not exist");
    if (::access(folder.c_str(), W_OK) != 0)
        throw std::runtime_error(option + " " + path + ": folder " + folder.string() + " is not writable");
}

int run_loop(const app::Config& cfg, const std::string& capture, const LoopArgs& args) {
    // Every output path is checked first, the same way: a file's folder must exist; of a folder, at
    // most the last level is created.
    check_output_file("--json", args.json);
    std::optional<hal::ImageWriter> dump;
    if (!args.dump.empty()) dump.emplace(args.dump, "--dump");
    std::optional<hal::ImageWriter> labels;
    if (!args.labels.empty()) labels.emplace(args.labels, "--labels");
    std::FILE* json = nullptr;
    std::unique_ptr<std::FILE, int (*)(std::FILE*)> json_file(nullptr, std::fclose);
    if (args.json == "-") {
        json = stdout;
    } else if (!args.json.empty()) {
        json_file.reset(std::fopen(args.json.c_str(), "w"));
        if (!json_file)
            throw std::runtime_error("--json " + args.json + ": cannot open for writing: " + std::strerror(errno));
        json = json_file.get();
    }
    app::Session session(cfg, capture);
    // The descriptor link: --link PATH, else link.path.
    std::unique_ptr<hal::ByteLink> link;
    std::unique_ptr<app::link::LinkWriter> link_writer;
    const std::string link_path = !args.link.empty() ? args.link : cfg.link.path;
    if (!link_path.empty()) {
        hal::ByteLinkOptions lo;
        lo.path = link_path;
        lo.baud = cfg.link.baud;
        lo.queue_bytes = static_cast<std::size_t>(cfg.link.queue_bytes);
        lo.reopen_backoff_ms = cfg.link.reopen_backoff_ms;
        link = std::make_unique<hal::ByteLink>(lo);
        link_writer = std::make_unique<app::link::LinkWriter>(*link, cfg.link.status_every_frames);
    }
    // Start-up can still fail above with its one line; from here on the run is reported.
    std::fputs(session.startup_report().c_str(), stderr);
    // After the stages took their memory: what is locked is what the loop uses.
    std::fputs(hal::apply_realtime({cfg.realtime.lock_memory, cfg.realtime.priority, cfg.realtime.cpu}).c_str(),
               stderr);
    if (link) std::fprintf(stderr, "roomsense: link: %s\n", link->describe().c_str());

    if (dump) std::fputs("roomsense: --dump writes PNG files, which allocates: the heap figures include it\n", stderr);

    app::LoopOutputs outputs;
    outputs.json = json;
    outputs.json_name = args.json == "-" ? "stdout" : args.json.c_str();
    outputs.dump = dump ? &*dump : nullptr;
    outputs.labels = labels ? &*labels : nullptr;
    outputs.link = link_writer.get();
    outputs.progress = ::isatty(STDERR_FILENO) == 1;
    app::install_stop_handlers();
    session.run(app::loop_options(cfg, static_cast<std::uint64_t>(args.frames), !capture.empty()), outputs);
    std::fputs(session.telemetry().summary(app::heap_counting_enabled()).c_str(), stderr);
    std::fputs(session.source().summary().c_str(), stderr);
    if (link) {
        const auto& st = link->stats();
        // Sent means written whole; a frame still queued when the drain gave up is counted apart.
        std::fprintf(stderr,
                     "roomsense: link: %llu messages sent, %llu dropped, %zu unsent at exit, %llu bytes written, "
                     "%llu reopens, %llu write errors, %llu failed opens\n",
                     static_cast<unsigned long long>(st.frames_sent),
                     static_cast<unsigned long long>(st.frames_dropped), link->frames_in_queue(),
                     static_cast<unsigned long long>(st.bytes_written), static_cast<unsigned long long>(st.reopens),
                     static_cast<unsigned long long>(st.write_errors),
                     static_cast<unsigned long long>(st.failed_opens));
    }
    // A closed or full output ends the run: said last, after the summary, and the exit is not 0.
    if (outputs.error[0] != '\0') {
        std::fprintf(stderr, "roomsense: %s\n", outputs.error);
        return 1;
    }
    if (json != nullptr && (std::fflush(json) != 0 || std::ferror(json) != 0)) {
        std::fprintf(stderr, "roomsense: --json %s: write failed: %s\n", outputs.json_name, std::strerror(errno));
        return 1;
    }
    return 0;
}

cv::Size parse_size(const std::string& text) {
    int w = 0, h = 0;
    char x = 0;
    if (std::sscanf(text.c_str(), "%d%c%d", &w, &x, &h) != 3 || (x != 'x' && x != 'X') || w <= 0 || h <= 0)
        throw std::runtime_error("--size '" + text + "': expected WxH, e.g. 640x480");
    return {w, h};
}

}  // namespace

// --frames N: a count of frames, 0 for all of them.
const CLI::Validator kFrameCount(
    [](std::string& text) {
        char* end = nullptr;
        errno = 0;
        const long long n = std::strtoll(text.c_str(), &end, 10);
        if (text.empty() || *end != '\0' || errno == ERANGE || n < 0)
            return "value '" + text + "' is not a frame count (expected 0 = all, or a positive whole number)";
        return std::string();
    },
    "N");

int main(int argc, char** argv) {
    app::use_one_thread();

    CLI::App cli{"roomsense: stereo room perception firmware for cleaning robots"};
    cli.require_subcommand(0, 1);
    bool show_version = false;
    cli.add_flag("--version", show_version, "print versions (app, git revision, OpenCV, libcamera) and exit");
    ConfigArgs top_config;
    add_config_options(cli, top_config);

    ConfigArgs replay_config, run_config;
    LoopArgs replay_args, run_args;
    std::string capture;
    CLI::App* replay = cli.add_subcommand("replay", "run the frame loop over a recorded capture");
    replay->add_option("CAPTURE", capture, "capture directory: ASL layout (cam0/ cam1/) or frame directories")
        ->required();
    add_config_options(*replay, replay_config);
    replay->add_option("--json", replay_args.json, "per-frame JSON lines to FILE, '-' = stdout");
    replay->add_option("--labels", replay_args.labels, "label images to DIR/<frame>.png");
    replay->add_option("--dump", replay_args.dump, "intermediate images to DIR/<frame>/");
    replay->add_option("--frames", replay_args.frames, "stop after N frames (0 = all)")->check(kFrameCount);
    replay->add_option("--link", replay_args.link, "descriptor link to PATH: tty, pty, FIFO or file (link.path)");

    CLI::App* run = cli.add_subcommand("run", "the board's entry point: source from the config");
    add_config_options(*run, run_config);
    run->add_option("--json", run_args.json, "per-frame JSON lines to FILE, '-' = stdout");
    run->add_option("--frames", run_args.frames, "stop after N frames (0 = until stopped)")->check(kFrameCount);
    run->add_option("--link", run_args.link, "descriptor link to PATH: tty, pty, FIFO or file (link.path)");

    CLI::App* decode =
        cli.add_subcommand("decode", "a link stream to JSON lines, one per message; damaged frames reported");
    std::string decode_input = "-", decode_payloads;
    decode->add_option("INPUT", decode_input, "the stream: a file, or '-' for stdin (default)");
    decode->add_option("--payloads", decode_payloads, "write each payload to DIR/<6-digit index>.<message name>.bin");

    ConfigArgs sim_config;
    std::optional<int> sim_seed;
    std::string sim_kind, sim_out;
    int sim_frames = 1;
    bool sim_overwrite = false;
    CLI::App* simulate =
        cli.add_subcommand("simulate", "write a simulated capture with ground truth (docs/interface.md)");
    simulate->add_option("--seed", sim_seed, "room seed (sim.seed)");
    simulate->add_option("--kind", sim_kind, "auto, hall, corridor, kitchen, dining, bedroom or bathroom (sim.kind)");
    simulate->add_option("--frames", sim_frames, "frames; more than 1 writes OUT/000000, OUT/000001, ...")
        ->check(CLI::Range(1, 100000));
    simulate->add_option("--out", sim_out, "output directory (new or empty)")->required();
    simulate->add_flag("--overwrite", sim_overwrite,
                       "replace the capture in a non-empty --out (refused if it holds anything else)");
    add_config_options(*simulate, sim_config);

    ConfigArgs bench_config;
    std::vector<std::string> bench_stage_args;
    std::string bench_size;
    bool bench_json = false;
    int bench_reps = 9;
    CLI::App* bench = cli.add_subcommand("bench", "speed of the stages beside their peers (one thread)");
    std::string stage_list;
    for (const auto& stage : roomsense::app::bench_stages()) stage_list += (stage_list.empty() ? "" : ", ") + stage;
    bench->add_option("STAGE", bench_stage_args, stage_list + " (default: all)");
    bench->add_option("--size", bench_size, "WxH (default: 320x240 and 640x480)");
    bench->add_flag("--json", bench_json, "one JSON object per row (docs/interface.md)");
    bench->add_option("--repetitions", bench_reps, "repetitions per row (median and p90 over them)")
        ->check(CLI::Range(3, 1000));
    add_config_options(*bench, bench_config);

    CLI::App* devices = cli.add_subcommand(
        "devices", "list the cameras: V4L2 nodes (driver, formats, sizes, rates, controls) and libcamera cameras");
    std::string devices_dir = "/dev";
    devices->add_option("--dev", devices_dir, "where the video nodes are (default /dev)");

    ConfigArgs record_config;
    std::string record_out;
    long long record_frames = 0;
    CLI::App* record =
        cli.add_subcommand("record", "record the config's source (camera, sim, replay) as an ASL capture");
    record->add_option("--out", record_out, "output directory (new or empty)")->required();
    record->add_option("--frames", record_frames, "stop after N frames (0 = until the source ends or Ctrl-C)")
        ->check(kFrameCount);
    add_config_options(*record, record_config);

    std::vector<std::string> calib_files;
    std::string calib_size;
    double calib_scale = 1.0;
    CLI::App* calib = cli.add_subcommand("calib", "read and check a stereo calibration, print what it says");
    calib->add_option("FILES", calib_files, "one file, or two (intrinsics + extrinsics, cam0 + cam1, left + right)")
        ->required()
        ->expected(1, 2);
    calib->add_option("--size", calib_size, "frame size WxH to check the calibration against");
    calib->add_option("--translation-scale", calib_scale, "factor turning T into metres (0.001 for millimetres)");

    try {
        cli.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        // --help is a parse "error" that exits 0; every real usage error exits 2, as start-up errors do.
        return cli.exit(e) == 0 ? 0 : 2;
    }

    try {
        if (show_version) {
            std::fputs(app::version_text().c_str(), stdout);
            return 0;
        }
        if (decode->parsed() || calib->parsed() || devices->parsed()) {
            // These read no config: an option meant for one would be silently lost.
            if (!top_config.file.empty() || !top_config.sets.empty())
                throw std::runtime_error(std::string("'") + (decode->parsed()  ? "decode"
                                                             : calib->parsed() ? "calib"
                                                                               : "devices") +
                                         "' reads no config: --config and --set do not apply to it");
        }
        if (devices->parsed()) return app::run_devices(devices_dir);
        const ConfigArgs cfg_args = merge_config_args(top_config, replay->parsed()     ? replay_config
                                                                  : run->parsed()      ? run_config
                                                                  : simulate->parsed() ? sim_config
                                                                  : bench->parsed()    ? bench_config
                                                                  : record->parsed()   ? record_config
                                                                                       : ConfigArgs{});
        app::ConfigStore store = app::load_config(cfg_args.file, cfg_args.sets);
        if (sim_seed) store.apply_set("sim.seed=" + std::to_string(*sim_seed));
        if (!sim_kind.empty()) store.apply_set("sim.kind=" + sim_kind);
        if (cfg_args.print) {
            std::fputs(store.to_yaml().c_str(), stdout);
            return 0;
        }
        const app::Config cfg = store.typed();
        if (decode->parsed()) return app::run_decode(decode_input, decode_payloads);
        if (replay->parsed()) return run_loop(cfg, capture, replay_args);
        if (run->parsed()) return run_loop(cfg, "", run_args);
        if (record->parsed()) return app::run_record(cfg, record_out, static_cast<std::uint64_t>(record_frames));
        if (simulate->parsed()) {
            const hal::sim::SimCamera camera(app::sim_options(cfg));
            const auto report = hal::sim::write_sim_capture(
                camera, sim_frames, sim_out,
                sim_overwrite ? hal::sim::ExistingOutput::Overwrite : hal::sim::ExistingOutput::Refuse);
            const auto& scene = camera.scene();
            std::printf(
                "roomsense: %s: %d frame%s of a %s (%.2f x %.2f x %.2f m, %zu openings, %s), %dx%d, "
                "%.3f s per rendered pair\n",
                sim_out.c_str(), report.frames, report.frames == 1 ? "" : "s", scene.kind.c_str(), scene.width_m,
                scene.depth_m, scene.height_m, scene.openings.size(), scene.dim ? "dim" : "normal light", cfg.sim.width,
                cfg.sim.height, report.render_seconds_per_pair);
            return 0;
        }
        if (bench->parsed()) {
            std::vector<cv::Size> sizes{{320, 240}, {640, 480}};
            if (!bench_size.empty()) sizes = {parse_size(bench_size)};
            return app::run_bench(cfg, bench_stage_args, sizes, bench_json, bench_reps);
        }
        if (calib->parsed()) {
            hal::CalibrationOptions opt;
            opt.translation_scale_to_m = calib_scale;
            opt.min_baseline_m = cfg.calibration.min_baseline_m;
            opt.max_baseline_m = cfg.calibration.max_baseline_m;
            opt.translation_scale_hint = "give --translation-scale 0.001";
            hal::StereoCalibration c = hal::read_calibration(calib_files, opt);
            if (!calib_size.empty()) hal::check_image_size(c, parse_size(calib_size), "--size " + calib_size);
            std::printf("%s\n", hal::describe(c).c_str());
            return 0;
        }
        // No subcommand: a usage error, as any other.
        std::fputs(cli.help().c_str(), stderr);
        return 2;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "roomsense: %s\n", e.what());
        return 2;
    }
}
