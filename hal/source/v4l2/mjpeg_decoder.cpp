#include "hal/source/v4l2/mjpeg_decoder.hpp"

#include <csetjmp>
#include <cstdio>
#include <cstring>

#include <jpeglib.h>

namespace roomsense::hal::v4l2 {

namespace {

// libjpeg's error manager first, so that the library's pointer to it is a pointer to this.
struct JpegError {
    jpeg_error_mgr manager{};
    std::jmp_buf jump{};
    char message[JMSG_LENGTH_MAX] = {};
    int warnings = 0;
};

void on_fatal(j_common_ptr cinfo) {
    auto* e = reinterpret_cast<JpegError*>(cinfo->err);
    (*cinfo->err->format_message)(cinfo, e->message);
    std::longjmp(e->jump, 1);
}

void on_message(j_common_ptr cinfo, int level) {
    if (level >= 0) return;  // trace messages
    auto* e = reinterpret_cast<JpegError*>(cinfo->err);
    if (e->warnings++ == 0) (*cinfo->err->format_message)(cinfo, e->message);
}

}  // namespace

struct MjpegDecoder::State {
    jpeg_decompress_struct cinfo{};
    JpegError error;
    char text[JMSG_LENGTH_MAX + 64] = {};
};

MjpegDecoder::MjpegDecoder() : state_(std::make_unique<State>()) {
    State& s = *state_;
    s.cinfo.err = jpeg_std_error(&s.error.manager);
    s.error.manager.error_exit = on_fatal;
    s.error.manager.emit_message = on_message;
    jpeg_create_decompress(&s.cinfo);
}

MjpegDecoder::~MjpegDecoder() { jpeg_destroy_decompress(&state_->cinfo); }

const char* MjpegDecoder::error() const { return state_->text; }

// Kept free of objects with destructors between setjmp and longjmp, as the C++ standard requires.
bool MjpegDecoder::decode(const std::uint8_t* data, std::size_t size, cv::Mat& out) {
    State& s = *state_;
    s.error.warnings = 0;
    s.error.message[0] = '\0';
    s.text[0] = '\0';
    if (size < 4 || data[0] != 0xff || data[1] != 0xd8) {
        std::snprintf(s.text, sizeof s.text, "not a JPEG frame (%zu bytes, no start-of-image marker)", size);
        return false;
    }
    if (setjmp(s.error.jump) != 0) {
        jpeg_abort_decompress(&s.cinfo);
        std::snprintf(s.text, sizeof s.text, "corrupt JPEG frame: %s", s.error.message);
        return false;
    }
    jpeg_mem_src(&s.cinfo, data, static_cast<unsigned long>(size));
    jpeg_read_header(&s.cinfo, TRUE);
    s.cinfo.out_color_space = out.channels() == 1 ? JCS_GRAYSCALE : JCS_EXT_BGR;
    s.cinfo.dct_method = JDCT_IFAST;  // a camera stream, decoded every frame: speed over the last bit
    jpeg_start_decompress(&s.cinfo);
    if (static_cast<int>(s.cinfo.output_width) != out.cols || static_cast<int>(s.cinfo.output_height) != out.rows ||
        static_cast<int>(s.cinfo.output_components) != out.channels()) {
        std::snprintf(s.text, sizeof s.text, "JPEG frame is %ux%u with %d channels, %dx%d with %d expected",
                      s.cinfo.output_width, s.cinfo.output_height, s.cinfo.output_components, out.cols, out.rows,
                      out.channels());
        jpeg_abort_decompress(&s.cinfo);
        return false;
    }
    while (s.cinfo.output_scanline < s.cinfo.output_height) {
        JSAMPROW row = out.ptr<std::uint8_t>(static_cast<int>(s.cinfo.output_scanline));
        jpeg_read_scanlines(&s.cinfo, &row, 1);
    }
    jpeg_finish_decompress(&s.cinfo);
    if (s.error.warnings > 0) {
        std::snprintf(s.text, sizeof s.text, "corrupt JPEG frame (%d warnings): %s", s.error.warnings, s.error.message);
        return false;
    }
    return true;
}

}  // namespace roomsense::hal::v4l2
