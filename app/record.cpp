#include "app/record.hpp"

#include "app/session.hpp"
#include "app/signals.hpp"
#include "hal/calibration/calibration.hpp"
#include "hal/io/asl_recorder.hpp"

#include <cstdio>

namespace roomsense::app {

int run_record(const Config& cfg, const std::string& out, std::uint64_t frames) {
    auto source = make_source(cfg, "");
    // The frames' own calibration: the source checked it against their size.
    hal::AslRecorder recorder(out, source->calibration(), source->frame_size());
    std::fprintf(stderr, "roomsense: record: source: %s\nroomsense: record: to %s (ASL layout)\n",
                 source->description(), out.c_str());
    install_stop_handlers();
    hal::StereoFrame frame;
    std::string error;
    std::uint64_t index = 0;
    int status = 0;
    for (; frames == 0 || index < frames; ++index) {
        if (stop_requested()) break;
        if (source->next(frame) == hal::NextResult::EndOfStream) break;
        if (!frame.valid)
            std::fprintf(stderr, "roomsense: record: frame %llu not written: %s\n",
                         static_cast<unsigned long long>(index), frame.reason);
        if (!recorder.write(frame, error)) {
            std::fprintf(stderr, "roomsense: record: %s\n", error.c_str());
            status = 1;
            break;
        }
    }
    std::fputs(source->summary().c_str(), stderr);
    std::fprintf(stderr,
                 "roomsense: record: %llu pairs written to %s, %llu frames not written (invalid or a repeated time)\n",
                 static_cast<unsigned long long>(recorder.written()), out.c_str(),
                 static_cast<unsigned long long>(recorder.skipped()));
    return status;
}

}  // namespace roomsense::app
