#include "app/version.hpp"

#include <libcamera/version.h>
#include <opencv2/core/utility.hpp>
#include <opencv2/core/version.hpp>

namespace roomsense::app {

extern const char* const kGitRevision;

std::string version_text() {
    std::string out = "roomsense " ROOMSENSE_VERSION " (git " + std::string(kGitRevision) + ")\n";
    out += "OpenCV " + std::string(cv::getVersionString()) + " (built against " CV_VERSION ")\n";
    // The headers' version: the binary does not link libcamera until its camera backend is used, since
    // loading it starts LTTng's listener threads and the replay loop must stay single-threaded.
    out += "libcamera " + std::to_string(LIBCAMERA_VERSION_MAJOR) + "." + std::to_string(LIBCAMERA_VERSION_MINOR) +
           "." + std::to_string(LIBCAMERA_VERSION_PATCH) + " (headers; no libcamera backend in this build)\n";
    return out;
}

}  // namespace roomsense::app
