#include "hal/io/png_reader.hpp"

#include <png.h>

#include <fcntl.h>
#include <unistd.h>
#include <cerrno>
#include <csetjmp>
#include <cstdio>
#include <cstring>
#include <vector>

namespace roomsense::hal {

const char* describe_image_type(int cv_type) {
    switch (cv_type) {
        case CV_8UC1: return "8-bit grey";
        case CV_8UC3: return "8-bit BGR";
        case CV_16UC1: return "16-bit grey";
        case CV_16UC3: return "16-bit BGR";
        default: return "unsupported type";
    }
}

struct PngReader::Decoder {
    std::vector<unsigned char> scratch;  // libpng's heap, reset for every file
    std::size_t scratch_used = 0;
    std::vector<png_bytep> rows;  // row pointers into the destination image
    int fd = -1;
    const char* path = nullptr;
    char message[200] = {};
    std::jmp_buf jump;

    static png_voidp allocate(png_structp png, png_alloc_size_t size) {
        auto* self = static_cast<Decoder*>(png_get_mem_ptr(png));
        const std::size_t offset = (self->scratch_used + 15) & ~std::size_t{15};
        if (offset + size > self->scratch.size()) return nullptr;  // libpng reports "out of memory"
        self->scratch_used = offset + size;
        return self->scratch.data() + offset;
    }
    static void release(png_structp, png_voidp) {}  // the whole block is reset per file

    [[noreturn]] static void on_error(png_structp png, png_const_charp msg) {
        auto* self = static_cast<Decoder*>(png_get_error_ptr(png));
        if (self->message[0] == '\0') std::snprintf(self->message, sizeof self->message, "%s", msg);
        std::longjmp(self->jump, 1);
    }
    static void on_warning(png_structp, png_const_charp) {}

    static void read_bytes(png_structp png, png_bytep out, png_size_t length) {
        auto* self = static_cast<Decoder*>(png_get_io_ptr(png));
        std::size_t done = 0;
        while (done < length) {
            const ssize_t n = ::read(self->fd, out + done, length - done);
            if (n < 0 && errno == EINTR) continue;
            if (n < 0) {
                std::snprintf(self->message, sizeof self->message, "read error: %s", std::strerror(errno));
                png_error(png, self->message);
            }
            if (n == 0) {
                std::snprintf(self->message, sizeof self->message, "file is truncated");
                png_error(png, self->message);
            }
            done += static_cast<std::size_t>(n);
        }
    }

    // Opens the file and checks the signature. Returns false with message set.
    bool open(const char* file) {
        path = file;
        message[0] = '\0';
        scratch_used = 0;
        fd = ::open(file, O_RDONLY | O_CLOEXEC);
        if (fd < 0) {
            std::snprintf(message, sizeof message, "cannot open: %s", std::strerror(errno));
            return false;
        }
        unsigned char sig[8];
        std::size_t got = 0;
        while (got < sizeof sig) {
            const ssize_t n = ::read(fd, sig + got, sizeof sig - got);
            if (n < 0 && errno == EINTR) continue;
            if (n <= 0) break;
            got += static_cast<std::size_t>(n);
        }
        if (got < sizeof sig || png_sig_cmp(sig, 0, sizeof sig) != 0) {
            std::snprintf(message, sizeof message, got == 0 ? "file is empty" : "not a PNG file (bad signature)");
            close();
            return false;
        }
        return true;
    }
    void close() {
        if (fd >= 0) ::close(fd);
        fd = -1;
    }
};

PngReader::PngReader(int max_width, int max_height) : decoder_(std::make_unique<Decoder>()) {
    // zlib's inflate state and window (~40 KiB), libpng's structs and IDAT buffer, and two rows
    // (current and previous) at the widest format, 16-bit RGBA, plus slack for interlaced files.
    const std::size_t row_bytes = static_cast<std::size_t>(max_width) * 8 + 64;
    decoder_->scratch.resize(256 * 1024 + 4 * row_bytes);
    decoder_->rows.resize(static_cast<std::size_t>(max_height));
}

PngReader::~PngReader() = default;

namespace {

void copy_message(char* error, std::size_t error_size, const char* path, const char* what) {
    if (error != nullptr && error_size > 0) std::snprintf(error, error_size, "%s: %s", path, what);
}

// Sets the transforms that give 8/16-bit grey or BGR and fills `info` with the result.
void configure(png_structp png, png_infop info_ptr, PngInfo& info) {
    png_read_info(png, info_ptr);
    const png_byte color = png_get_color_type(png, info_ptr);
    const png_byte depth = png_get_bit_depth(png, info_ptr);
    if (color == PNG_COLOR_TYPE_PALETTE) {
        png_set_palette_to_rgb(png);
        // A palette's transparency (a tRNS chunk) expands to a fourth channel: dropped, as alpha is.
        if (png_get_valid(png, info_ptr, PNG_INFO_tRNS) != 0) png_set_strip_alpha(png);
    }
    if (color == PNG_COLOR_TYPE_GRAY && depth < 8) png_set_expand_gray_1_2_4_to_8(png);
    if (color & PNG_COLOR_MASK_ALPHA) png_set_strip_alpha(png);
    if (color & PNG_COLOR_MASK_COLOR) png_set_bgr(png);
    if (depth == 16) png_set_swap(png);  // PNG is big-endian; cv::Mat CV_16U is host order
    png_set_interlace_handling(png);
    png_read_update_info(png, info_ptr);
    info.width = static_cast<int>(png_get_image_width(png, info_ptr));
    info.height = static_cast<int>(png_get_image_height(png, info_ptr));
    info.channels = png_get_channels(png, info_ptr);
    info.bit_depth = png_get_bit_depth(png, info_ptr);
}

}  // namespace

namespace {

// Both entry points share one shape: open, set up libpng on the scratch block, run `body` under
// setjmp, tear down. Nothing with a destructor lives between setjmp and longjmp.
template <typename Body>
bool decode_with(PngReader::Decoder& d, const char* path, char* error, std::size_t error_size, Body&& body) {
    if (!d.open(path)) {
        copy_message(error, error_size, path, d.message);
        return false;
    }
    png_structp png = png_create_read_struct_2(PNG_LIBPNG_VER_STRING, &d, PngReader::Decoder::on_error,
                                               PngReader::Decoder::on_warning, &d, PngReader::Decoder::allocate,
                                               PngReader::Decoder::release);
    png_infop info_ptr = png != nullptr ? png_create_info_struct(png) : nullptr;
    bool ok = false;
    if (png != nullptr && info_ptr != nullptr) {
        if (setjmp(d.jump) == 0) {
            png_set_read_fn(png, &d, PngReader::Decoder::read_bytes);
            png_set_sig_bytes(png, 8);
            // Ancillary chunks (text, ICC profiles, ...) are skipped: they would only cost memory.
            png_set_keep_unknown_chunks(png, PNG_HANDLE_CHUNK_NEVER, nullptr, -1);
            body(png, info_ptr);
            ok = true;
        }
    } else {
        std::snprintf(d.message, sizeof d.message, "cannot set up the PNG decoder");
    }
    if (png != nullptr) png_destroy_read_struct(&png, info_ptr != nullptr ? &info_ptr : nullptr, nullptr);
    d.close();
    if (!ok) copy_message(error, error_size, path, d.message);
    return ok;
}

}  // namespace

bool PngReader::probe(const char* path, PngInfo& info, char* error, std::size_t error_size) {
    return decode_with(*decoder_, path, error, error_size,
                       [&](png_structp png, png_infop info_ptr) { configure(png, info_ptr, info); });
}

bool PngReader::read(const char* path, cv::Mat& dst, char* error, std::size_t error_size) {
    Decoder& d = *decoder_;
    return decode_with(d, path, error, error_size, [&](png_structp png, png_infop info_ptr) {
        PngInfo info;
        configure(png, info_ptr, info);
        if (info.width != dst.cols || info.height != dst.rows || info.cv_type() != dst.type()) {
            std::snprintf(d.message, sizeof d.message, "image is %dx%d %s, expected %dx%d %s", info.width, info.height,
                          describe_image_type(info.cv_type()), dst.cols, dst.rows, describe_image_type(dst.type()));
            png_error(png, d.message);
        }
        if (static_cast<std::size_t>(info.height) > d.rows.size()) png_error(png, "image taller than configured");
        for (int y = 0; y < info.height; ++y) d.rows[static_cast<std::size_t>(y)] = dst.ptr<png_byte>(y);
        png_read_image(png, d.rows.data());
        png_read_end(png, nullptr);
    });
}

}  // namespace roomsense::hal
