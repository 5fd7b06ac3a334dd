#include "hal/io/image_writer.hpp"

#include "hal/io/png_writer.hpp"

#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <stdexcept>

namespace roomsense::hal {
namespace fs = std::filesystem;

ImageWriter::ImageWriter(std::string root, const std::string& option) : root_(std::move(root)) {
    std::error_code ec;
    const std::string what = option + " " + root_ + ": ";
    if (fs::exists(root_, ec)) {
        if (!fs::is_directory(root_, ec)) throw std::runtime_error(what + "exists and is not a directory");
    } else {
        fs::path dir = fs::path(root_).lexically_normal();
        if (!dir.has_filename()) dir = dir.parent_path();  // "out/" names out
        const fs::path parent = dir.parent_path();
        if (!parent.empty() && !fs::is_directory(parent, ec))
            throw std::runtime_error(what + "folder " + parent.string() +
                                     " does not exist (only the last level is created)");
        if (!fs::create_directory(root_, ec) && ec)
            throw std::runtime_error(what + "cannot create directory: " + ec.message());
    }
    if (::access(root_.c_str(), W_OK) != 0) throw std::runtime_error(what + "is not writable");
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
    return hal::write_png((folder / name).string(), image, error);
}

bool ImageWriter::write_indexed(std::uint64_t frame_index, const cv::Mat& image, std::string& error) {
    char name[24];
    std::snprintf(name, sizeof name, "%06llu.png", static_cast<unsigned long long>(frame_index));
    return hal::write_png((fs::path(root_) / name).string(), image, error);
}

}  // namespace roomsense::hal
