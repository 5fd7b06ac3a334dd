// Pipeline: the stage table's stages (app/stage_table.hpp) built once from the config and the camera
// geometry, each claiming its memory from the one arena, and run in the table's order on every valid
// frame over a typed frame context (algo/core/frame_context.hpp). A stage that is not enabled is not
// built. The outputs of a frame (JSON fields, dump images, descriptor facts) are the stages' own.
#pragma once

#include "algo/core/arena.hpp"
#include "algo/core/frame_context.hpp"
#include "algo/core/stage.hpp"
#include "app/config.hpp"
#include "app/stage_table.hpp"
#include "app/telemetry.hpp"
#include "hal/calibration/calibration.hpp"
#include "hal/stereo_source.hpp"

#include <opencv2/core.hpp>

#include <array>
#include <memory>

namespace roomsense::app {

using algo::FrameContext;

algo::StereoRig to_rig(const hal::StereoCalibration& calib);

class Pipeline {
public:
    // Throws algo::ArenaExhausted (memory budget) or std::invalid_argument (unsupported image type, a
    // calibration of another size than the frames).
    Pipeline(const Config& cfg, const hal::StereoCalibration& calib, cv::Size frame_size, int left_type,
             int right_type);

    // Runs every built stage on one frame, each timed into `telemetry` under its table index, but those
    // the `degradation` sheds (the table's "shed when"); an invalid frame is passed through with its
    // reason. The context stays valid until the next call.
    const FrameContext& process(const hal::StereoFrame& frame, Telemetry& telemetry,
                                const algo::Degradation& degradation = {});
    // A frame the frame budget skips: not processed, invalid with `reason`.
    const FrameContext& skip(const char* reason);

    // The last frame's outputs, stage by stage in the table's order (a valid frame's only).
    void fields(algo::FieldSink& sink) const;
    void images(algo::ImageSink& sink) const;
    algo::DescriptorFacts facts() const;

    const algo::RectifiedGeometry& geometry() const { return setup_.geometry; }
    cv::Size frame_size() const { return setup_.frame_size; }
    const algo::Arena& arena() const { return arena_; }

private:
    algo::Arena arena_;
    int scratch_fill_ = -1;  // memory.scratch_fill
    algo::StageSetup setup_;
    std::array<std::unique_ptr<algo::Stage>, kMaxStages> stages_;  // by table index; empty: a loop phase or disabled
    std::array<bool, kMaxStages> ran_{};                             // on the last frame
    FrameContext frame_;
};

}  // namespace roomsense::app
