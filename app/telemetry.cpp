#include "app/telemetry.hpp"

#include <bit>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <fstream>

namespace roomsense::app {

int LatencyHistogram::bucket_of(std::uint64_t us) {
    if (us < kLinear) return static_cast<int>(us);
    // us >= 64: top bit at position p >= 6; keep the 5 bits below it as the sub-bucket.
    const int p = static_cast<int>(std::bit_width(us)) - 1;
    const int shift = p - 5;
    const int octave = p - 6;
    if (octave >= kOctaves) return kBuckets - 1;
    const int sub = static_cast<int>((us >> shift) & (kPerOctave - 1));
    return kLinear + octave * kPerOctave + sub;
}

double LatencyHistogram::bucket_mid_us(int bucket) {
    if (bucket < kLinear) return bucket;
    const int octave = (bucket - kLinear) / kPerOctave;
    const int sub = (bucket - kLinear) % kPerOctave;
    const int shift = octave + 1;
    const double lo = static_cast<double>((static_cast<std::uint64_t>(kPerOctave + sub)) << shift);
    const double width = static_cast<double>(std::uint64_t{1} << shift);
    return lo + width / 2.0;
}

void LatencyHistogram::record(std::int64_t ns) {
    if (ns < 0) ns = 0;
    ++buckets_[static_cast<std::size_t>(bucket_of(static_cast<std::uint64_t>(ns) / 1000))];
    ++count_;
    if (ns > max_ns_) max_ns_ = ns;
}

std::int64_t LatencyHistogram::quantile_ns(double q) const {
    if (count_ == 0) return 0;
    const auto rank = static_cast<std::uint64_t>(std::ceil(q * static_cast<double>(count_)));
    std::uint64_t seen = 0;
    for (int b = 0; b < kBuckets; ++b) {
        seen += buckets_[static_cast<std::size_t>(b)];
        if (seen >= (rank == 0 ? 1 : rank)) {
            const auto mid_ns = static_cast<std::int64_t>(bucket_mid_us(b) * 1000.0);
            return mid_ns < max_ns_ ? mid_ns : max_ns_;
        }
    }
    return max_ns_;
}

void Telemetry::record(std::size_t i, std::int64_t ns) {
    frame_.ns[i] = ns;
    frame_.ran[i] = true;
    stages_[i].record(ns);
}

std::string Telemetry::summary(bool heap_counted) const {
    std::string out;
    char line[256];
    std::snprintf(line, sizeof line, "roomsense: %llu frames, %llu invalid, %llu deadline misses\n",
                  static_cast<unsigned long long>(frames), static_cast<unsigned long long>(invalid_frames),
                  static_cast<unsigned long long>(deadline_misses));
    out += line;
    switch (stop_reason) {
        case StopReason::signal:
            std::snprintf(line, sizeof line, "roomsense: stopped by %s\n",
                          stop_signal == SIGTERM ? "SIGTERM" : "SIGINT");
            out += line;
            break;
        case StopReason::output_error: out += "roomsense: stopped: an output could not be written (below)\n"; break;
        case StopReason::end_of_stream: out += "roomsense: the source ended\n"; break;
        case StopReason::max_frames: break;
    }
    if (degrade_enabled) {
        std::snprintf(line, sizeof line,
                      "roomsense: degrade: frames at level 0: %llu, 1: %llu, 2: %llu, 3: %llu, 4: %llu; %llu skipped\n",
                      static_cast<unsigned long long>(degrade_frames[0]), static_cast<unsigned long long>(degrade_frames[1]),
                      static_cast<unsigned long long>(degrade_frames[2]), static_cast<unsigned long long>(degrade_frames[3]),
                      static_cast<unsigned long long>(degrade_frames[4]), static_cast<unsigned long long>(skipped_frames));
        out += line;
    }
    if (views_looked_swapped) out += "roomsense: warning: the stereo views looked exchanged (see above)\n";
    out += room.summary();
    out += "roomsense: stage        p50 ms    p99 ms    max ms   frames\n";
    const auto table = stage_table();
    for (std::size_t i = 0; i < table.size(); ++i) {
        const auto& h = stages_[i];
        if (h.count() == 0) continue;
        std::snprintf(line, sizeof line, "roomsense: %-10s %9.3f %9.3f %9.3f %8llu\n", table[i].name,
                      static_cast<double>(h.quantile_ns(0.5)) / 1e6, static_cast<double>(h.quantile_ns(0.99)) / 1e6,
                      static_cast<double>(h.max_ns()) / 1e6, static_cast<unsigned long long>(h.count()));
        out += line;
    }
    if (work_.count() > 0) {  // the budget's figure: total less the wait for the frame
        std::snprintf(line, sizeof line,
                      "roomsense: %-10s %9.3f %9.3f %9.3f %8llu  (total less acquire, held against budget_ms)\n",
                      "work", static_cast<double>(work_.quantile_ns(0.5)) / 1e6,
                      static_cast<double>(work_.quantile_ns(0.99)) / 1e6, static_cast<double>(work_.max_ns()) / 1e6,
                      static_cast<unsigned long long>(work_.count()));
        out += line;
    }
    if (heap_counted) {
        std::snprintf(line, sizeof line,
                      "roomsense: heap allocations: %llu during warm-up, %llu after (steady state)\n",
                      static_cast<unsigned long long>(warmup_heap_allocations),
                      static_cast<unsigned long long>(steady_heap_allocations));
    } else {
        std::snprintf(line, sizeof line, "roomsense: heap allocations: not counted in this build\n");
    }
    out += line;
    std::snprintf(line, sizeof line, "roomsense: threads: %d\n", process_thread_count());
    out += line;
    return out;
}

int process_thread_count() {
    std::ifstream in("/proc/self/status");
    std::string key;
    while (in >> key) {
        if (key == "Threads:") {
            int n = -1;
            in >> n;
            return n;
        }
        in.ignore(4096, '\n');
    }
    return -1;
}

}  // namespace roomsense::app
