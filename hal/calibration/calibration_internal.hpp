// Internals of the calibration readers (hal/calibration/calibration.hpp) that the readers of each format
// (read_opencv.cpp, read_asl.cpp, read_orbslam.cpp, read_ros.cpp), the format detection (calibration.cpp)
// and the checks (checks.cpp) share: messages, the FileStorage key source and the matrix helpers.
#pragma once

#include "hal/calibration/calibration.hpp"

#include <opencv2/core/persistence.hpp>

#include <cstdio>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace roomsense::hal::calibration_detail {

inline std::string fmt(const char* format, double a) {
    char buf[64];
    std::snprintf(buf, sizeof buf, format, a);
    return buf;
}

[[noreturn]] inline void fail(const std::string& source, const std::string& what) {
    throw CalibrationError("calibration " + source + ": " + what);
}

// An image side given as a number; one beyond int is refused here (converting it would be undefined).
inline int image_side(double v, const std::string& source, const char* key) {
    if (!(v >= -2147483648.0 && v <= 2147483647.0))
        fail(source, std::string(key) + " " + fmt("%g", v) + " is not an image size");
    return static_cast<int>(v);
}

// A FileStorage node's numbers as a matrix, in each shape real files use (key_source.cpp).
std::optional<cv::Mat> node_matrix(const cv::FileNode& node);

// A set of open FileStorage files searched in order, so intrinsics.yml + extrinsics.yml read as one.
class KeySource {
public:
    explicit KeySource(const std::vector<std::string>& paths) : paths_(paths) {
        for (const auto& p : paths) {
            auto fs = std::make_unique<cv::FileStorage>();
            bool opened = false;
            try {
                opened = fs->open(p, cv::FileStorage::READ);
            } catch (const cv::Exception& e) {
                fail(p, std::string("not readable as OpenCV FileStorage YAML/XML (") + e.err + ")");
            } catch (const std::exception& e) {
                // OpenCV's parser lets others out too: std::length_error for an empty key in a flow map.
                fail(p,
                     std::string("not readable as OpenCV FileStorage YAML/XML (the parser failed: ") + e.what() + ")");
            }
            if (!opened) fail(p, "cannot open or not an OpenCV FileStorage file");
            files_.push_back(std::move(fs));
        }
    }

    bool has(const char* key) const {
        for (const auto& f : files_)
            if (!(*f)[key].empty()) return true;
        return false;
    }
    bool has_in(std::size_t file, const char* key) const { return !(*files_[file])[key].empty(); }

    // First file that holds `key`; its matrix must have rows x cols (rows*cols elements for vectors).
    std::optional<cv::Mat> matrix(const char* key, int rows, int cols) const {
        for (std::size_t i = 0; i < files_.size(); ++i) {
            const cv::FileNode n = (*files_[i])[key];
            if (n.empty()) continue;
            auto m = node_matrix(n);
            if (!m) fail(paths_[i], std::string("key ") + key + " is not a matrix or a list of numbers");
            if (rows > 0 && cols > 0 && m->total() != static_cast<std::size_t>(rows * cols))
                fail(paths_[i], std::string("key ") + key + " has " + std::to_string(m->total()) +
                                    " elements, expected " + std::to_string(rows) + "x" + std::to_string(cols));
            if (rows > 0 && cols > 0) *m = m->reshape(1, rows);
            return m;
        }
        return std::nullopt;
    }
    cv::Mat require(const char* key, int rows, int cols) const {
        auto m = matrix(key, rows, cols);
        if (!m) fail(joined(), std::string("missing key ") + key);
        return *m;
    }
    std::optional<double> number(const char* key) const {
        for (const auto& f : files_) {
            const cv::FileNode n = (*f)[key];
            if (!n.empty() && (n.isReal() || n.isInt())) return static_cast<double>(n);
        }
        return std::nullopt;
    }
    std::string text(std::size_t file, const char* key) const {
        const cv::FileNode n = (*files_[file])[key];
        return n.isString() ? static_cast<std::string>(n) : std::string();
    }
    std::string joined() const {
        std::string s;
        for (const auto& p : paths_) s += (s.empty() ? "" : " + ") + p;
        return s;
    }
    const std::string& path(std::size_t i) const { return paths_[i]; }
    std::size_t size() const { return files_.size(); }

private:
    std::vector<std::string> paths_;
    std::vector<std::unique_ptr<cv::FileStorage>> files_;
};

inline cv::Mat distortion_row(const cv::Mat& d, const std::string& source, const char* key) {
    const std::size_t n = d.total();
    if (n != 0 && n != 4 && n != 5 && n != 8 && n != 12 && n != 14)
        fail(source, std::string(key) + " has " + std::to_string(n) + " coefficients, expected 4, 5, 8, 12 or 14");
    return d.reshape(1, 1).clone();
}

inline cv::Matx33d mat33(const cv::Mat& m) { return cv::Matx33d(m.reshape(1, 3)); }
inline cv::Matx34d mat34(const cv::Mat& m) { return cv::Matx34d(m.reshape(1, 3)); }

// Extrinsics from a rectification (K, D, R_rect, P per camera), as ORB-SLAM2 and ROS store it:
// X_rect_l = R1 X_l, X_rect_r = R2 X_r = X_rect_l + (Tx, 0, 0) with Tx = P2[0,3] / P2[0,0].
inline void extrinsics_from_rectification(StereoCalibration& c) {
    const cv::Vec3d t_rect(c.P2(0, 3) / c.P2(0, 0), c.P2(1, 3) / c.P2(1, 1), 0.0);
    c.R = c.R2.t() * c.R1;
    c.T = c.R2.t() * t_rect;
}

// The readers of each format; the ROS reader reads plain YAML, the others cv::FileStorage.
StereoCalibration read_opencv(const KeySource& ks);
StereoCalibration read_asl(const KeySource& ks);
StereoCalibration read_orbslam(const KeySource& ks);
StereoCalibration read_ros(const std::vector<std::string>& paths);

// The checks of what a reader gave, and T scaled to metres (checks.cpp); throws CalibrationError.
StereoCalibration finish(StereoCalibration c, const CalibrationOptions& options);

}  // namespace roomsense::hal::calibration_detail
