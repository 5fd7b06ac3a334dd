#include "hal/calibration/calibration_internal.hpp"

#include <cmath>

namespace roomsense::hal::calibration_detail {
namespace {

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
    cam.K = cv::Matx33d(intr.at<double>(0), 0, intr.at<double>(2), 0, intr.at<double>(1), intr.at<double>(3), 0, 0, 1);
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

}  // namespace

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

}  // namespace roomsense::hal::calibration_detail
