#include "app/frame_loop.hpp"

#include "app/dump_views.hpp"

#include "app/heap_counter.hpp"
#include "app/json_line.hpp"
#include "app/room_views.hpp"
#include "app/signals.hpp"
#include "hal/clock.hpp"

#include <opencv2/imgproc.hpp>

#include <array>
#include <cerrno>
#include <cstring>
#include <string>

namespace roomsense::app {
namespace {

// The stages' JSON fields, each object gathered apart (a stage adds to an object that an earlier
// stage began) and written in the order the objects first appeared. Fixed buffers: no allocation.
class JsonFields final : public algo::FieldSink {
public:
    void clear() { count_ = 0, current_ = nullptr, depth_ = 0, skipped_ = 0; }
    void object(const char* name) override {
        skipped_ = 0;
        while (depth_ > 0) end();  // a stage that left a nesting open: closed, never a broken line
        for (int i = 0; i < count_; ++i)
            if (std::strcmp(names_[i], name) == 0) {
                current_ = &parts_[i];
                return;
            }
        if (count_ == kObjects) {  // more objects than room: a bug in a stage, never a cut line
            current_ = nullptr;
            return;
        }
        names_[count_] = name;
        current_ = &parts_[count_++];
        current_->clear();
        current_->begin_object();
    }
    void number(const char* key, double value, int decimals) override {
        if (current_ != nullptr) current_->field(key, value, decimals);
    }
    void count(const char* key, std::int64_t value) override {
        if (current_ != nullptr) current_->field(key, value);
    }
    void flag(const char* key, bool value) override {
        if (current_ != nullptr) current_->field(key, value);
    }
    void text(const char* key, const char* value) override {
        if (current_ != nullptr) current_->field(key, value);
    }
    void null(const char* key) override {
        if (current_ != nullptr) current_->null_field(key);
    }
    void numbers(const char* key, const double* values, int n, int decimals) override {
        if (current_ != nullptr) current_->numbers(key, values, n, decimals);
    }
    void begin_object(const char* key) override { nest(key, '}'); }
    void begin_array(const char* key) override { nest(key, ']'); }
    void begin_element() override {
        if (current_ == nullptr) return;
        if (depth_ == kDepth) {  // deeper than a stage needs: left out, and its end() too
            ++skipped_;
            return;
        }
        current_->begin_object();
        closers_[depth_++] = '}';
    }
    void end() override {
        if (skipped_ > 0) {
            --skipped_;
            return;
        }
        if (current_ == nullptr || depth_ == 0) return;
        if (closers_[--depth_] == ']') current_->end_array();
        else
            current_->end_object();
    }
    void write_to(JsonLine& line) {
        skipped_ = 0;
        while (depth_ > 0) end();
        for (int i = 0; i < count_; ++i) line.embed_object(names_[i], parts_[i]);
    }

private:
    void nest(const char* key, char closer) {
        if (current_ == nullptr) return;
        if (depth_ == kDepth) {
            ++skipped_;
            return;
        }
        if (closer == ']') current_->begin_array(key);
        else
            current_->begin_object(key);
        closers_[depth_++] = closer;
    }
    static constexpr int kDepth = 8;
    std::array<char, kDepth> closers_{};
    int depth_ = 0, skipped_ = 0;
    static constexpr int kObjects = 8;
    std::array<const char*, kObjects> names_{};
    std::array<JsonLine, kObjects> parts_{};
    int count_ = 0;
    JsonLine* current_ = nullptr;
};

// One per-frame JSON line (docs/interface.md). `timing_ms` lists the stages that ran for this frame; `total` runs from
// the start of acquire to the end of the last stage (emitting this very line is counted under
// `emit` in the summary, not here).
void format_frame(JsonLine& line, JsonFields& stage_fields, std::uint64_t index, const hal::StereoFrame& frame,
                  const Pipeline& pipeline, const FrameContext& result, const Telemetry& telemetry,
                  const LoopOptions& options, bool deadline_miss, std::int64_t work_ns,
                  std::uint64_t heap_allocations) {
    line.clear();
    line.begin_object();
    line.field("frame", index);
    line.field("t_ns", static_cast<std::int64_t>(frame.t_ns));
    line.field("sequence", static_cast<std::uint64_t>(frame.sequence));
    line.field("skew_ns", static_cast<std::int64_t>(frame.skew_ns));
    line.field("valid", result.valid);
    if (!result.valid) line.field("reason", result.reason);
    if (frame.stalled) line.field("source_stalled", true);
    line.begin_object("timing_ms");
    const FrameTiming& timing = telemetry.frame();
    const auto table = stage_table();
    for (std::size_t i = 0; i < table.size(); ++i)
        if (timing.ran[i]) line.field(table[i].name, static_cast<double>(timing.ns[i]) / 1e6, 3);
    line.end_object();
    // What the stages found, each stage's own fields (e.g. "depth": the shares of the image with a
    // disparity and a dense estimate; "walls": regions and the wall-like share).
    stage_fields.clear();
    pipeline.fields(stage_fields);
    stage_fields.write_to(line);
    line.field("work_ms", static_cast<double>(work_ns) / 1e6, 3);
    line.field("budget_ms", options.budget_ms, 1);
    line.field("deadline_miss", deadline_miss);
    line.field("degrade", static_cast<std::int64_t>(telemetry.degrade_level));
    if (heap_counting_enabled()) line.field("heap_allocs", heap_allocations);
    else
        line.null_field("heap_allocs");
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

// The --dump images of the stages, each written as its kind asks, with a colourised view beside the
// ones that hold numbers (app/dump_views.hpp). Dump-only: PNG writing allocates anyway.
class DumpImages final : public algo::ImageSink {
public:
    DumpImages(hal::ImageWriter& dump, std::uint64_t index, std::string& error)
        : dump_(dump), index_(index), error_(error) {}

    void image(const char* file, const cv::Mat& image, algo::ImageKind kind) override {
        if (failed_) return;
        using algo::ImageKind;
        switch (kind) {
            case ImageKind::disparity_x16: {  // 16-bit, x16, 0 = none (docs/interface.md); valid values are > 0
                cv::Mat raw, px;
                image.convertTo(raw, CV_16U);
                const cv::Mat none = image <= 0;
                image.convertTo(px, CV_32F, 1.0 / algo::kDisparityScale);
                write(file, raw) && write_view(file, scaled_view(px, none, 0, view_top(px, none, 1.0), "px"));
                break;
            }
            case ImageKind::depth_mm: {
                cv::Mat depth_m;
                const cv::Mat none = image == 0;
                image.convertTo(depth_m, CV_32F, 1e-3);
                write(file, image) &&
                    write_view(file, scaled_view(depth_m, none, 0, view_top(depth_m, none, 1.0), "m"));
                break;
            }
            case ImageKind::region_ids: write(file, image) && write_view(file, label_view(image)); break;
            case ImageKind::labels: write(file, image) && write_view(file, class_view(image)); break;
            case ImageKind::classes: write(file, image) && write_view(file, edge_class_view(image)); break;
            case ImageKind::picture:
            case ImageKind::mask: write(file, image); break;
        }
    }
    bool failed() const { return failed_; }

private:
    bool write(const char* file, const cv::Mat& image) {
        failed_ = !dump_.write_frame_image(index_, file, image, error_);
        return !failed_;
    }
    bool write_view(const char* file, const cv::Mat& view) {  // "disparity.png" -> "disparity_view.png"
        std::string name(file);
        name.insert(name.size() - 4, "_view");
        return write(name.c_str(), view);
    }
    hal::ImageWriter& dump_;
    std::uint64_t index_;
    std::string& error_;
    bool failed_ = false;
};

// Writes the frame's intermediate images, then, where the room stage ran, the drawings of its model
// (app/room_views.hpp); false with `error` set when one cannot be written.
bool dump_frame(hal::ImageWriter& dump, std::uint64_t index, const Pipeline& pipeline, const FrameContext& result,
                std::string& error) {
    DumpImages images(dump, index, error);
    pipeline.images(images);
    if (images.failed()) return false;
    if (!result.valid || !result.room_built) return true;
    return dump.write_frame_image(index, "overlay.png", room_overlay(result, pipeline.geometry()), error) &&
           dump.write_frame_image(index, "topview.png", room_topview(result, pipeline.geometry()), error);
}

// The frame's pixel classes as DIR/<frame>.png; a frame without them (invalid, or no room stage ran)
// gets all 0 (unknown), so that every frame has its file.
bool write_labels(hal::ImageWriter& writer, std::uint64_t index, const Pipeline& pipeline, const FrameContext& result,
                  std::string& error) {
    if (result.valid && result.room_built) {
        if (result.labels.size() == pipeline.frame_size()) return writer.write_indexed(index, result.labels, error);
        // Processed at another size (rectify.output_*): one class per camera pixel, as the format says.
        static cv::Mat scaled;
        cv::resize(result.labels, scaled, pipeline.frame_size(), 0, 0, cv::INTER_NEAREST);
        return writer.write_indexed(index, scaled, error);
    }
    static cv::Mat unknown;
    if (unknown.size() != pipeline.frame_size()) unknown = cv::Mat::zeros(pipeline.frame_size(), CV_8UC1);
    return writer.write_indexed(index, unknown, error);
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
                     static_cast<unsigned long long>(t.invalid_frames),
                     static_cast<unsigned long long>(t.deadline_misses));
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
void warn_swapped(const FrameContext& result) {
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
    static JsonFields stage_fields;
    static const std::size_t kAcquire = stage_index("acquire"), kEmit = stage_index("emit"),
                             kTotal = stage_index("total");
    std::uint64_t heap_mark = heap_allocation_count();
    const std::int64_t loop_start_ns = hal::monotonic_ns();
    std::uint64_t source_drops = 0, last_sequence = 0;
    RunNotes notes(outputs.progress);
    bool swap_warned = false;
    static std::string dump_error;  // reserved once: a failing dump is reported without a new allocation
    dump_error.reserve(512);
    telemetry.stop_reason = StopReason::max_frames;
    FrameBudget budget(options.degrade);
    telemetry.degrade_enabled = options.degrade.enabled;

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
        telemetry.record(kAcquire, acquire_ns);

        // The level this frame runs at (its work moves it, below).
        const int degrade_level = budget.level();
        const bool skipped = frame.valid && budget.skip_this_frame();
        const FrameContext& result = skipped ? pipeline.skip("skipped to keep the frame budget (degrade level 4)")
                                             : pipeline.process(frame, telemetry, budget.degradation());
        if (result.valid && result.room_built) telemetry.room.record(result.room, result.doors, result.function_ran ? &result.function : nullptr);

        const std::int64_t total_ns = hal::monotonic_ns() - start_ns;
        telemetry.record(kTotal, total_ns);
        // The budget is the loop's own work: the wait for a frame (a camera's period, a renderer) is not.
        const std::int64_t work_ns = total_ns - acquire_ns;
        telemetry.record_work(work_ns);
        const bool deadline_miss = static_cast<double>(work_ns) / 1e6 > options.budget_ms;
        // The first frames (telemetry.warmup_frames) run on cold caches: no measure of the load.
        budget.after_frame(work_ns, skipped,
                           result.valid && index >= static_cast<std::uint64_t>(options.warmup_frames));
        telemetry.degrade_level = degrade_level;
        ++telemetry.degrade_frames[static_cast<std::size_t>(degrade_level)];
        telemetry.skipped_frames += skipped;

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
            format_frame(line, stage_fields, index, frame, pipeline, result, telemetry, options, deadline_miss, work_ns,
                         heap_frame);
            if (std::fwrite(line.data(), 1, line.size(), outputs.json) != line.size() ||
                std::fflush(outputs.json) != 0) {
                std::snprintf(outputs.error, sizeof outputs.error, "--json %s: write failed at frame %llu: %s",
                              outputs.json_name, static_cast<unsigned long long>(index), std::strerror(errno));
                telemetry.stop_reason = StopReason::output_error;
                break;
            }
        }
        if (outputs.dump != nullptr && !dump_frame(*outputs.dump, index, pipeline, result, dump_error)) {
            std::snprintf(outputs.error, sizeof outputs.error, "--dump: %s", dump_error.c_str());
            telemetry.stop_reason = StopReason::output_error;
            break;
        }
        if (outputs.labels != nullptr && !write_labels(*outputs.labels, index, pipeline, result, dump_error)) {
            std::snprintf(outputs.error, sizeof outputs.error, "--labels: %s", dump_error.c_str());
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
            facts.source_stalled = frame.stalled;
            facts.total_ns = total_ns;
            facts.emit_ns = hal::monotonic_ns();
            outputs.link->frame(frame, result.valid, pipeline.facts(), facts, telemetry, source_drops,
                                facts.emit_ns - loop_start_ns);
        }
        const std::int64_t end_ns = hal::monotonic_ns();
        telemetry.record(kEmit, end_ns - emit_start_ns);
        if (take_report_request()) {  // SIGUSR1: the counters so far (formatting them allocates)
            std::fprintf(stderr, "roomsense: SIGUSR1 at frame %llu: the counters so far; the loop goes on\n",
                         static_cast<unsigned long long>(index));
            std::fputs(telemetry.summary(heap_counting_enabled()).c_str(), stderr);
        }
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
