#include "algo/depth/rectify_stage.hpp"

#include <opencv2/imgproc.hpp>

#include <stdexcept>
#include <string>

namespace roomsense::algo {
namespace {

int checked_type(int type, const char* which) {
    if (type != CV_8UC1 && type != CV_8UC3)
        throw std::invalid_argument(std::string(which) + " images must be 8-bit grey or BGR");
    return type;
}

}  // namespace

RectifyStage::RectifyStage(const RectifierConfig& cfg, StageSetup& setup, Arena& arena)
    : rectifier_(cfg, setup.rig, arena),
      left_type_(checked_type(setup.left_type, "left")),
      right_type_(checked_type(setup.right_type, "right")) {
    if (setup.rig.image_size != setup.frame_size) throw std::invalid_argument("calibration and frames differ in size");
    setup.geometry = rectifier_.geometry();
    const cv::Size size = setup.geometry.image_size;  // the processing size
    if (right_type_ == CV_8UC3) right_gray_raw_ = arena.scratch_mat(setup.frame_size, CV_8UC1, "right grey conversion");
    left_ = arena.mat(size, left_type_, "rectified left");
    left_gray_ = left_type_ == CV_8UC1 ? left_ : arena.mat(size, CV_8UC1, "rectified left grey");
    right_gray_ = arena.mat(size, CV_8UC1, "rectified right");
}

void RectifyStage::run(FrameContext& frame) {
    rectifier_.rectify_left(frame.left, left_);
    if (left_type_ == CV_8UC3) cv::cvtColor(left_, left_gray_, cv::COLOR_BGR2GRAY);
    if (right_type_ == CV_8UC3) {
        cv::cvtColor(frame.right, right_gray_raw_, cv::COLOR_BGR2GRAY);
        rectifier_.rectify_right(right_gray_raw_, right_gray_);
    } else {
        rectifier_.rectify_right(frame.right, right_gray_);
    }
    frame.rectified_left = left_;
    frame.rectified_left_gray = left_gray_;
    frame.rectified_right_gray = right_gray_;
}

void RectifyStage::images(const FrameContext& frame, ImageSink& sink) const {
    sink.image("rectified_left.png", frame.rectified_left, ImageKind::picture);
    sink.image("rectified_right.png", frame.rectified_right_gray, ImageKind::picture);
}

}  // namespace roomsense::algo
