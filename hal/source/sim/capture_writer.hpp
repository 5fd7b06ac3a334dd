// Writes simulated frames as a frame-directory capture (docs/interface.md) with full ground truth:
// left.png, right.png, calib.yaml, depth.png, labels.png, scene.json (the dev set's schema), plus
// depth_right.png and instances.png.
#pragma once

#include "hal/source/sim/sim_camera.hpp"

#include <string>

namespace roomsense::hal::sim {

struct CaptureWriteReport {
    int frames = 0;
    double render_seconds_per_pair = 0;  // mean over the frames, both views
};

// What write_sim_capture does with an `out` directory that is not empty.
enum class ExistingOutput { Refuse, Overwrite };

// frames == 1 writes `out` itself as the frame directory; more write out/000000, out/000001, ...
// Throws std::runtime_error naming the path on I/O failure.
CaptureWriteReport write_sim_capture(const SimCamera& camera, int frames, const std::string& out,
                                     ExistingOutput existing = ExistingOutput::Refuse);

// The scene.json of frame k (left view), from rendered ground truth.
std::string scene_json(const SimCamera& camera, int k, int frames, const GroundTruth& truth, double left_s,
                       double right_s, double gt_s);

}  // namespace roomsense::hal::sim
