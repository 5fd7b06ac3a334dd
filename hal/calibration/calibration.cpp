#include "hal/calibration/calibration.hpp"
#include "hal/format.hpp"

#include <opencv2/core/persistence.hpp>
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>
#include <string_view>

namespace roomsense::hal {
namespace {

std::string fmt(const char* format, double a) {
    char buf[64];
    std::snprintf(buf, sizeof buf, format, a);
    return buf;
}

[[noreturn]] void fail(const std::string& source, const std::string& what) {
    throw CalibrationError("calibration " + source + ": " + what);
}

// An image side given as a number; one beyond int is refused here (converting it would be undefined).
int image_side(double v, const std::string& source, const char* key) {
    if (!(v >= -2147483648.0 && v <= 2147483647.0))
        fail(source, std::string(key) + " " + fmt("%g", v) + " is not an image size");
    return static_cast<int>(v);
}

// cv::read sizes an !!opencv-matrix from rows and cols (or an n-d "sizes" list) before it counts the
// data: a header is handed to it only when the data fills rows x cols x the channels of dt exactly, so
// that a typo ("cols: u" reads as INT_MAX) cannot make it ask for gigabytes.
bool matrix_header_fits(const cv::FileNode& node) {
    const cv::FileNode rows = node["rows"], cols = node["cols"], dt = node["dt"], data = node["data"];
    if (!rows.isInt() || !cols.isInt() || !dt.isString() || !data.isSeq()) return false;
    const std::string type = static_cast<std::string>(dt);  // "d", "f", "3d": channels, then the element type
    std::size_t i = 0;
    long long channels = 0;
    while (i < type.size() && type[i] >= '0' && type[i] <= '9' && channels <= CV_CN_MAX)
        channels = channels * 10 + (type[i++] - '0');
    if (i == 0) channels = 1;
    if (channels < 1 || channels > CV_CN_MAX || i + 1 != type.size() ||
        std::string_view("ucwsifdh").find(type[i]) == std::string_view::npos)
        return false;
    const long long r = static_cast<int>(rows), c = static_cast<int>(cols);
    const auto n = static_cast<long long>(data.size());
    return r > 0 && c > 0 && r * c <= n && r * c * channels == n;
}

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
            fail(path, "line " + std::to_string(number) + ": more after the end of the YAML document (a '...' line or "
                       "one indented less than the first): a calibration file holds one document");
        ended = first == indent && line.compare(first, 3, "...") == 0;
    }
}

// ---------------------------------------------------------------------------------------------
// Reading numbers from cv::FileStorage nodes in the three shapes real files use: an
// !!opencv-matrix, a plain YAML sequence (thaytan's T), or a {rows, cols, data} map without a
// type tag (ASL's T_BS).
std::optional<cv::Mat> node_matrix(const cv::FileNode& node) {
    if (node.empty() || node.isNone()) return std::nullopt;
    cv::Mat m;
    if (node.isMap()) {
        if (!node["dt"].empty()) {
            if (!matrix_header_fits(node)) return std::nullopt;
            try {
                node >> m;  // throws on a malformed !!opencv-matrix (missing data, wrong count, ...)
            } catch (const cv::Exception&) {
                return std::nullopt;
            }
            if (m.empty()) return std::nullopt;
            m.convertTo(m, CV_64F);
            return m;
        }
        const cv::FileNode data = node["data"];
        if (data.empty() || !data.isSeq()) return std::nullopt;
        std::vector<double> values;
        for (const auto& v : data) {
            if (!v.isReal() && !v.isInt()) return std::nullopt;
            values.push_back(static_cast<double>(v));
        }
        const int rows = node["rows"].empty() ? 1 : static_cast<int>(node["rows"]);
        const int cols = node["cols"].empty() ? static_cast<int>(values.size()) : static_cast<int>(node["cols"]);
        if (rows <= 0 || cols <= 0 || static_cast<std::size_t>(rows) * cols != values.size()) return std::nullopt;
        return cv::Mat(values, true).reshape(1, rows);
    }
    if (node.isSeq()) {
        std::vector<double> values;
        for (const auto& v : node) {
            if (!v.isReal() && !v.isInt()) return std::nullopt;
            values.push_back(static_cast<double>(v));
        }
        if (values.empty()) return std::nullopt;
        return cv::Mat(values, true).reshape(1, 1);
    }
    if (node.isReal() || node.isInt()) return cv::Mat(1, 1, CV_64F, cv::Scalar(static_cast<double>(node)));
    return std::nullopt;
}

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
                fail(p, std::string("not readable as OpenCV FileStorage YAML/XML (the parser failed: ") + e.what() +
                            ")");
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

cv::Mat distortion_row(const cv::Mat& d, const std::string& source, const char* key) {
    const std::size_t n = d.total();
    if (n != 0 && n != 4 && n != 5 && n != 8 && n != 12 && n != 14)
        fail(source, std::string(key) + " has " + std::to_string(n) + " coefficients, expected 4, 5, 8, 12 or 14");
    return d.reshape(1, 1).clone();
}

cv::Matx33d mat33(const cv::Mat& m) { return cv::Matx33d(m.reshape(1, 3)); }
cv::Matx34d mat34(const cv::Mat& m) { return cv::Matx34d(m.reshape(1, 3)); }

// Extrinsics from a rectification (K, D, R_rect, P per camera), as ORB-SLAM2 and ROS store it:
// X_rect_l = R1 X_l, X_rect_r = R2 X_r = X_rect_l + (Tx, 0, 0) with Tx = P2[0,3] / P2[0,0].
void extrinsics_from_rectification(StereoCalibration& c) {
    const cv::Vec3d t_rect(c.P2(0, 3) / c.P2(0, 0), c.P2(1, 3) / c.P2(1, 1), 0.0);
    c.R = c.R2.t() * c.R1;
    c.T = c.R2.t() * t_rect;
}

// ---------------------------------------------------------------------------------------------
StereoCalibration read_opencv(const KeySource& ks) {
    StereoCalibration c;
    c.source = ks.joined();
    c.format = ks.size() == 1 ? "opencv-stereo" : "opencv-intrinsics+extrinsics";
    const char* k1 = ks.has("M1") ? "M1" : "K1";
    const char* k2 = ks.has("M2") ? "M2" : "K2";
    c.M1 = mat33(ks.require(k1, 3, 3));
    c.M2 = mat33(ks.require(k2, 3, 3));
    c.D1 = distortion_row(ks.require("D1", 0, 0), c.source, "D1");
    c.D2 = distortion_row(ks.require("D2", 0, 0), c.source, "D2");
    if (!ks.has("R") || !ks.has("T")) {
        fail(c.source, std::string("has the intrinsics (") + k1 + " D1 " + k2 +
                           " D2) but no stereo extrinsics R and T: give the extrinsics.yml that "
                           "stereo calibration wrote beside it");
    }
    c.R = mat33(ks.require("R", 3, 3));
    const cv::Mat t = ks.require("T", 3, 1);
    c.T = cv::Vec3d(t.at<double>(0), t.at<double>(1), t.at<double>(2));
    if (ks.has("R1") || ks.has("P1")) {
        c.has_rectification = true;
        c.R1 = mat33(ks.require("R1", 3, 3));
        c.R2 = mat33(ks.require("R2", 3, 3));
        c.P1 = mat34(ks.require("P1", 3, 4));
        c.P2 = mat34(ks.require("P2", 3, 4));
    }
    if (ks.has("Q")) {
        c.has_Q = true;
        c.Q = cv::Matx44d(ks.require("Q", 4, 4).reshape(1, 4));
    }
    const auto w = ks.number("image_width"), h = ks.number("image_height");
    if (w && h)
        c.image_size = cv::Size(image_side(*w, c.source, "image_width"), image_side(*h, c.source, "image_height"));
    // The same intrinsics in both files of a pair must agree.
    if (ks.size() == 2) {
        for (const char* key : {k1, k2}) {
            if (ks.has_in(0, key) && ks.has_in(1, key)) {
                KeySource first({ks.path(0)}), second({ks.path(1)});
                const double diff = cv::norm(first.require(key, 3, 3) - second.require(key, 3, 3), cv::NORM_INF);
                if (diff > 1e-6 * std::max(1.0, cv::norm(first.require(key, 3, 3), cv::NORM_INF)))
                    fail(c.source, std::string(key) + " differs between the two files (by " + fmt("%.3g", diff) + ")");
            }
        }
    }
    return c;
}

// ASL / EuRoC sensor.yaml, one per camera: pinhole + radial-tangential, T_BS = body <- sensor.
struct AslCamera {
    cv::Matx33d K;
    cv::Mat D;
    cv::Matx44d T_BS;
    cv::Size size;
};

AslCamera read_asl_camera(const KeySource& ks, std::size_t file) {
    const std::string& path = ks.path(file);
    KeySource one({path});
    const std::string model = ks.text(file, "camera_model");
    if (model != "pinhole") fail(path, "camera_model is '" + model + "', only 'pinhole' is supported");
    const std::string dist_model = ks.text(file, "distortion_model");
    AslCamera cam;
    const cv::Mat intr = one.require("intrinsics", 1, 4);
    cam.K = cv::Matx33d(intr.at<double>(0), 0, intr.at<double>(2), 0, intr.at<double>(1), intr.at<double>(3), 0, 0,
                        1);
    const cv::Mat d = one.require("distortion_coefficients", 0, 0);
    if (dist_model == "radial-tangential" || dist_model == "radtan" || dist_model == "plumb_bob") {
        cam.D = distortion_row(d, path, "distortion_coefficients");
    } else if (dist_model == "equidistant" || dist_model == "fisheye") {
        fail(path, "distortion_model '" + dist_model +
                       "' (fisheye) is not supported: roomsense rectifies pinhole radial-tangential cameras");
    } else {
        fail(path, "distortion_model '" + dist_model + "' is unknown, expected 'radial-tangential'");
    }
    cam.T_BS = cv::Matx44d(one.require("T_BS", 4, 4).reshape(1, 4));
    const cv::Mat res = one.require("resolution", 1, 2);
    cam.size =
        cv::Size(image_side(res.at<double>(0), path, "resolution"), image_side(res.at<double>(1), path, "resolution"));
    return cam;
}

StereoCalibration read_asl(const KeySource& ks) {
    StereoCalibration c;
    c.source = ks.joined();
    c.format = "asl-sensor";
    if (ks.size() != 2) fail(c.source, "an ASL sensor.yaml describes one camera: give cam0 and cam1 sensor.yaml");
    const AslCamera left = read_asl_camera(ks, 0), right = read_asl_camera(ks, 1);
    for (const AslCamera* cam : {&left, &right}) {
        const cv::Matx44d& t = cam->T_BS;
        if (std::abs(t(3, 0)) + std::abs(t(3, 1)) + std::abs(t(3, 2)) > 1e-9 || std::abs(t(3, 3) - 1) > 1e-9)
            fail(c.source, "T_BS last row is not [0 0 0 1]");
    }
    if (left.size != right.size)
        fail(c.source, "the two cameras have different resolutions (" + std::to_string(left.size.width) + "x" +
                           std::to_string(left.size.height) + " and " + std::to_string(right.size.width) + "x" +
                           std::to_string(right.size.height) + ")");
    // T_cam1_cam0 = inv(T_BS1) * T_BS0 maps left-camera points into the right camera: OpenCV's R, T.
    const cv::Matx44d T_10 = right.T_BS.inv(cv::DECOMP_SVD) * left.T_BS;
    c.R = T_10.get_minor<3, 3>(0, 0);
    c.T = cv::Vec3d(T_10(0, 3), T_10(1, 3), T_10(2, 3));
    c.M1 = left.K;
    c.M2 = right.K;
    c.D1 = left.D;
    c.D2 = right.D;
    c.image_size = left.size;
    return c;
}

// ORB-SLAM2 stereo settings: LEFT.K/D/R/P + RIGHT.K/D/R/P (a full rectification), or only
// Camera.fx fy cx cy bf for images that are already rectified (the KITTI settings).
StereoCalibration read_orbslam(const KeySource& ks) {
    StereoCalibration c;
    c.source = ks.joined();
    c.format = "orbslam2";
    const auto w = ks.number("Camera.width"), h = ks.number("Camera.height");
    if (w && h)
        c.image_size = cv::Size(image_side(*w, c.source, "Camera.width"), image_side(*h, c.source, "Camera.height"));
    if (ks.has("LEFT.K")) {
        c.M1 = mat33(ks.require("LEFT.K", 3, 3));
        c.M2 = mat33(ks.require("RIGHT.K", 3, 3));
        c.D1 = distortion_row(ks.require("LEFT.D", 0, 0), c.source, "LEFT.D");
        c.D2 = distortion_row(ks.require("RIGHT.D", 0, 0), c.source, "RIGHT.D");
        c.R1 = mat33(ks.require("LEFT.R", 3, 3));
        c.R2 = mat33(ks.require("RIGHT.R", 3, 3));
        c.P1 = mat34(ks.require("LEFT.P", 3, 4));
        c.P2 = mat34(ks.require("RIGHT.P", 3, 4));
        c.has_rectification = true;
        const auto lw = ks.number("LEFT.width"), lh = ks.number("LEFT.height");
        if (lw && lh)
            c.image_size = cv::Size(image_side(*lw, c.source, "LEFT.width"), image_side(*lh, c.source, "LEFT.height"));
        extrinsics_from_rectification(c);
        return c;
    }
    const auto fx = ks.number("Camera.fx"), fy = ks.number("Camera.fy"), cx = ks.number("Camera.cx"),
               cy = ks.number("Camera.cy"), bf = ks.number("Camera.bf");
    if (!fx || !fy || !cx || !cy || !bf) fail(c.source, "ORB-SLAM2 settings need Camera.fx fy cx cy and bf");
    c.format = "orbslam2-rectified";
    c.M1 = c.M2 = cv::Matx33d(*fx, 0, *cx, 0, *fy, *cy, 0, 0, 1);
    const double k1 = ks.number("Camera.k1").value_or(0), k2 = ks.number("Camera.k2").value_or(0),
                 p1 = ks.number("Camera.p1").value_or(0), p2 = ks.number("Camera.p2").value_or(0);
    c.D1 = (cv::Mat_<double>(1, 4) << k1, k2, p1, p2);
    c.D2 = cv::Mat::zeros(1, 4, CV_64F);  // ORB-SLAM2 undistorts only the left image's keypoints
    c.R = cv::Matx33d::eye();
    c.T = cv::Vec3d(-*bf / *fx, 0, 0);
    return c;
}

// ROS camera_info YAML (plain YAML, which cv::FileStorage does not read): one file per camera.
struct RosCamera {
    cv::Matx33d K, R;
    cv::Matx34d P;
    cv::Mat D;
    cv::Size size;
};

cv::Mat ros_matrix(const YAML::Node& root, const char* key, int rows, int cols, const std::string& path) {
    const YAML::Node n = root[key];
    if (!n || !n["data"] || !n["data"].IsSequence()) fail(path, std::string("missing key ") + key + ".data");
    std::vector<double> v;
    for (const auto& e : n["data"]) v.push_back(e.as<double>());
    if (rows > 0 && v.size() != static_cast<std::size_t>(rows * cols))
        fail(path, std::string("key ") + key + " has " + std::to_string(v.size()) + " elements, expected " +
                       std::to_string(rows) + "x" + std::to_string(cols));
    cv::Mat m = cv::Mat(v, true);
    return rows > 0 ? m.reshape(1, rows) : m.reshape(1, 1);
}

RosCamera read_ros_camera(const std::string& path) {
    YAML::Node root;
    try {
        root = YAML::LoadFile(path);
    } catch (const YAML::Exception& e) {
        fail(path, std::string("not a calibration file: neither OpenCV FileStorage (YAML/XML) nor ROS camera_info "
                               "YAML (") + e.what() + ")");
    }
    if (!root.IsMap() || !root["camera_matrix"] || !root["projection_matrix"])
        fail(path, "not a calibration: expected OpenCV FileStorage or ROS camera_info keys");
    RosCamera cam;
    try {
        cam.K = mat33(ros_matrix(root, "camera_matrix", 3, 3, path));
        cam.R = mat33(ros_matrix(root, "rectification_matrix", 3, 3, path));
        cam.P = mat34(ros_matrix(root, "projection_matrix", 3, 4, path));
        cam.D = distortion_row(ros_matrix(root, "distortion_coefficients", 0, 0, path), path,
                               "distortion_coefficients");
        const std::string model = root["distortion_model"] ? root["distortion_model"].as<std::string>() : "plumb_bob";
        if (model != "plumb_bob" && model != "rational_polynomial")
            fail(path, "distortion_model '" + model + "' is not supported, expected plumb_bob or rational_polynomial");
        cam.size = cv::Size(root["image_width"].as<int>(0), root["image_height"].as<int>(0));
    } catch (const YAML::Exception& e) {
        fail(path, std::string("bad value (") + e.what() + ")");
    }
    return cam;
}

StereoCalibration read_ros(const std::vector<std::string>& paths) {
    StereoCalibration c;
    c.source = paths[0] + (paths.size() > 1 ? " + " + paths[1] : "");
    c.format = "ros-camera-info";
    if (paths.size() != 2) {
        read_ros_camera(paths[0]);  // a file that is no camera_info at all is told so, not taken for one
        fail(c.source, "a ROS camera_info file describes one camera: give left and right");
    }
    const RosCamera l = read_ros_camera(paths[0]), r = read_ros_camera(paths[1]);
    if (l.size != r.size) fail(c.source, "the two camera_info files have different image sizes");
    c.M1 = l.K;
    c.M2 = r.K;
    c.D1 = l.D;
    c.D2 = r.D;
    c.R1 = l.R;
    c.R2 = r.R;
    c.P1 = l.P;
    c.P2 = r.P;
    c.has_rectification = true;
    c.image_size = l.size;
    extrinsics_from_rectification(c);
    return c;
}

bool is_filestorage(const std::string& path) {
    try {
        cv::FileStorage fs;
        return fs.open(path, cv::FileStorage::READ);
    } catch (const cv::Exception&) {
        return false;
    } catch (const std::exception& e) {
        // OpenCV's parser lets others out too: std::length_error for an empty key in a flow map.
        fail(path,
             std::string("not readable as OpenCV FileStorage YAML/XML (the parser failed: ") + e.what() + ")");
    }
}

// ---------------------------------------------------------------------------------------------
// Checks
bool finite(const cv::Mat& m) { return m.empty() || cv::checkRange(m); }
template <int R, int C>
bool finite(const cv::Matx<double, R, C>& m) {
    for (int i = 0; i < R * C; ++i)
        if (!std::isfinite(m.val[i])) return false;
    return true;
}

double rotation_error(const cv::Matx33d& R) { return cv::norm(R.t() * R - cv::Matx33d::eye(), cv::NORM_INF); }

double rotation_angle_deg(const cv::Matx33d& R) {
    const double c = std::clamp((cv::trace(R) - 1.0) / 2.0, -1.0, 1.0);
    return std::acos(c) * 180.0 / CV_PI;
}

void check_intrinsics(const cv::Matx33d& K, const char* name, std::vector<std::string>& problems) {
    if (!finite(K)) {
        problems.push_back(std::string(name) + " has non-finite entries");
        return;
    }
    if (K(0, 0) <= 0 || K(1, 1) <= 0)
        problems.push_back(std::string(name) + " focal lengths must be positive (fx " + fmt("%g", K(0, 0)) + ", fy " +
                           fmt("%g", K(1, 1)) + ")");
    if (std::abs(K(2, 0)) > 1e-9 || std::abs(K(2, 1)) > 1e-9 || std::abs(K(2, 2) - 1) > 1e-9 ||
        std::abs(K(1, 0)) > 1e-9)
        problems.push_back(std::string(name) + " is not a camera matrix (expected [fx s cx; 0 fy cy; 0 0 1])");
}

void check_rotation(const cv::Matx33d& R, const char* name, std::vector<std::string>& problems) {
    if (!finite(R)) {
        problems.push_back(std::string(name) + " has non-finite entries");
        return;
    }
    const double err = rotation_error(R);
    if (err > 1e-4 || cv::determinant(R) < 0)
        problems.push_back(std::string(name) + " is not a rotation (|R^T R - I| = " + fmt("%.3g", err) + ", det " +
                           fmt("%.4f", cv::determinant(R)) + ")");
}

}  // namespace

namespace {

// Every internal-consistency problem, in whatever units the file uses.
std::vector<std::string> consistency_problems(const StereoCalibration& c) {
    std::vector<std::string> problems;
    check_intrinsics(c.M1, "M1 (left camera matrix)", problems);
    check_intrinsics(c.M2, "M2 (right camera matrix)", problems);
    if (!finite(c.D1) || !finite(c.D2)) problems.push_back("distortion coefficients have non-finite entries");
    check_rotation(c.R, "R", problems);
    if (!finite(c.T)) problems.push_back("T has non-finite entries");
    const double baseline = c.baseline_m();
    if (finite(c.T) && baseline <= 0) problems.push_back("baseline is 0 (T = [0, 0, 0])");
    // OpenCV's T maps left-camera points into the right camera, so the right camera's centre in the left
    // frame is -R^T T; it must lie to the right (x > 0). A flipped sign or exchanged files put it left.
    if (finite(c.T) && finite(c.R) && baseline > 0) {
        const cv::Vec3d right_centre = -(c.R.t() * c.T);
        if (right_centre[0] <= 0)
            problems.push_back("T puts the second camera " + fmt("%.6g", -right_centre[0]) +
                               " to the LEFT of the first (T[0] = " + fmt("%.6g", c.T[0]) +
                               ", expected < 0 for a left-right rig): the sign of T is flipped, or the left and "
                               "right cameras are exchanged");
    }

    if (c.has_rectification) {
        check_rotation(c.R1, "R1", problems);
        check_rotation(c.R2, "R2", problems);
        if (!finite(c.P1) || !finite(c.P2)) {
            problems.push_back("P1/P2 have non-finite entries");
        } else if (c.P1(0, 0) <= 0 || c.P2(0, 0) <= 0) {
            problems.push_back("P1/P2 focal lengths must be positive");
        } else {
            const double tx = c.P2(0, 3) / c.P2(0, 0);
            if (std::abs(c.P2(1, 3)) > 1e-6 * std::abs(c.P2(0, 3)) + 1e-9)
                problems.push_back("P2 has a vertical offset (a vertical stereo rig): only left-right rigs are supported");
            if (std::abs(c.P1(0, 3)) > 1e-9 || std::abs(c.P1(1, 3)) > 1e-9)
                problems.push_back("P1 has a translation: P1 must be the left (reference) camera");
            if (std::abs(c.P1(1, 2) - c.P2(1, 2)) > 1e-3 || std::abs(c.P1(1, 1) - c.P2(1, 1)) > 1e-3)
                problems.push_back("P1 and P2 differ in fy or cy: rows of the rectified pair would not align");
            if (std::abs(std::abs(tx) - baseline) > 0.01 * baseline)
                problems.push_back("P2 implies a baseline of " + fmt("%.6g", std::abs(tx)) + " but |T| is " +
                                   fmt("%.6g", baseline));
            if (tx >= 0) problems.push_back("P2[0][3] must be negative for a left-right rig (right camera on the right)");
            // Rectified cameras share one orientation: R2 * R * R1^T is the identity.
            if (rotation_error(c.R1) < 1e-3 && rotation_error(c.R2) < 1e-3) {
                const double angle = rotation_angle_deg(c.R2 * c.R * c.R1.t());
                if (angle > 0.05)
                    problems.push_back("R1/R2 do not rectify R (residual rotation " + fmt("%.3f", angle) + " deg)");
            }
            if (c.has_Q) {
                // What stereoRectify writes for this P1/P2 (OpenCV documentation of stereoRectify).
                const cv::Matx44d q_expected(1, 0, 0, -c.P1(0, 2), 0, 1, 0, -c.P1(1, 2), 0, 0, 0, c.P1(0, 0), 0, 0,
                                             -1.0 / tx, (c.P1(0, 2) - c.P2(0, 2)) / tx);
                std::string worst;
                double worst_err = 0;
                for (int i = 0; i < 4; ++i)
                    for (int j = 0; j < 4; ++j) {
                        const double e = std::abs(c.Q(i, j) - q_expected(i, j));
                        // Row 3 holds 1/Tx-sized terms: compare relative to 1/Tx, i.e. to 1/1000 px of cx.
                        const double tol = i == 3 ? 1e-3 * (std::abs(q_expected(i, j)) + std::abs(q_expected(3, 2)))
                                                  : 1e-3 * std::max(1.0, std::abs(q_expected(i, j)));
                        if (e > tol && e > worst_err) {
                            worst_err = e;
                            worst = "Q[" + std::to_string(i) + "][" + std::to_string(j) + "] is " +
                                    fmt("%.6g", c.Q(i, j) + 0.0) + " but P1/P2 give " +
                                    fmt("%.6g", q_expected(i, j) + 0.0);
                        }
                    }
                if (!worst.empty())
                    problems.push_back("Q does not match P1/P2: " + worst + " (cx1 " + fmt("%.6g", c.P1(0, 2)) +
                                       ", cx2 " + fmt("%.6g", c.P2(0, 2)) + ", Tx " + fmt("%.6g", tx) +
                                       "); Q was written for another rectification");
            }
        }
    }
    if (c.image_size.width > 0 && c.image_size.height > 0) {
        for (const auto* K : {&c.M1, &c.M2}) {
            const double cx = (*K)(0, 2), cy = (*K)(1, 2);
            if (cx <= 0 || cy <= 0 || cx >= c.image_size.width || cy >= c.image_size.height) {
                problems.push_back("principal point (" + fmt("%.1f", cx) + ", " + fmt("%.1f", cy) + ") lies outside the " +
                                   std::to_string(c.image_size.width) + "x" + std::to_string(c.image_size.height) +
                                   " image");
                break;
            }
        }
    } else if (c.image_size.width != 0 || c.image_size.height != 0) {
        problems.push_back("image size " + std::to_string(c.image_size.width) + "x" +
                           std::to_string(c.image_size.height) + " is not positive");
    }
    return problems;
}

// A baseline outside the plausible range: T is not in metres.
void baseline_problems(const StereoCalibration& c, const CalibrationOptions& options,
                       std::vector<std::string>& problems) {
    const double baseline = c.baseline_m();
    if (baseline > 0 && std::isfinite(baseline) &&
        (baseline < options.min_baseline_m || baseline > options.max_baseline_m)) {
        std::string hint = baseline > options.max_baseline_m && baseline / 1000.0 <= options.max_baseline_m
                               ? " (T looks like millimetres: " + options.translation_scale_hint + ")"
                               : "";
        problems.push_back("baseline " + fmt("%.6g", baseline) + " m is outside " + fmt("%g", options.min_baseline_m) +
                           ".." + fmt("%g", options.max_baseline_m) + " m: T must be in metres" + hint);
    }
}

void fail_on(const StereoCalibration& c, const std::vector<std::string>& problems) {
    if (problems.empty()) return;
    std::string msg;
    for (const auto& p : problems) msg += (msg.empty() ? "" : "; ") + p;
    fail(c.source, msg);
}

}  // namespace

void validate_calibration(const StereoCalibration& c, const CalibrationOptions& options) {
    std::vector<std::string> problems = consistency_problems(c);
    baseline_problems(c, options, problems);
    fail_on(c, problems);
}

namespace {
StereoCalibration read_any(const std::vector<std::string>& paths);
StereoCalibration finish(StereoCalibration c, const CalibrationOptions& options);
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
        fail(paths.size() == 1 ? paths[0] : paths[0] + " + " + paths[1], std::string("malformed YAML (") + e.what() + ")");
    }
    return finish(std::move(c), options);
}

namespace {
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
            fail(ks.joined(), "a single-camera calibration (camera_matrix), not a stereo one: "
                              "expected M1 D1 M2 D2 R T");
        } else if (ks.has("imagelist") || ks.has("images")) {
            fail(ks.joined(), "an image list, not a calibration");
        } else {
            fail(ks.joined(), "no stereo calibration found: expected M1 D1 M2 D2 R T (OpenCV stereo calibration), "
                              "T_BS + intrinsics (ASL sensor.yaml), LEFT.K/RIGHT.K (ORB-SLAM2) or ROS camera_info");
        }
    }
    return c;
}

StereoCalibration finish(StereoCalibration c, const CalibrationOptions& options) {
    // Consistency is checked in the file's own units, so messages quote the file's numbers; then T
    // (and P2, Q with it) is scaled to metres and the baseline checked for plausibility.
    std::vector<std::string> problems = consistency_problems(c);
    const double s = options.translation_scale_to_m;
    if (!(s > 0) || !std::isfinite(s))
        throw CalibrationError("config key calibration.translation_scale_to_m must be > 0, got " + fmt("%g", s));
    if (s != 1.0) {
        c.T *= s;
        c.P2(0, 3) *= s;
        c.P2(1, 3) *= s;
        c.Q(3, 2) /= s;
        c.Q(3, 3) /= s;
    }
    baseline_problems(c, options, problems);
    fail_on(c, problems);
    return c;
}
}  // namespace

void check_image_size(StereoCalibration& calib, cv::Size frame_size, const std::string& frame_description) {
    if (calib.image_size.width == 0 && calib.image_size.height == 0) {
        calib.image_size = frame_size;
        const double cx = calib.M1(0, 2), cy = calib.M1(1, 2);
        if (cx <= 0 || cy <= 0 || cx >= frame_size.width || cy >= frame_size.height)
            fail(calib.source, "principal point (" + fmt("%.1f", cx) + ", " + fmt("%.1f", cy) + ") lies outside the " +
                                   std::to_string(frame_size.width) + "x" + std::to_string(frame_size.height) +
                                   " frames (" + frame_description + "): the calibration is for another camera");
        return;
    }
    if (calib.image_size != frame_size)
        fail(calib.source, "image size " + std::to_string(calib.image_size.width) + "x" +
                               std::to_string(calib.image_size.height) + " does not match the frames, " +
                               std::to_string(frame_size.width) + "x" + std::to_string(frame_size.height) + " (" +
                               frame_description + ")");
}

std::string describe(const StereoCalibration& c) {
    return format_text(
                  "%s (%s): %dx%d, fx %.2f fy %.2f, baseline %.4f m, %zu+%zu distortion coefficients, %s", c.source.c_str(),
                  c.format.c_str(), c.image_size.width, c.image_size.height, c.M1(0, 0), c.M1(1, 1), c.baseline_m(),
                  c.D1.total(), c.D2.total(), c.has_rectification ? "rectification given" : "rectification computed");
}

}  // namespace roomsense::hal
