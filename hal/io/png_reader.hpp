// PngReader: decodes PNG files into preallocated images without touching the heap.
// libpng runs on a fixed scratch block (its allocator hooks) and reads the file with plain read(2),
// so a replayed frame costs no allocation, as a camera frame costs none.
#pragma once

#include <opencv2/core.hpp>

#include <cstddef>
#include <memory>

namespace roomsense::hal {

struct PngInfo {
    int width = 0;
    int height = 0;
    int channels = 0;   // after decoding: 1 (grey) or 3 (BGR); alpha is dropped, palettes expanded
    int bit_depth = 0;  // 8 or 16
    int cv_type() const { return CV_MAKETYPE(bit_depth == 16 ? CV_16U : CV_8U, channels); }
};

// Text for a cv type as PngInfo produces it ("8-bit grey", "8-bit BGR", "16-bit grey").
const char* describe_image_type(int cv_type);

class PngReader {
public:
    // max_width bounds the rows the scratch block must hold (at 16-bit RGBA); max_height the row table.
    PngReader(int max_width, int max_height);
    ~PngReader();
    PngReader(const PngReader&) = delete;
    PngReader& operator=(const PngReader&) = delete;

    // Reads the header. On failure returns false with a one-line reason in `error`.
    bool probe(const char* path, PngInfo& info, char* error, std::size_t error_size);

    // Decodes `path` into `dst`, which must already have the file's size and type; a file of another
    // size or type, a truncated or corrupt file is refused with a reason. Never allocates.
    bool read(const char* path, cv::Mat& dst, char* error, std::size_t error_size);

    struct Decoder;  // libpng state and scratch memory, defined in the .cpp

private:
    std::unique_ptr<Decoder> decoder_;
};

}  // namespace roomsense::hal
