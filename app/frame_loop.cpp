#include "app/frame_loop.hpp"

#include "app/heap_counter.hpp"
#include "app/json_line.hpp"
#include "app/signals.hpp"
#include "hal/clock.hpp"

#include <string>

namespace roomsense::app {
namespace {

// One CONTRACT.md JSON line. `timing_ms` lists the stages that ran for this frame; `total` runs from
// the start of acquire to the end of the last stage (emitting this very line is counted under
// `emit` in the summary, not here).
void format_frame(JsonLine& line, std::uint64_t index, const hal::StereoFrame& frame, const FrameResult& result,
                  const Telemetry& telemetry, const LoopOptions& options, bool deadline_miss,
                  std::uint64_t heap_allocations) {
    line.clear();
    line.begin_object();
    line.field("frame", index);
    line.field("t_ns", static_cast<std::int64_t>(frame.t_ns));
    line.field("sequence", static_cast<std::uint64_t>(frame.sequence));
    line.field("skew_ns", static_cast<std::int64_t>(frame.skew_ns));
    line.field("valid", result.valid);
    if (!result.valid) line.field("reason", result.reason);
    line.begin_object("timing_ms");
    const FrameTiming& timing = telemetry.frame();
    for (std::size_t i = 0; i < kStageCount; ++i)
        if (timing.ran[i]) line.field(stage_name(static_cast<Stage>(i)), static_cast<double>(timing.ns[i]) / 1e6, 3);
    line.end_object();
    if (result.valid) {
        // What the depth stages found: shares of the image with a disparity, before and after the filter,
        // and after the diffusion.
        const double pixels = static_cast<double>(result.disparity.total());
        line.begin_object("depth");
        line.field("matched_fraction", result.disparity_pixels / pixels, 4);
        line.field("filtered_fraction", result.filtered_pixels / pixels, 4);
        line.field("filter_iterations", static_cast<std::int64_t>(result.filter_stats.iterations));
        if (result.diffused) {
            // The diffusion: share of the image with a dense estimate, and how far its solve got.
            line.field("dense_fraction", result.diffusion_stats.solved_pixels / pixels, 4);
            line.field("dense_confident_fraction", result.diffusion_stats.confident_pixels / pixels, 4);
            line.field("diffusion_residual_px", result.diffusion_stats.max_residual_px, 4);
            line.field("diffusion_converged", result.diffusion_stats.converged);
            line.field("diffusion_regions", static_cast<std::int64_t>(result.region_stats.regions));
        }
        line.end_object();
        if (result.segmented) {
            // The colour-image stages: regions of the 2D segmentation and the wall-like share.
            line.begin_object("walls");
            line.field("regions", static_cast<std::int64_t>(result.segment_stats.regions));
            line.field("wall_regions", static_cast<std::int64_t>(result.wall_regions));
            line.field("wall_fraction", result.wall_fraction, 4);
            line.field("reflectance_fraction", result.reflectance_stats.reflectance_fraction, 3);
            line.field("colour", result.reflectance_stats.colour);
            line.end_object();
        }
    }
    line.field("budget_ms", options.budget_ms, 1);
    line.field("deadline_miss", deadline_miss);
    if (heap_counting_enabled()) line.field("heap_allocs", heap_allocations);
    else line.null_field("heap_allocs");
    line.end_object();
    line.end_line();
    if (line.overflow()) {  // cannot happen with today's fields; never emit a cut line
        line.clear();
        line.begin_object();
        line.field("frame", index);
        line.field("valid", false);
        line.field("reason", "per-frame JSON line exceeded its 8 KiB buffer");
        line.end_object();
        line.end_line();
    }
}

void dump_frame(hal::ImageWriter& dump, std::uint64_t index, const FrameResult& result) {
    if (!result.valid) return;
    std::string error;
    // disparity PNGs: 16-bit, x16 (OpenCV's fixed point), 0 = invalid (CONTRACT.md). Valid values are > 0.
    cv::Mat raw, filtered;
    result.disparity.convertTo(raw, CV_16U);
    result.disparity_filtered.convertTo(filtered, CV_16U);
    if (!dump.write_frame_image(index, "rectified_left.png", result.rectified_left, error) ||
        !dump.write_frame_image(index, "rectified_right.png", result.rectified_right_gray, error) ||
        !dump.write_frame_image(index, "disparity.png", raw, error) ||
        !dump.write_frame_image(index, "disparity_filtered.png", filtered, error) ||
        (result.diffused && !dump.write_frame_image(index, "depth_dense.png", result.depth_dense_mm, error)) ||
        (result.diffused && !dump.write_frame_image(index, "depth_confidence.png", result.depth_confidence, error)) ||
        (result.segmented && !dump.write_frame_image(index, "regions.png", result.regions, error)) ||
        (result.segmented && !dump.write_frame_image(index, "wall_mask.png", result.wall_mask, error)))
        std::fprintf(stderr, "roomsense: --dump: %s\n", error.c_str());
}

}  // namespace

void run_frame_loop(hal::StereoSource& source, Pipeline& pipeline, const LoopOptions& options, LoopOutputs& outputs,
                    Telemetry& telemetry) {
    hal::StereoFrame frame;
    static JsonLine line;  // 8 KiB: kept off the stack, allocated once with the program
    std::uint64_t heap_mark = heap_allocation_count();
    const std::int64_t loop_start_ns = hal::monotonic_ns();
    std::uint64_t source_drops = 0, last_sequence = 0;

    for (std::uint64_t index = 0; !stop_requested() && (options.max_frames == 0 || index < options.max_frames);
         ++index) {
        telemetry.begin_frame();
        const std::int64_t start_ns = hal::monotonic_ns();
        if (source.next(frame) == hal::NextResult::EndOfStream) break;
        telemetry.record(Stage::acquire, hal::monotonic_ns() - start_ns);

        const FrameResult& result = pipeline.process(frame, telemetry);

        const std::int64_t total_ns = hal::monotonic_ns() - start_ns;
        telemetry.record(Stage::total, total_ns);
        const bool deadline_miss = static_cast<double>(total_ns) / 1e6 > options.budget_ms;

        // Allocations since the previous line was formatted: this frame's work and the last emit.
        const std::uint64_t heap_now = heap_allocation_count();
        const std::uint64_t heap_frame = heap_now - heap_mark;
        heap_mark = heap_now;
        (index < static_cast<std::uint64_t>(options.warmup_frames) ? telemetry.warmup_heap_allocations
                                                                    : telemetry.steady_heap_allocations) += heap_frame;
        ++telemetry.frames;
        if (!result.valid) ++telemetry.invalid_frames;
        if (deadline_miss) ++telemetry.deadline_misses;

        const std::int64_t emit_start_ns = hal::monotonic_ns();
        if (outputs.json != nullptr) {
            format_frame(line, index, frame, result, telemetry, options, deadline_miss, heap_frame);
            std::fwrite(line.data(), 1, line.size(), outputs.json);
            std::fflush(outputs.json);
        }
        if (outputs.dump != nullptr) dump_frame(*outputs.dump, index, result);
        // Frames the source skipped: gaps in its own numbering.
        const bool gap = index > 0 && frame.sequence > last_sequence + 1;
        if (gap) source_drops += frame.sequence - last_sequence - 1;
        last_sequence = frame.sequence;
        if (outputs.link != nullptr) {
            link::FrameFacts facts;
            facts.frame = index;
            facts.deadline_miss = deadline_miss;
            facts.source_gap = gap;
            facts.total_ns = total_ns;
            facts.emit_ns = hal::monotonic_ns();
            outputs.link->frame(frame, result, facts, telemetry, source_drops, facts.emit_ns - loop_start_ns);
        }
        telemetry.record(Stage::emit, hal::monotonic_ns() - emit_start_ns);
    }
    if (outputs.link != nullptr) {  // the closing Status, then what the reader still takes
        const std::int64_t now = hal::monotonic_ns();
        outputs.link->status(telemetry, source_drops, now - loop_start_ns, now);
        outputs.link->link().drain(200);
    }
    // The last frame's emit.
    const std::uint64_t tail = heap_allocation_count() - heap_mark;
    (telemetry.frames > static_cast<std::uint64_t>(options.warmup_frames) ? telemetry.steady_heap_allocations
                                                                            : telemetry.warmup_heap_allocations) += tail;
}

}  // namespace roomsense::app
