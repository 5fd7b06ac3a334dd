// Stereo calibration as read from the files users have, with the checks that catch a wrong one.
// Readers: OpenCV stereo_calib (calib.yaml, or intrinsics.yml + extrinsics.yml), ASL/EuRoC sensor.yaml
// pairs, ORB-SLAM2 settings (LEFT./RIGHT. rectification or pre-rectified Camera.fx/bf), ROS camera_info pairs.
#pragma once

#include <opencv2/core.hpp>

#include <stdexcept>
#include <string>
#include <vector>

namespace roomsense::hal {

// Every problem with a calibration, as one line that names the file(s) and what is wrong.
class CalibrationError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

struct StereoCalibration {
    std::string source;   // the file(s) it was read from, for messages
    std::string format;   // "opencv-stereo", "opencv-intrinsics+extrinsics", "asl-sensor", "orbslam2", ...
    cv::Size image_size;  // 0x0 when the file does not say (the frames then decide)
    cv::Matx33d M1 = cv::Matx33d::eye(), M2 = cv::Matx33d::eye();
    cv::Mat D1, D2;                      // 1xN CV_64F, N in {0, 4, 5, 8, 12, 14}
    cv::Matx33d R = cv::Matx33d::eye();  // X_right = R * X_left + T
    cv::Vec3d T;                         // metres, after CalibrationOptions::translation_scale_to_m
    bool has_rectification = false;      // R1 R2 P1 P2 given by the file
    cv::Matx33d R1 = cv::Matx33d::eye(), R2 = cv::Matx33d::eye();
    cv::Matx34d P1, P2;
    bool has_Q = false;
    cv::Matx44d Q;

    double baseline_m() const { return cv::norm(T); }
};

struct CalibrationOptions {
    // Multiplies T (and the translation parts of P2 and Q) to make metres; 0.001 for a T in millimetres.
    double translation_scale_to_m = 1.0;
    // A baseline outside this range is taken for a unit error.
    double min_baseline_m = 0.005;
    double max_baseline_m = 1.0;
    // How the user sets the scale where the file's T looks like millimetres: named in that message.
    std::string translation_scale_hint = "set calibration.translation_scale_to_m=0.001";
};

// Reads and checks a stereo calibration from one file (calib.yaml, ORB-SLAM2 settings) or two
// (intrinsics.yml + extrinsics.yml; cam0 + cam1 sensor.yaml; ROS left.yaml + right.yaml), format
// detected from the content. Throws CalibrationError naming every problem found.
StereoCalibration read_calibration(const std::vector<std::string>& paths, const CalibrationOptions& options);

// The internal consistency checks read_calibration runs; throws CalibrationError.
void validate_calibration(const StereoCalibration& calib, const CalibrationOptions& options);

// Checks the calibration against the size of the frames it is used with; a calibration without a
// size takes the frames'. Throws CalibrationError.
void check_image_size(StereoCalibration& calib, cv::Size frame_size, const std::string& frame_description);

// Writes `calib` as an OpenCV stereo calib.yaml for frames of `image_size` (T in metres, rectification
// and Q where it has them). Throws std::runtime_error naming the path.
void write_calibration(const StereoCalibration& calib, cv::Size image_size, const std::string& path);

// One line for people: format, size, focal length, baseline, distortion.
std::string describe(const StereoCalibration& calib);

}  // namespace roomsense::hal
