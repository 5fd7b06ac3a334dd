#include "hal/image_writer.hpp"

#include <opencv2/imgcodecs.hpp>

#include <cstdio>
#include <filesystem>
#include <stdexcept>

namespace roomsense::hal {
namespace fs = std::filesystem;

namespace {
bool write_png(const fs::path& path, const cv::Mat& image, std::string& error) {
    try {
        if (cv::imwrite(path.string(), image)) return true;
        error = path.string() + ": cannot write";
    } catch (const cv::Exception& e) {
        error = path.string() + ": " + e.err;
    }
    return false;
}
}  // namespace

ImageWriter::ImageWriter(std::string root) : root_(std::move(root)) {
    std::error_code ec;
    fs::create_directories(root_, ec);
    if (ec || !fs::is_directory(root_)) throw std::runtime_error(root_ + ": cannot create directory: " + ec.message());
}

bool ImageWriter::write_frame_image(std::uint64_t frame_index, const char* name, const cv::Mat& image,
                                    std::string& error) {
    char dir[16];
    std::snprintf(dir, sizeof dir, "%06llu", static_cast<unsigned long long>(frame_index));
    const fs::path folder = fs::path(root_) / dir;
    std::error_code ec;
    fs::create_directories(folder, ec);
    if (ec) {
        error = folder.string() + ": cannot create directory: " + ec.message();
        return false;
    }
    return write_png(folder / name, image, error);
}

bool ImageWriter::write_indexed(std::uint64_t frame_index, const cv::Mat& image, std::string& error) {
    char name[24];
    std::snprintf(name, sizeof name, "%06llu.png", static_cast<unsigned long long>(frame_index));
    return write_png(fs::path(root_) / name, image, error);
}

}  // namespace roomsense::hal
