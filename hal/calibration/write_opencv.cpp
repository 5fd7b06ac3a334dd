// Writes a calibration as OpenCV stereo_calib's calib.yaml (docs/interface.md), the format replay reads.
#include "hal/calibration/calibration.hpp"

#include <stdexcept>

namespace roomsense::hal {

void write_calibration(const StereoCalibration& c, cv::Size image_size, const std::string& path) {
    cv::FileStorage fs(path, cv::FileStorage::WRITE);
    if (!fs.isOpened()) throw std::runtime_error(path + ": cannot write");
    fs << "image_width" << image_size.width << "image_height" << image_size.height << "M1" << cv::Mat(c.M1) << "D1"
       << c.D1 << "M2" << cv::Mat(c.M2) << "D2" << c.D2 << "R" << cv::Mat(c.R) << "T" << cv::Mat(c.T);
    if (c.has_rectification)
        fs << "R1" << cv::Mat(c.R1) << "R2" << cv::Mat(c.R2) << "P1" << cv::Mat(c.P1) << "P2" << cv::Mat(c.P2);
    if (c.has_Q) fs << "Q" << cv::Mat(c.Q);
    fs << "baseline_m" << c.baseline_m();
}

}  // namespace roomsense::hal
