// libFuzzer target: a PNG file (written as image.png) probed, then decoded by PngReader (sized as the
// replay sizes it) into an image of the probed size and into one of another. Failures must return false
// with a reason; a crash, a sanitizer report, a hang or a probe() result outside its promise is a finding.
#include "hal/io/png_reader.hpp"
#include "tests/fuzz/fuzz_files.hpp"

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

namespace {

constexpr int kMaxSide = 4096;  // the replay's bound (replay_source.cpp)

[[noreturn]] void broken(const char* what) {
    std::fprintf(stderr, "fuzz_png_reader: %s\n", what);
    std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    namespace fuzz = roomsense::fuzz;
    static roomsense::hal::PngReader reader(kMaxSide, kMaxSide);
    static cv::Mat image, other(3, 5, CV_8UC1);
    const std::string path = (fuzz::scratch_dir() / "image.png").string();
    fuzz::write_file(path, {reinterpret_cast<const char*>(data), size});
    roomsense::hal::PngInfo info;
    char error[320] = {};
    if (!reader.probe(path.c_str(), info, error, sizeof error)) {
        if (error[0] == '\0') broken("probe failed without a reason");
        return 0;
    }
    // What the header promises (png_reader.hpp): 1 or 3 channels, 8 or 16 bits.
    if (info.width <= 0 || info.height <= 0) broken("probe accepted an empty image");
    if (info.channels != 1 && info.channels != 3) broken("probe gave neither 1 nor 3 channels");
    if (info.bit_depth != 8 && info.bit_depth != 16) broken("probe gave neither 8 nor 16 bits");
    if (info.width > kMaxSide || info.height > kMaxSide) return 0;  // the replay refuses these before reading
    image.create(info.height, info.width, info.cv_type());
    error[0] = '\0';
    if (!reader.read(path.c_str(), image, error, sizeof error) && error[0] == '\0')
        broken("read failed without a reason");
    error[0] = '\0';
    if (reader.read(path.c_str(), other, error, sizeof error)) {
        if (info.width != other.cols || info.height != other.rows || info.cv_type() != other.type())
            broken("read accepted an image of another size or type");
    } else if (error[0] == '\0') {
        broken("read failed without a reason");
    }
    return 0;
}
