// The frame loop: acquire -> pipeline -> emit, one frame at a time, on one thread.
#pragma once

#include "app/frame_budget.hpp"
#include "app/link/descriptor.hpp"
#include "app/pipeline.hpp"
#include "app/telemetry.hpp"
#include "hal/io/image_writer.hpp"
#include "hal/stereo_source.hpp"

#include <cstdint>
#include <cstdio>

namespace roomsense::app {

struct LoopOptions {
    std::uint64_t max_frames = 0;  // 0 = until the source ends or a stop signal
    double budget_ms = 100;
    FrameBudgetOptions degrade;  // its budget_ms is budget_ms
    int warmup_frames = 3;  // frames whose heap allocations are not held against the steady state
};

struct LoopOutputs {
    std::FILE* json = nullptr;         // per-frame JSON lines (docs/interface.md), or none
    const char* json_name = "";        // its name in messages
    hal::ImageWriter* dump = nullptr;  // intermediate images, or none
    hal::ImageWriter* labels = nullptr;  // each frame's pixel classes (all 0 for an invalid frame), or none
    link::LinkWriter* link = nullptr;  // the descriptor link, or none
    bool progress = false;             // a progress line on stderr every few seconds (for a terminal)
    char error[512] = {};              // set when an output could not be written: the run stopped there
};

// Runs until the source ends, max_frames, SIGINT/SIGTERM, or a write to --json, --dump or --labels fails (then
// outputs.error says which and why). Counts into `telemetry`.
void run_frame_loop(hal::StereoSource& source, Pipeline& pipeline, const LoopOptions& options, LoopOutputs& outputs,
                    Telemetry& telemetry);

}  // namespace roomsense::app
