#include "app/frame_loop.hpp"

#include "app/dump_views.hpp"

#include "app/heap_counter.hpp"
#include "app/json_line.hpp"
#include "app/signals.hpp"
#include "hal/clock.hpp"

#include <opencv2/imgproc.hpp>

#include <cerrno>
#include <cstring>
#include <string>

namespace roomsense::app {
namespace {

// One CONTRACT.md JSON line. `timing_ms` lists the stages that ran for this frame; `total` runs from
// the start of acquire to the end of the last stage (emitting this very line is counted under
// `emit` in the summary, not here).
void format_frame(JsonLine& line, std::uint64_t index, const hal::StereoFrame& frame, const FrameResult& result,
                  const Telemetry& telemetry, const LoopOptions& options, bool deadline_miss, std::int64_t work_ns,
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
        if (result.pair_check.checked) {  // the frame that decided whether the views are exchanged
            line.field("swapped_matched_fraction", result.pair_check.swapped_matched_fraction, 4);
            line.field("views_look_swapped", result.pair_check.looks_swapped);
        }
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
            line.field("reflectance_fraction", result.reflectance_stats.reflectance_fraction, 3);
            line.field("colour", result.reflectance_stats.colour);
            line.field("regions", static_cast<std::int64_t>(result.segment_stats.regions));
            line.field("wall_regions", static_cast<std::int64_t>(result.wall_regions));
            line.field("wall_fraction", result.wall_fraction, 4);
            line.end_object();
        }
    }
    line.field("work_ms", static_cast<double>(work_ns) / 1e6, 3);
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

// The colourised views of the dumps that hold numbers (app/dump_views.hpp).
bool write_views(hal::ImageWriter& dump, std::uint64_t index, const FrameResult& result, std::string& error) {
    const cv::Mat no_disparity = result.disparity <= 0, none_filtered = result.disparity_filtered <= 0;
    cv::Mat disparity_px, filtered_px;
    result.disparity.convertTo(disparity_px, CV_32F, 1.0 / algo::kDisparityScale);
    result.disparity_filtered.convertTo(filtered_px, CV_32F, 1.0 / algo::kDisparityScale);
    if (!dump.write_frame_image(index, "disparity_view.png",
                                scaled_view(disparity_px, no_disparity, 0, view_top(disparity_px, no_disparity, 1.0), "px"),
                                error) ||
        !dump.write_frame_image(index, "disparity_filtered_view.png",
                                scaled_view(filtered_px, none_filtered, 0, view_top(filtered_px, none_filtered, 1.0), "px"),
                                error))
        return false;
    if (result.diffused) {
        const cv::Mat no_depth = result.depth_dense_mm == 0;
        cv::Mat depth_m;
        result.depth_dense_mm.convertTo(depth_m, CV_32F, 1e-3);
        const double top_m = view_top(depth_m, no_depth, 1.0);
        if (!dump.write_frame_image(index, "depth_dense_view.png", scaled_view(depth_m, no_depth, 0, top_m, "m"), error))
            return false;
    }
    if (result.segmented && !dump.write_frame_image(index, "regions_view.png", label_view(result.regions), error))
        return false;
    return true;
}

// Writes the frame's intermediate images; false with `error` set when one cannot be written.
bool dump_frame(hal::ImageWriter& dump, std::uint64_t index, const FrameResult& result, std::string& error) {
    if (!result.valid) return true;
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
        return false;
    return write_views(dump, index, result, error);
}

// Rate-limited notes on stderr for people watching a run: each invalid frame's reason (at most one a
// second, the rest counted), and on a terminal a progress line every few seconds. fprintf to the
// unbuffered stderr takes no heap memory.
class RunNotes {
public:
    explicit RunNotes(bool progress) : progress_(progress) {}

    void invalid_frame(std::int64_t now_ns, std::uint64_t index, const char* reason) {
        if (now_ns - last_reason_ns_ < kReasonEveryNs && last_reason_ns_ != 0) {
            ++suppressed_;
            return;
        }
        if (suppressed_ > 0)
            std::fprintf(stderr, "roomsense: (%llu more invalid frames not shown)\n",
                         static_cast<unsigned long long>(suppressed_));
        std::fprintf(stderr, "roomsense: frame %llu invalid: %s\n", static_cast<unsigned long long>(index), reason);
        suppressed_ = 0;
        last_reason_ns_ = now_ns;
    }

    void tick(std::int64_t now_ns, std::int64_t start_ns, const Telemetry& t) {
        if (!progress_ || now_ns - last_progress_ns_ < kProgressEveryNs) return;
        if (last_progress_ns_ == 0) {
            last_progress_ns_ = now_ns;
            return;
        }
        last_progress_ns_ = now_ns;
        const double seconds = static_cast<double>(now_ns - start_ns) / 1e9;
        std::fprintf(stderr, "roomsense: %llu frames in %.0f s (%.1f fps), %llu invalid, %llu deadline misses\n",
                     static_cast<unsigned long long>(t.frames), seconds, static_cast<double>(t.frames) / seconds,
                     static_cast<unsigned long long>(t.invalid_frames), static_cast<unsigned long long>(t.deadline_misses));
    }

    void finish() const {
        if (suppressed_ > 0)
            std::fprintf(stderr, "roomsense: (%llu more invalid frames not shown)\n",
                         static_cast<unsigned long long>(suppressed_));
    }

private:
    static constexpr std::int64_t kReasonEveryNs = 1'000'000'000, kProgressEveryNs = 5'000'000'000;
    bool progress_;
    std::int64_t last_reason_ns_ = 0, last_progress_ns_ = 0;
    std::uint64_t suppressed_ = 0;
};

// Once per run, the first time the pipeline's check finds the views exchanged.
void warn_swapped(const FrameResult& result) {
    std::fprintf(stderr,
                 "roomsense: warning: the stereo views look exchanged: %.1f %% of pixels match as given, %.1f %% with "
                 "left and right swapped; check that cam0 (left.png) is the left camera and the sign of the "
                 "calibration's T\n",
                 100.0 * result.pair_check.matched_fraction, 100.0 * result.pair_check.swapped_matched_fraction);
}

}  // namespace

void run_frame_loop(hal::StereoSource& source, Pipeline& pipeline, const LoopOptions& options, LoopOutputs& outputs,
                    Telemetry& telemetry) {
    hal::StereoFrame frame;
    static JsonLine line;  // 8 KiB: kept off the stack, allocated once with the program
    std::uint64_t heap_mark = heap_allocation_count();
    const std::int64_t loop_start_ns = hal::monotonic_ns();
    std::uint64_t source_drops = 0, last_sequence = 0;
    RunNotes notes(outputs.progress);
    bool swap_warned = false;
    static std::string dump_error;  // reserved once: a failing dump is reported without a new allocation
    dump_error.reserve(512);
    telemetry.stop_reason = StopReason::max_frames;

    for (std::uint64_t index = 0;; ++index) {
        if (stop_requested()) {
            telemetry.stop_reason = StopReason::signal;
            telemetry.stop_signal = stop_signal();
            break;
        }
        if (options.max_frames != 0 && index >= options.max_frames) break;
        telemetry.begin_frame();
        const std::int64_t start_ns = hal::monotonic_ns();
        if (source.next(frame) == hal::NextResult::EndOfStream) {
            telemetry.stop_reason = StopReason::end_of_stream;
            break;
        }
        const std::int64_t acquire_ns = hal::monotonic_ns() - start_ns;
        telemetry.record(Stage::acquire, acquire_ns);

        const FrameResult& result = pipeline.process(frame, telemetry);

        const std::int64_t total_ns = hal::monotonic_ns() - start_ns;
        telemetry.record(Stage::total, total_ns);
        // The budget is the loop's own work: the wait for a frame (a camera's period, a renderer) is not.
        const std::int64_t work_ns = total_ns - acquire_ns;
        telemetry.record_work(work_ns);
        const bool deadline_miss = static_cast<double>(work_ns) / 1e6 > options.budget_ms;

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
        if (!result.valid) notes.invalid_frame(emit_start_ns, index, result.reason);
        if (result.pair_check.looks_swapped && !swap_warned) {
            warn_swapped(result);
            swap_warned = true;
        }
        if (outputs.json != nullptr) {
            format_frame(line, index, frame, result, telemetry, options, deadline_miss, work_ns, heap_frame);
            if (std::fwrite(line.data(), 1, line.size(), outputs.json) != line.size() || std::fflush(outputs.json) != 0) {
                std::snprintf(outputs.error, sizeof outputs.error, "--json %s: write failed at frame %llu: %s",
                              outputs.json_name, static_cast<unsigned long long>(index), std::strerror(errno));
                telemetry.stop_reason = StopReason::output_error;
                break;
            }
        }
        if (outputs.dump != nullptr && !dump_frame(*outputs.dump, index, result, dump_error)) {
            std::snprintf(outputs.error, sizeof outputs.error, "--dump: %s", dump_error.c_str());
            telemetry.stop_reason = StopReason::output_error;
            break;
        }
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
        const std::int64_t end_ns = hal::monotonic_ns();
        telemetry.record(Stage::emit, end_ns - emit_start_ns);
        notes.tick(end_ns, loop_start_ns, telemetry);
    }
    notes.finish();
    if (swap_warned) telemetry.views_looked_swapped = true;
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
