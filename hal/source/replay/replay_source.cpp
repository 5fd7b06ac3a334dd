#include "hal/source/replay/replay_source.hpp"

#include "hal/clock.hpp"

#include <time.h>
#include <algorithm>
#include <cinttypes>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>

namespace roomsense::hal {
namespace fs = std::filesystem;

namespace {

// Largest frame side a replay accepts; it bounds the decoder's row buffers.
constexpr int kMaxReplaySide = 4096;

bool is_file(const fs::path& p) {
    std::error_code ec;
    return fs::is_regular_file(p, ec);
}
bool is_dir(const fs::path& p) {
    std::error_code ec;
    return fs::is_directory(p, ec);
}

std::string trim(const std::string& s) {
    const auto b = s.find_first_not_of(" \t\r\n");
    if (b == std::string::npos) return {};
    const auto e = s.find_last_not_of(" \t\r\n");
    return s.substr(b, e - b + 1);
}

struct CsvRow {
    std::int64_t t_ns;
    std::string file;
    int line;
};

// "#timestamp [ns],<second>" then one "<ns>,<second>" row a line, in file order ('#' lines are comments).
std::vector<CsvRow> read_csv_rows(const fs::path& csv, const char* second) {
    std::ifstream in(csv);
    if (!in) throw CaptureError(csv.string() + ": cannot open");
    std::vector<CsvRow> rows;
    std::string line;
    int line_no = 0;
    while (std::getline(in, line)) {
        ++line_no;
        const std::string t = trim(line);
        if (t.empty() || t[0] == '#') continue;
        const auto comma = t.find(',');
        char* end = nullptr;
        const std::string stamp = comma == std::string::npos ? t : trim(t.substr(0, comma));
        const long long ns = std::strtoll(stamp.c_str(), &end, 10);
        if (comma == std::string::npos || end == stamp.c_str() || *end != '\0' || ns < 0 ||
            trim(t.substr(comma + 1)).empty())
            throw CaptureError(csv.string() + ":" + std::to_string(line_no) + ": expected '<timestamp ns>,<" + second +
                               ">', got '" + t.substr(0, 80) + "'");
        rows.push_back({ns, trim(t.substr(comma + 1)), line_no});
    }
    return rows;
}

// ASL data.csv: "#timestamp [ns],filename" then one "<ns>,<file>" row per image, sorted by time.
std::vector<CsvRow> read_asl_csv(const fs::path& csv) {
    std::vector<CsvRow> rows = read_csv_rows(csv, "filename");
    if (rows.empty()) throw CaptureError(csv.string() + ": no image rows");
    std::stable_sort(rows.begin(), rows.end(), [](const CsvRow& a, const CsvRow& b) { return a.t_ns < b.t_ns; });
    return rows;
}

// Finds the ASL camera folders: CAPTURE/cam0 or, as EuRoC's archives unpack, CAPTURE/mav0/cam0.
bool find_asl(const fs::path& root, fs::path& cam0, fs::path& cam1) {
    for (const fs::path& base : {root, root / "mav0"}) {
        if (is_file(base / "cam0" / "data.csv") && is_file(base / "cam1" / "data.csv")) {
            cam0 = base / "cam0";
            cam1 = base / "cam1";
            return true;
        }
    }
    return false;
}

bool is_frame_index(const std::string& name) {
    return name.size() == 6 && std::all_of(name.begin(), name.end(), [](char c) { return c >= '0' && c <= '9'; });
}

// The odometry file of a capture: beside the ASL camera folders, or at a frame sequence's top.
fs::path odometry_file(const fs::path& root) {
    for (const fs::path& base : {root, root / "mav0"})
        if (is_file(base / "odometry" / "data.csv")) return base / "odometry" / "data.csv";
    return {};
}

double parse_number(const std::string& text, const std::string& at, const char* what) {
    char* end = nullptr;
    const std::string t = trim(text);
    const double v = std::strtod(t.c_str(), &end);
    if (t.empty() || *end != '\0' || !std::isfinite(v))
        throw CaptureError(at + "expected " + what + " as a number, got '" + t.substr(0, 40) + "'");
    return v;
}

}  // namespace

void ReplaySource::index_odometry(const std::string& csv) {
    // "#timestamp [ns],x [m],y [m],yaw [rad]", one row per odometry sample, in time order.
    struct Sample {
        std::int64_t t_ns;
        double x, y, yaw;
    };
    std::vector<Sample> samples;
    for (const CsvRow& row : read_csv_rows(csv, "x [m],y [m],yaw [rad]")) {
        const std::string at = csv + ":" + std::to_string(row.line) + ": ";
        std::string fields[3];
        std::size_t start = 0;
        for (int i = 0; i < 3; ++i) {
            const std::size_t comma = row.file.find(',', start);
            if ((i < 2) == (comma == std::string::npos))
                throw CaptureError(at + "expected '<timestamp ns>,<x m>,<y m>,<yaw rad>', got '" +
                                   std::to_string(row.t_ns) + "," + row.file.substr(0, 60) + "'");
            fields[i] = row.file.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
            start = comma + 1;
        }
        const Sample s{row.t_ns, parse_number(fields[0], at, "x [m]"), parse_number(fields[1], at, "y [m]"),
                       parse_number(fields[2], at, "yaw [rad]")};
        if (!samples.empty() && s.t_ns <= samples.back().t_ns)
            throw CaptureError(at + "timestamp " + std::to_string(s.t_ns) + " is not after the row before's (" +
                               std::to_string(samples.back().t_ns) + "): rows must be in time order");
        samples.push_back(s);
    }
    if (samples.empty()) throw CaptureError(csv + ": no rows: expected '<timestamp ns>,<x m>,<y m>,<yaw rad>'");
    // Each frame: the samples either side of its time, interpolated (yaw the short way round); a frame
    // outside the samples' span has none.
    constexpr double kPi = 3.14159265358979323846;
    for (Entry& e : entries_) {
        const auto after = std::lower_bound(samples.begin(), samples.end(), e.t_ns,
                                            [](const Sample& s, std::int64_t t) { return s.t_ns < t; });
        if (after == samples.end()) continue;
        if (after->t_ns == e.t_ns) {
            e.odometry = Odometry{true, after->x, after->y, after->yaw};
            continue;
        }
        if (after == samples.begin()) continue;
        const Sample& a = *(after - 1);
        const Sample& b = *after;
        const double w = static_cast<double>(e.t_ns - a.t_ns) / static_cast<double>(b.t_ns - a.t_ns);
        const double turn = std::remainder(b.yaw - a.yaw, 2 * kPi);
        e.odometry = Odometry{true, a.x + w * (b.x - a.x), a.y + w * (b.y - a.y), a.yaw + w * turn};
    }
    odometry_file_ = csv;
}

std::vector<std::string> ReplaySource::capture_calibration_files(const std::string& capture_path) {
    const fs::path root(capture_path);
    std::vector<fs::path> dirs{root};
    fs::path cam0, cam1;
    const bool asl = find_asl(root, cam0, cam1);
    if (!asl && is_dir(root / "000000")) dirs.push_back(root / "000000");
    for (const auto& d : dirs) {
        if (is_file(d / "calib.yaml")) return {(d / "calib.yaml").string()};
        if (is_file(d / "intrinsics.yml") && is_file(d / "extrinsics.yml"))
            return {(d / "intrinsics.yml").string(), (d / "extrinsics.yml").string()};
    }
    if (asl && is_file(cam0 / "sensor.yaml") && is_file(cam1 / "sensor.yaml"))
        return {(cam0 / "sensor.yaml").string(), (cam1 / "sensor.yaml").string()};
    throw CaptureError(capture_path + ": no calibration: expected calib.yaml" +
                       std::string(asl ? " or cam0/sensor.yaml + cam1/sensor.yaml" : "") +
                       " (or give config key calibration.path)");
}

void ReplaySource::index_asl(const std::string& cam0_dir, const std::string& cam1_dir, std::int64_t max_skew_ns) {
    const auto left = read_asl_csv(fs::path(cam0_dir) / "data.csv");
    const auto right = read_asl_csv(fs::path(cam1_dir) / "data.csv");
    entries_.reserve(left.size());
    for (std::size_t i = 0; i < left.size(); ++i) {
        Entry e;
        e.t_ns = left[i].t_ns;
        e.sequence = i;
        e.left_path = (fs::path(cam0_dir) / "data" / left[i].file).string();
        // The cam1 row nearest in time; the VI-sensor triggers both together, so skew is usually 0.
        auto it = std::lower_bound(right.begin(), right.end(), e.t_ns,
                                   [](const CsvRow& r, std::int64_t t) { return r.t_ns < t; });
        const CsvRow* best = nullptr;
        if (it != right.end()) best = &*it;
        if (it != right.begin() && (best == nullptr || e.t_ns - (it - 1)->t_ns < best->t_ns - e.t_ns))
            best = &*(it - 1);
        if (best == nullptr || std::llabs(best->t_ns - e.t_ns) > max_skew_ns) {
            char msg[200];
            if (best == nullptr) {
                std::snprintf(msg, sizeof msg, "no cam1 image within %.3f ms of cam0 t_ns %" PRId64,
                              static_cast<double>(max_skew_ns) / 1e6, e.t_ns);
            } else {
                // Kept for the start-up error, should no cam0 image pair at all.
                e.beyond_skew = true;
                e.skew_ns = best->t_ns - e.t_ns;
                std::snprintf(msg, sizeof msg,
                              "no cam1 image within %.3f ms of cam0 t_ns %" PRId64
                              ": the nearest is %.3f ms away "
                              "(replay.max_skew_ms)",
                              static_cast<double>(max_skew_ns) / 1e6, e.t_ns,
                              static_cast<double>(std::llabs(e.skew_ns)) / 1e6);
            }
            e.problem = msg;
        } else {
            e.skew_ns = best->t_ns - e.t_ns;
            e.right_path = (fs::path(cam1_dir) / "data" / best->file).string();
        }
        entries_.push_back(std::move(e));
    }
}

bool ReplaySource::index_frame_directories(const std::string& root, std::int64_t frame_period_ns) {
    const fs::path r(root);
    if (is_file(r / "left.png") || is_file(r / "right.png")) {
        Entry e;
        e.left_path = (r / "left.png").string();
        e.right_path = (r / "right.png").string();
        entries_.push_back(std::move(e));
        return false;
    }
    std::map<long, fs::path> found;
    std::error_code ec;
    for (const auto& d : fs::directory_iterator(r, ec)) {
        const std::string name = d.path().filename().string();
        if (is_frame_index(name) && is_dir(d.path())) found[std::stol(name)] = d.path();
    }
    if (found.empty())
        throw CaptureError(root +
                           ": not a capture: expected cam0/data.csv + cam1/data.csv (ASL layout), "
                           "left.png + right.png (frame directory) or 000000/ ... (frame sequence)");
    // DIR/timestamps.csv ("#timestamp [ns],frame", one "<ns>,<NNNNNN>" row per frame, in frame order), as
    // `roomsense simulate` writes it: the frames are its rows. A row whose directory is gone is a missing
    // frame; an index with neither row nor directory is a frame the recorder lost (a sequence gap).
    const fs::path stamps = r / "timestamps.csv";
    if (is_file(stamps)) {
        const std::vector<CsvRow> rows = read_csv_rows(stamps, "frame directory");
        const std::string where = stamps.string() + ":";
        if (rows.empty())
            throw CaptureError(stamps.string() + ": no rows: expected '<timestamp ns>,<frame directory>' per frame");
        entries_.reserve(rows.size());
        for (const CsvRow& row : rows) {
            const std::string at = where + std::to_string(row.line) + ": ";
            if (!is_frame_index(row.file))
                throw CaptureError(at + "expected a 6-digit frame directory (000000, 000001, ...), got '" +
                                   row.file.substr(0, 40) + "'");
            const long index = std::stol(row.file);
            if (!entries_.empty()) {
                const Entry& prev = entries_.back();
                char prev_name[24];
                std::snprintf(prev_name, sizeof prev_name, "%06" PRIu64, prev.sequence);
                if (static_cast<std::uint64_t>(index) <= prev.sequence)
                    throw CaptureError(at + row.file + " comes after " + prev_name +
                                       ": rows must be in increasing frame order");
                if (row.t_ns <= prev.t_ns)
                    throw CaptureError(at + "timestamp " + std::to_string(row.t_ns) + " of " + row.file +
                                       " is not after " + prev_name + "'s (" + std::to_string(prev.t_ns) + ")");
            }
            Entry e;
            e.sequence = static_cast<std::uint64_t>(index);
            e.t_ns = row.t_ns;
            const auto it = found.find(index);
            if (it == found.end()) {
                e.problem = "frame directory " + row.file + " is missing (timestamps.csv line " +
                            std::to_string(row.line) + " names it)";
            } else {
                e.left_path = (it->second / "left.png").string();
                e.right_path = (it->second / "right.png").string();
            }
            entries_.push_back(std::move(e));
        }
        for (const auto& [index, dir] : found) {
            const auto sequence = static_cast<std::uint64_t>(index);
            const auto row = std::lower_bound(entries_.begin(), entries_.end(), sequence,
                                              [](const Entry& e, std::uint64_t v) { return e.sequence < v; });
            if (row == entries_.end() || row->sequence != sequence)
                throw CaptureError(stamps.string() + ": no row for frame directory " + dir.filename().string() +
                                   " (every frame directory needs its timestamp)");
        }
        return true;
    }
    // Every index from 0 to the last one is a frame; a missing directory is a missing frame.
    const long last = found.rbegin()->first;
    entries_.reserve(static_cast<std::size_t>(last + 1));
    for (long i = 0; i <= last; ++i) {
        Entry e;
        e.sequence = static_cast<std::uint64_t>(i);
        e.t_ns = i * frame_period_ns;
        char name[24];
        std::snprintf(name, sizeof name, "%06ld", i);
        const auto it = found.find(i);
        if (it == found.end()) {
            e.problem = std::string("frame directory ") + name + " is missing from the sequence";
        } else {
            e.left_path = (it->second / "left.png").string();
            e.right_path = (it->second / "right.png").string();
        }
        entries_.push_back(std::move(e));
    }
    return false;
}

std::string ReplaySource::unpaired_asl_message(const std::string& path, std::int64_t max_skew_ns) const {
    std::size_t beyond = 0;
    std::int64_t lo = 0, hi = 0;
    for (const auto& e : entries_) {
        if (!e.beyond_skew) continue;
        const std::int64_t a = std::llabs(e.skew_ns);
        lo = beyond == 0 ? a : std::min(lo, a);
        hi = beyond == 0 ? a : std::max(hi, a);
        ++beyond;
    }
    if (beyond == 0) return path + ": no frame with both images present";
    char range[64];
    if (lo == hi) std::snprintf(range, sizeof range, "%.3f ms", static_cast<double>(lo) / 1e6);
    else
        std::snprintf(range, sizeof range, "%.3f-%.3f ms", static_cast<double>(lo) / 1e6,
                      static_cast<double>(hi) / 1e6);
    // The config key's upper bound (app/config.cpp): beyond it, raising the limit is no answer.
    constexpr double kLargestSkewMs = 1000;
    const double needed_ms = std::floor(static_cast<double>(hi) / 1e6) + 1;
    char msg[400];
    if (needed_ms <= kLargestSkewMs)
        std::snprintf(msg, sizeof msg,
                      ": no usable pair: %zu pairs found with cam1 %s from cam0, beyond replay.max_skew_ms (%g ms): "
                      "raise it (--set replay.max_skew_ms=%g) or check the capture's timestamps",
                      beyond, range, static_cast<double>(max_skew_ns) / 1e6, needed_ms);
    else
        std::snprintf(msg, sizeof msg,
                      ": no usable pair: %zu pairs found with cam1 %s from cam0, beyond replay.max_skew_ms (%g ms) "
                      "and its largest setting (%g ms): check the capture's timestamps (cam1 on another clock?)",
                      beyond, range, static_cast<double>(max_skew_ns) / 1e6, kLargestSkewMs);
    return path + msg;
}

ReplaySource::ReplaySource(const ReplayOptions& options) : reader_(kMaxReplaySide, kMaxReplaySide) {
    const std::string& path = options.capture_path;
    if (path.empty()) throw CaptureError("replay: no capture given (config key replay.path or the CAPTURE argument)");
    if (!is_dir(path)) throw CaptureError(path + ": no such capture directory");
    if (options.frame_period_ns <= 0) throw CaptureError("replay: frame period must be > 0");
    realtime_ = options.realtime;
    loop_ = options.loop;
    frame_period_ns_ = options.frame_period_ns;

    fs::path cam0, cam1;
    const bool asl = find_asl(path, cam0, cam1);
    bool stamped = false;
    if (asl) {
        index_asl(cam0.string(), cam1.string(), options.max_skew_ns);
    } else {
        stamped = index_frame_directories(path, options.frame_period_ns);
    }

    const fs::path odometry = odometry_file(path);
    if (!odometry.empty()) index_odometry(odometry.string());

    const std::vector<std::string> calib_files =
        options.calibration_files.empty() ? capture_calibration_files(path) : options.calibration_files;
    calibration_ = read_calibration(calib_files, options.calibration);

    // The first pair that exists decides the buffers' size and type; every later frame must match.
    const Entry* first = nullptr;
    for (const auto& e : entries_)
        if (e.problem.empty() && is_file(e.left_path) && is_file(e.right_path)) {
            first = &e;
            break;
        }
    if (first == nullptr)
        throw CaptureError(asl ? unpaired_asl_message(path, options.max_skew_ns)
                               : path + ": no frame with both images present");
    PngInfo left_info, right_info;
    char error[320];
    if (!reader_.probe(first->left_path.c_str(), left_info, error, sizeof error) ||
        !reader_.probe(first->right_path.c_str(), right_info, error, sizeof error))
        throw CaptureError(std::string("first frame unreadable: ") + error);
    if (left_info.width != right_info.width || left_info.height != right_info.height)
        throw CaptureError(first->left_path + " and " + first->right_path + " differ in size");
    if (left_info.width > kMaxReplaySide || left_info.height > kMaxReplaySide)
        throw CaptureError(first->left_path + ": frames larger than " + std::to_string(kMaxReplaySide) +
                           " px a side are not supported");
    if (left_info.bit_depth != 8 || right_info.bit_depth != 8)
        throw CaptureError(first->left_path + ": stereo images must be 8-bit, this one is " +
                           std::to_string(left_info.bit_depth) + "-bit");
    check_image_size(calibration_, cv::Size(left_info.width, left_info.height), first->left_path);

    left_.create(left_info.height, left_info.width, left_info.cv_type());
    right_.create(right_info.height, right_info.width, right_info.cv_type());
    description_ = std::string(asl ? "ASL capture " : "frame-directory capture ") + path + ", " +
                   std::to_string(entries_.size()) + " frames, " + std::to_string(left_info.width) + "x" +
                   std::to_string(left_info.height) + " " + describe_image_type(left_.type());
    if (stamped) {
        description_ += ", timestamps from timestamps.csv";
    } else if (!asl && entries_.size() > 1) {
        char period[96];
        std::snprintf(period, sizeof period, ", no timestamps.csv: one frame every %g ms (replay.frame_period_ms)",
                      static_cast<double>(options.frame_period_ns) / 1e6);
        description_ += period;
    }
    if (!odometry_file_.empty()) description_ += ", odometry from " + odometry_file_;
}

NextResult ReplaySource::next(StereoFrame& frame) {
    if (next_index_ >= entries_.size()) {
        if (!loop_ || entries_.empty()) return NextResult::EndOfStream;
        // Once more from the start, later in time and numbering: a camera that goes on.
        const Entry& last = entries_.back();
        const std::int64_t span_ns = last.t_ns - entries_.front().t_ns;
        const auto n = static_cast<std::int64_t>(entries_.size());
        const std::int64_t step_ns = n > 1 ? span_ns / (n - 1) : frame_period_ns_;  // the mean frame period
        loop_t_offset_ns_ += span_ns + std::max<std::int64_t>(1, step_ns);
        loop_sequence_offset_ += last.sequence + 1;
        next_index_ = 0;
    }
    if (realtime_) {
        // Frame k arrives at its capture time relative to the first frame's. A camera that delivers faster
        // than the loop takes frames keeps only the newest: the loop gets the newest frame that has
        // arrived, and the ones before it are lost (gaps in `sequence`). When none has arrived yet, wait
        // for the next one; a signal cuts the wait short.
        if (next_index_ == 0) {
            pace_origin_ns_ = monotonic_ns();
            first_t_ns_ = entries_[0].t_ns;
        } else {
            const std::int64_t now_ns = monotonic_ns();
            while (next_index_ + 1 < entries_.size() && due_ns(next_index_ + 1) <= now_ns) ++next_index_;
            const std::int64_t due = due_ns(next_index_);
            if (due > now_ns) {
                const timespec at{static_cast<time_t>(due / 1'000'000'000), static_cast<long>(due % 1'000'000'000)};
                clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &at, nullptr);
            }
        }
    }
    const Entry& e = entries_[next_index_++];
    frame.left = left_;
    frame.right = right_;
    frame.t_ns = e.t_ns + loop_t_offset_ns_;
    frame.skew_ns = e.beyond_skew ? 0 : e.skew_ns;
    frame.sequence = e.sequence + loop_sequence_offset_;
    frame.odometry = e.odometry;
    frame.valid = true;
    frame.reason[0] = '\0';
    if (!e.problem.empty()) {
        frame.invalidate("%s", e.problem.c_str());
        return NextResult::Frame;
    }
    char error[224];
    if (!reader_.read(e.left_path.c_str(), left_, error, sizeof error)) {
        frame.invalidate("left image %s", error);
    } else if (!reader_.read(e.right_path.c_str(), right_, error, sizeof error)) {
        frame.invalidate("right image %s", error);
    }
    return NextResult::Frame;
}

}  // namespace roomsense::hal
