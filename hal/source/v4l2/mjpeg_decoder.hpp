// MjpegDecoder: one Motion-JPEG frame (a camera's V4L2_PIX_FMT_MJPEG buffer) into a preallocated
// 8-bit grey or BGR image, with libjpeg (Debian's libjpeg-turbo). Corrupt data is an answer, not a
// crash: libjpeg's fatal errors come back through longjmp as the documented way to recover, and its
// warnings (a truncated stream, bad Huffman codes) make the frame corrupt too: half a frame of
// garbage depth is worse than no frame. libjpeg takes its working memory from the heap for each
// image and frees it at the image's end (docs/results.md has the count).
#pragma once

#include <opencv2/core.hpp>

#include <cstddef>
#include <cstdint>
#include <memory>

namespace roomsense::hal::v4l2 {

class MjpegDecoder {
public:
    MjpegDecoder();
    ~MjpegDecoder();
    MjpegDecoder(const MjpegDecoder&) = delete;
    MjpegDecoder& operator=(const MjpegDecoder&) = delete;

    // Decodes `data` into `out` (CV_8UC1 or CV_8UC3 BGR, already of the stream's size). False with
    // error() set when the stream is corrupt or of another size.
    bool decode(const std::uint8_t* data, std::size_t size, cv::Mat& out);
    const char* error() const;

private:
    struct State;
    std::unique_ptr<State> state_;
};

}  // namespace roomsense::hal::v4l2
