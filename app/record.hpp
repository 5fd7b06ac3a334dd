// 'roomsense record': from the config's source (a camera, the simulator, a replay) to an ASL capture
// that 'roomsense replay' plays back as the loop saw it.
#pragma once

#include "app/config.hpp"

#include <cstdint>
#include <string>

namespace roomsense::app {

// Records up to `frames` pairs (0 = until the source ends or SIGINT/SIGTERM) into `out`; 0, or
// 1 when a write failed. Start-up problems throw as Session does.
int run_record(const Config& cfg, const std::string& out, std::uint64_t frames);

}  // namespace roomsense::app
