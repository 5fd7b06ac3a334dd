#include "hal/calibration/calibration_internal.hpp"

#include <yaml-cpp/yaml.h>

namespace roomsense::hal::calibration_detail {
namespace {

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
                               "YAML (") +
                       e.what() + ")");
    }
    if (!root.IsMap() || !root["camera_matrix"] || !root["projection_matrix"])
        fail(path, "not a calibration: expected OpenCV FileStorage or ROS camera_info keys");
    RosCamera cam;
    try {
        cam.K = mat33(ros_matrix(root, "camera_matrix", 3, 3, path));
        cam.R = mat33(ros_matrix(root, "rectification_matrix", 3, 3, path));
        cam.P = mat34(ros_matrix(root, "projection_matrix", 3, 4, path));
        cam.D =
            distortion_row(ros_matrix(root, "distortion_coefficients", 0, 0, path), path, "distortion_coefficients");
        const std::string model = root["distortion_model"] ? root["distortion_model"].as<std::string>() : "plumb_bob";
        if (model != "plumb_bob" && model != "rational_polynomial")
            fail(path, "distortion_model '" + model + "' is not supported, expected plumb_bob or rational_polynomial");
        cam.size = cv::Size(root["image_width"].as<int>(0), root["image_height"].as<int>(0));
    } catch (const YAML::Exception& e) {
        fail(path, std::string("bad value (") + e.what() + ")");
    }
    return cam;
}

}  // namespace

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

}  // namespace roomsense::hal::calibration_detail
