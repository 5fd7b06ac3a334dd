// Shared by the two replay targets: the pieces of a small capture (PNG images of a few kinds, a
// calibration that fits them) and a replay of the first frames of a capture directory.
#pragma once

#include "hal/source/replay/replay_source.hpp"
#include "tests/fuzz/fuzz_files.hpp"

#include <opencv2/core/utils/logger.hpp>
#include <opencv2/imgcodecs.hpp>

#include <cstddef>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <string_view>

namespace roomsense::fuzz {

// A rectified pair's calibration for 32x24 frames (no size given: the frames decide), in the three
// files capture_calibration_files looks for.
inline constexpr std::string_view kIntrinsicKeys = R"(M1: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 30., 0., 15.5, 0., 30., 11.5, 0., 0., 1. ]
D1: !!opencv-matrix
   rows: 1
   cols: 5
   dt: d
   data: [ 0., 0., 0., 0., 0. ]
M2: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 30., 0., 15.5, 0., 30., 11.5, 0., 0., 1. ]
D2: !!opencv-matrix
   rows: 1
   cols: 5
   dt: d
   data: [ 0., 0., 0., 0., 0. ]
)";
inline constexpr std::string_view kExtrinsicKeys = R"(R: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 1., 0., 0., 0., 1., 0., 0., 0., 1. ]
T: !!opencv-matrix
   rows: 3
   cols: 1
   dt: d
   data: [ -0.06, 0., 0. ]
)";
inline std::string filestorage(std::string_view keys) { return "%YAML:1.0\n" + std::string(keys); }
inline std::string calib_yaml() { return filestorage(std::string(kIntrinsicKeys) + std::string(kExtrinsicKeys)); }

// The images a capture may hold, by kind: 0 32x24 grey (the calibration's frames), 1 32x24 BGR,
// 2 24x16 grey, 3 32x24 16-bit grey, 4 5000x2 grey (too wide), 5 not a PNG, 6 a truncated PNG.
inline constexpr int kImageKinds = 7;

// The file of one kind, made once in the scratch directory.
inline std::filesystem::path image_of_kind(int kind) {
    static std::filesystem::path dir;
    if (dir.empty()) {
        cv::utils::logging::setLogLevel(cv::utils::logging::LOG_LEVEL_SILENT);
        dir = fresh_dir("images");
        cv::Mat grey(24, 32, CV_8UC1), bgr(24, 32, CV_8UC3), small(16, 24, CV_8UC1), deep(24, 32, CV_16UC1),
            wide(2, 5000, CV_8UC1);
        for (cv::Mat* m : {&grey, &bgr, &small, &deep, &wide}) cv::randu(*m, 0, 255);
        bool ok = cv::imwrite((dir / "0.png").string(), grey) && cv::imwrite((dir / "1.png").string(), bgr) &&
                  cv::imwrite((dir / "2.png").string(), small) && cv::imwrite((dir / "3.png").string(), deep) &&
                  cv::imwrite((dir / "4.png").string(), wide);
        if (!ok) std::abort();
        write_file(dir / "5.png", "not a PNG file\n");
        std::ifstream in(dir / "1.png", std::ios::binary);
        const std::string png((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
        write_file(dir / "6.png", std::string_view(png).substr(0, png.size() / 2));
    }
    return dir / (std::to_string(kind % kImageKinds) + ".png");
}

// Places an image of `kind` at `path` (a hard link: cheap, and the reader cannot tell).
inline void put_image(const std::filesystem::path& path, int kind) {
    std::error_code ec;
    std::filesystem::create_hard_link(image_of_kind(kind), path, ec);
    if (ec) std::filesystem::copy_file(image_of_kind(kind), path, std::filesystem::copy_options::overwrite_existing);
}

// Opens the capture as 'roomsense replay' does and reads its first frames. Capture and calibration
// errors are the documented answers (one line at start-up); anything else escapes to libFuzzer.
inline void replay_first_frames(const std::filesystem::path& capture) {
    hal::ReplayOptions options;
    options.capture_path = capture.string();
    try {
        hal::ReplaySource source(options);
        hal::StereoFrame frame;
        for (int i = 0; i < 8 && source.next(frame) == hal::NextResult::Frame; ++i) {
        }
    } catch (const hal::CaptureError&) {
    } catch (const hal::CalibrationError&) {
    }
}

}  // namespace roomsense::fuzz
