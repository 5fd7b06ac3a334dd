// libFuzzer target: one ORB-SLAM2 stereo settings file (LEFT./RIGHT. K D R P, or Camera.fx fy cx cy bf),
// fed to read_calibration as start-up reads it. Any exception but CalibrationError, a crash, a sanitizer
// report or a hang is a finding.
#include "tests/fuzz/fuzz_calibration.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    return roomsense::fuzz::fuzz_calibration(data, size, {"settings.yaml"});
}
