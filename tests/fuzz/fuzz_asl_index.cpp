// libFuzzer target: cam0/data.csv + cam1/data.csv of an ASL capture (one input, split at the file separator)
// whose cam*/data/ hold 0.png .. 6.png (fuzz_capture.hpp), opened as a ReplaySource and replayed for a few
// frames. A crash, a sanitizer report, a hang or an exception but CaptureError/CalibrationError is a finding.
#include "tests/fuzz/fuzz_capture.hpp"

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    namespace fuzz = roomsense::fuzz;
    static const std::filesystem::path capture = [] {
        const std::filesystem::path root = fuzz::fresh_dir("asl");
        for (const char* cam : {"cam0", "cam1"}) {
            std::filesystem::create_directories(root / cam / "data");
            for (int kind = 0; kind < fuzz::kImageKinds; ++kind)
                fuzz::put_image(root / cam / "data" / (std::to_string(kind) + ".png"), kind);
        }
        fuzz::write_file(root / "calib.yaml", fuzz::calib_yaml());
        return root;
    }();
    const std::vector<std::string> csvs = fuzz::split_files(data, size, 2);
    fuzz::write_file(capture / "cam0" / "data.csv", csvs[0]);
    fuzz::write_file(capture / "cam1" / "data.csv", csvs[1]);
    fuzz::replay_first_frames(capture);
    return 0;
}
