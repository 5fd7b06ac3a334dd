// libFuzzer target: the listing of a frame-directory capture, one relative path a line ("000001/left.png:1":
// a file of image kind 1, fuzz_capture.hpp; calib.yaml, intrinsics.yml, extrinsics.yml: a calibration; else a
// directory), built in a scratch directory and opened as a ReplaySource for a few frames; findings as asl_index.
#include "tests/fuzz/fuzz_capture.hpp"

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <sstream>
#include <string>
#include <string_view>

namespace {

namespace fs = std::filesystem;

// A relative path of at most 4 plain components, or an empty path (the line is skipped).
fs::path relative_path(std::string_view text) {
    fs::path p;
    int parts = 0;
    while (!text.empty()) {
        const std::size_t slash = text.find('/');
        const std::string_view part = text.substr(0, slash);
        if (part.empty() || part == "." || part == ".." || part.size() > 40 || ++parts > 4) return {};
        p /= std::string(part);
        text = slash == std::string_view::npos ? std::string_view{} : text.substr(slash + 1);
    }
    return p;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    namespace fuzz = roomsense::fuzz;
    fuzz::image_of_kind(0);  // made before the capture directory, outside it
    const fs::path root = fuzz::fresh_dir("frames");
    std::istringstream lines(std::string(reinterpret_cast<const char*>(data), size));
    int count = 0;
    for (std::string line; std::getline(lines, line) && count < 64; ++count) {
        int kind = 0;
        const std::size_t colon = line.rfind(':');
        if (colon != std::string::npos && colon + 2 == line.size() && line[colon + 1] >= '0' &&
            line[colon + 1] <= '9') {
            kind = line[colon + 1] - '0';
            line.resize(colon);
        }
        const fs::path rel = relative_path(line);
        if (rel.empty()) continue;
        const fs::path path = root / rel;
        std::error_code ec;
        fs::create_directories(path.parent_path(), ec);
        if (ec || fs::exists(path, ec)) continue;
        const std::string name = rel.filename().string();
        if (name == "calib.yaml") fuzz::write_file(path, fuzz::calib_yaml());
        else if (name == "intrinsics.yml")
            fuzz::write_file(path, fuzz::filestorage(fuzz::kIntrinsicKeys));
        else if (name == "extrinsics.yml")
            fuzz::write_file(path, fuzz::filestorage(fuzz::kExtrinsicKeys));
        else if (rel.extension() == ".png")
            fuzz::put_image(path, kind);
        else
            fs::create_directory(path, ec);
    }
    fuzz::replay_first_frames(root);
    return 0;
}
