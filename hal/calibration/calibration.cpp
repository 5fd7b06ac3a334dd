// read_calibration: the format detected from the content, the reader of that format (read_*.cpp), then the
// checks (checks.cpp).
#include "hal/calibration/calibration.hpp"
#include "hal/calibration/calibration_internal.hpp"
#include "hal/format.hpp"

#include <yaml-cpp/yaml.h>
#include <opencv2/core/persistence.hpp>

#include <filesystem>
#include <fstream>

namespace roomsense::hal {
using namespace calibration_detail;
namespace {

// OpenCV 4.6's FileStorage parser can crash or never return on a broken file. The two ways fuzzing found
// are refused here, before it reads the file: a NUL byte (its XML reader follows a null pointer), and in
// YAML, more after the end of the first document (a "..." line, or a line indented less than the first)
// that is not a new "---" document, on which it loops forever. A calibration is one document of text.
void refuse_what_opencv_cannot_read(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    std::string line;
    std::size_t number = 0, indent = std::string::npos;  // the first content's column, npos before it
    bool yaml = false, started = false, ended = false;
    while (std::getline(in, line)) {
        ++number;
        if (line.find('\0') != std::string::npos)
            fail(path, "line " + std::to_string(number) + ": a NUL byte, not text");
        // OpenCV reads YAML only from a file that starts with %YAML (after a byte-order mark), and skips that line.
        if (number == 1) yaml = line.compare(line.compare(0, 3, "\xEF\xBB\xBF") == 0 ? 3 : 0, 5, "%YAML") == 0;
        if (!yaml || number == 1) continue;
        if (!line.empty() && line.back() == '\r') line.pop_back();
        std::size_t first = line.find_first_not_of(' ');
        if (first == std::string::npos || line[first] == '#') continue;
        if (indent == std::string::npos) {
            if (line[first] == '%' && !started) continue;  // another directive
            if (line.compare(first, 3, "---") == 0 && !started) {
                started = true;
                first = line.find_first_not_of(' ', first + 3);
                if (first == std::string::npos || line[first] == '#') continue;
            }
            indent = first;
            continue;
        }
        const std::size_t rest = line.find_first_not_of(' ', first + 3);
        if (ended || first < indent ||
            (first == indent && line.compare(first, 3, "...") == 0 && rest != std::string::npos && line[rest] != '#'))
            fail(path, "line " + std::to_string(number) +
                           ": more after the end of the YAML document (a '...' line or "
                           "one indented less than the first): a calibration file holds one document");
        ended = first == indent && line.compare(first, 3, "...") == 0;
    }
}

bool is_filestorage(const std::string& path) {
    try {
        cv::FileStorage fs;
        return fs.open(path, cv::FileStorage::READ);
    } catch (const cv::Exception&) {
        return false;
    } catch (const std::exception& e) {
        // OpenCV's parser lets others out too: std::length_error for an empty key in a flow map.
        fail(path, std::string("not readable as OpenCV FileStorage YAML/XML (the parser failed: ") + e.what() + ")");
    }
}

StereoCalibration read_any(const std::vector<std::string>& paths) {
    for (const auto& p : paths) {
        std::error_code ec;
        if (!std::filesystem::is_regular_file(p, ec)) fail(p, "no such file");
        refuse_what_opencv_cannot_read(p);
    }
    StereoCalibration c;
    if (!is_filestorage(paths[0])) {
        c = read_ros(paths);
    } else {
        const KeySource ks(paths);
        if (ks.has("T_BS") && ks.has("intrinsics")) {
            c = read_asl(ks);
        } else if (ks.has("LEFT.K") || ks.has("Camera.bf")) {
            c = read_orbslam(ks);
        } else if (ks.has("M1") || ks.has("K1") || ks.has("R")) {
            c = read_opencv(ks);
        } else if (ks.has("camera_matrix")) {
            fail(ks.joined(),
                 "a single-camera calibration (camera_matrix), not a stereo one: "
                 "expected M1 D1 M2 D2 R T");
        } else if (ks.has("imagelist") || ks.has("images")) {
            fail(ks.joined(), "an image list, not a calibration");
        } else {
            fail(ks.joined(),
                 "no stereo calibration found: expected M1 D1 M2 D2 R T (OpenCV stereo calibration), "
                 "T_BS + intrinsics (ASL sensor.yaml), LEFT.K/RIGHT.K (ORB-SLAM2) or ROS camera_info");
        }
    }
    return c;
}

}  // namespace

StereoCalibration read_calibration(const std::vector<std::string>& paths, const CalibrationOptions& options) {
    if (paths.empty() || paths.size() > 2) throw CalibrationError("calibration: give one or two files");
    StereoCalibration c;
    try {
        c = read_any(paths);
    } catch (const cv::Exception& e) {
        // Anything OpenCV's reader still objects to (a malformed node deep in the file).
        std::string what = e.err.empty() ? std::string("unreadable") : e.err;
        fail(paths.size() == 1 ? paths[0] : paths[0] + " + " + paths[1], "malformed file (" + what + ")");
    } catch (const YAML::Exception& e) {
        fail(paths.size() == 1 ? paths[0] : paths[0] + " + " + paths[1],
             std::string("malformed YAML (") + e.what() + ")");
    }
    return finish(std::move(c), options);
}

std::string describe(const StereoCalibration& c) {
    return format_text("%s (%s): %dx%d, fx %.2f fy %.2f, baseline %.4f m, %zu+%zu distortion coefficients, %s",
                       c.source.c_str(), c.format.c_str(), c.image_size.width, c.image_size.height, c.M1(0, 0),
                       c.M1(1, 1), c.baseline_m(), c.D1.total(), c.D2.total(),
                       c.has_rectification ? "rectification given" : "rectification computed");
}

}  // namespace roomsense::hal
