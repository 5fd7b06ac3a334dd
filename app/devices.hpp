// 'roomsense devices': the cameras this board has, as v4l2-ctl --list-formats-ext and
// rpicam-hello --list-cameras list them: each V4L2 node's driver, card, formats, sizes, frame rates
// and the controls roomsense sets, then the libcamera cameras.
#pragma once

#include "hal/source/v4l2/device_io.hpp"

#include <string>
#include <vector>

namespace roomsense::app {

// The /dev/video* nodes under `dev_dir`, in number order.
std::vector<std::string> video_nodes(const std::string& dev_dir);

// The V4L2 part of the listing for `nodes`.
std::string v4l2_devices_text(hal::v4l2::DeviceIo& io, const std::vector<std::string>& nodes);

// Prints the listing (`module_path`: the libcamera module, empty = beside the executable); 0.
int run_devices(const std::string& dev_dir, const std::string& module_path = "");

}  // namespace roomsense::app
