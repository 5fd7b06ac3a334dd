// libFuzzer target: an ASL/EuRoC sensor.yaml pair (cam0, cam1), one input split at the file separator
// (fuzz_files.hpp), fed to read_calibration as start-up reads it. Any exception but CalibrationError, a
// crash, a sanitizer report or a hang is a finding.
#include "tests/fuzz/fuzz_calibration.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    return roomsense::fuzz::fuzz_calibration(data, size, {"cam0-sensor.yaml", "cam1-sensor.yaml"});
}
