// 'roomsense bench': speed of the pipeline's stages beside the peers they are compared against, in one
// run, one thread, on a simulated room (Google Benchmark; docs/interface.md, "Bench").
#pragma once

#include "app/config.hpp"

#include <opencv2/core.hpp>

#include <string>
#include <vector>

namespace roomsense::app {

const std::vector<std::string>& bench_stages();

// Runs the rows of `stages` (all when empty) at each size; prints a table or JSON lines. Throws
// std::invalid_argument for an unknown stage.
int run_bench(const Config& cfg, const std::vector<std::string>& stages, const std::vector<cv::Size>& sizes, bool json,
              int repetitions);

}  // namespace roomsense::app
