// Telemetry: a fixed registry of per-stage timers and event counters (PX4's perf counters are the model).
// Recording is O(1) and allocation-free; percentiles come from log-linear histograms (<= 1.6 % error).
#pragma once

#include "app/room_tally.hpp"
#include "app/stage_table.hpp"

#include <array>
#include <cstdint>
#include <string>

namespace roomsense::app {

// Latency histogram in microseconds: exact below 64 us, then 32 buckets per power of two.
class LatencyHistogram {
public:
    void record(std::int64_t ns);
    std::uint64_t count() const { return count_; }
    // Value at quantile q in [0, 1] (nearest rank, bucket midpoint, capped at the maximum), in ns.
    std::int64_t quantile_ns(double q) const;
    std::int64_t max_ns() const { return max_ns_; }

private:
    static constexpr int kLinear = 64, kPerOctave = 32, kOctaves = 40;
    static constexpr int kBuckets = kLinear + kPerOctave * kOctaves;
    static int bucket_of(std::uint64_t us);
    static double bucket_mid_us(int bucket);
    std::array<std::uint32_t, kBuckets> buckets_{};
    std::uint64_t count_ = 0;
    std::int64_t max_ns_ = 0;
};

// Per line of the stage table (app/stage_table.hpp), by its index.
struct FrameTiming {
    std::array<std::int64_t, kMaxStages> ns{};  // this frame, per stage
    std::array<bool, kMaxStages> ran{};         // stage ran this frame
};

// Why a run ended, for its summary.
enum class StopReason : std::uint8_t { max_frames, end_of_stream, signal, output_error };

class Telemetry {
public:
    void begin_frame() { frame_ = FrameTiming{}; }
    void record(std::size_t stage, std::int64_t ns);
    // The loop's own work on a frame (total less acquire): what the budget is held against.
    void record_work(std::int64_t ns) { work_.record(ns); }
    const FrameTiming& frame() const { return frame_; }
    const LatencyHistogram& stage(std::size_t stage) const { return stages_[stage]; }

    // Event counters.
    std::uint64_t frames = 0;
    std::uint64_t invalid_frames = 0;
    std::uint64_t deadline_misses = 0;
    bool degrade_enabled = false;                    // the frame budget sheds work (degrade.mode)
    std::array<std::uint64_t, 5> degrade_frames{};   // frames at each level (app/frame_budget.hpp)
    std::uint64_t skipped_frames = 0;                // frames the budget skipped (level 4)
    int degrade_level = 0;                           // the last frame's
    std::uint64_t steady_heap_allocations = 0;  // after warm-up
    std::uint64_t warmup_heap_allocations = 0;
    StopReason stop_reason = StopReason::max_frames;
    int stop_signal = 0;                // with StopReason::signal: SIGINT, SIGTERM
    bool views_looked_swapped = false;  // the pair check found the views exchanged
    RoomTally room;                     // what the room stage found, frame by frame

    // Multi-line summary for people (allocates: call at exit only).
    std::string summary(bool heap_counted) const;

private:
    FrameTiming frame_;
    std::array<LatencyHistogram, kMaxStages> stages_{};
    LatencyHistogram work_;
};

// Threads of this process, from /proc/self/status (allocates; at exit only). -1 when unknown.
int process_thread_count();

}  // namespace roomsense::app
