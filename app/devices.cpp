#include "app/devices.hpp"

#include "hal/format.hpp"
#include "hal/source/libcamera/libcamera_source.hpp"
#include "hal/source/v4l2/v4l2_camera.hpp"

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>

namespace roomsense::app {

std::vector<std::string> video_nodes(const std::string& dev_dir) {
    namespace fs = std::filesystem;
    std::vector<std::pair<long, std::string>> found;
    std::error_code ec;
    for (const auto& entry : fs::directory_iterator(dev_dir, ec)) {
        const std::string name = entry.path().filename().string();
        if (name.rfind("video", 0) != 0 || name.size() == 5) continue;
        char* end = nullptr;
        const long n = std::strtol(name.c_str() + 5, &end, 10);
        if (*end != '\0') continue;
        found.emplace_back(n, entry.path().string());
    }
    std::sort(found.begin(), found.end());
    std::vector<std::string> nodes;
    for (auto& f : found) nodes.push_back(std::move(f.second));
    return nodes;
}

std::string v4l2_devices_text(hal::v4l2::DeviceIo& io, const std::vector<std::string>& nodes) {
    std::string text;
    for (const auto& path : nodes) {
        hal::v4l2::NodeInfo info;
        std::string error;
        if (!hal::v4l2::describe_node(io, path, info, error)) {
            text += "  " + error + "\n";
            continue;
        }
        text += hal::format_text("  %s: %s, \"%s\" (%s)%s\n", path.c_str(), info.driver.c_str(), info.card.c_str(),
                                 info.bus_info.c_str(),
                                 info.capture ? "" : ": not a capture node with streaming I/O (metadata, output, ...)");
        for (const auto& f : info.formats) {
            text += hal::format_text("    %s (%s):", hal::v4l2::fourcc_text(f.fourcc).text, f.description.c_str());
            for (std::size_t i = 0; i < f.sizes.size(); ++i) {
                const auto& s = f.sizes[i];
                text += hal::format_text("%s %dx%d", i == 0 ? "" : ",", s.width, s.height);
                if (!s.rates_hz.empty()) {
                    text += " at";
                    for (std::size_t r = 0; r < s.rates_hz.size(); ++r)
                        text += hal::format_text("%s %g", r == 0 ? "" : ",", s.rates_hz[r]);
                    text += " Hz";
                }
            }
            text += "\n";
        }
        for (const auto& c : info.controls)
            text += hal::format_text("    control \"%s\": %d..%d, default %d\n", c.name.c_str(), c.minimum, c.maximum,
                                     c.default_value);
    }
    return text;
}

int run_devices(const std::string& dev_dir, const std::string& module_path) {
    const auto nodes = video_nodes(dev_dir);
    if (nodes.empty()) std::printf("V4L2: no video nodes (%s/video*)\n", dev_dir.c_str());
    else
        std::printf("V4L2: %zu video node%s\n%s", nodes.size(), nodes.size() == 1 ? "" : "s",
                    v4l2_devices_text(hal::v4l2::system_device_io(), nodes).c_str());
    // libcamera starts its threads here; this listing is the only place the main binary loads it.
    std::fputs(hal::libcam::list_libcamera_cameras(module_path).c_str(), stdout);
    return 0;
}

}  // namespace roomsense::app
