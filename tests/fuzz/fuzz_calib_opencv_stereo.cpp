// libFuzzer target: one OpenCV stereo calibration file (M1 D1 M2 D2 R T, maybe R1 R2 P1 P2 Q), written as
// calib.yaml and fed to read_calibration as start-up reads it. Any exception but CalibrationError, a crash,
// a sanitizer report or a hang is a finding.
#include "tests/fuzz/fuzz_calibration.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    return roomsense::fuzz::fuzz_calibration(data, size, {"calib.yaml"});
}
