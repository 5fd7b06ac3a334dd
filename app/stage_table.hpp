// The stage table: the pipeline as an ordered list (as ArduPilot's scheduler table lists its tasks and
// libcamera's IPA its algorithms). Each line names a stage (its timing_ms key, the summary's and the
// bench's name), its value in the link's Stage enum, its time budget, when it runs, when the frame budget
// sheds it (app/frame_budget.hpp), and how it is built.
// Lines without a builder are the loop's own phases (acquire, emit, total). Nothing lists the stages
// a second time: telemetry, the JSON, the descriptor, the dumps and the link's Status read this table.
#pragma once

#include "algo/core/capacities.hpp"
#include "algo/core/stage.hpp"
#include "app/config.hpp"

#include <roomsense.pb.h>

#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <string_view>

namespace roomsense::app {

struct StageEntry {
    const char* name;
    roomsense_v1_Stage wire;         // append-only in the .proto; STAGE_UNSPECIFIED: not in Status
    std::int32_t budget_us;          // recorded for now (the frame budget acts on budget_ms)
    bool (*enabled)(const Config&);  // nullptr: always
    bool (*shed)(const algo::Degradation&);  // not run on a frame the budget degrades so; nullptr: never shed
    std::unique_ptr<algo::Stage> (*make)(const Config&, algo::StageSetup&, algo::Arena&);  // nullptr: a loop phase
};

std::span<const StageEntry> stage_table();

// Index of a line by name; the table's size when there is none.
std::size_t stage_index(std::string_view name);

using algo::kMaxStages;  // room for the table's lines in fixed arrays (algo/core/capacities.hpp)

}  // namespace roomsense::app
