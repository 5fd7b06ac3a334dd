// Calibration readers and checks, on every real file in ../shared/data/calib and on broken ones.
#include "hal/calibration/calibration.hpp"
#include "tests/support/test_support.hpp"

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>

#include <fstream>

using roomsense::hal::CalibrationError;
using roomsense::hal::CalibrationOptions;
using roomsense::hal::read_calibration;
using roomsense::hal::StereoCalibration;
using roomsense::testing::data_dir;
using roomsense::testing::ScratchDir;

namespace {

std::string calib(const std::string& rel) { return (data_dir() / "calib" / rel).string(); }

std::string error_of(const std::vector<std::string>& files, const CalibrationOptions& opt = {}) {
    try {
        read_calibration(files, opt);
    } catch (const CalibrationError& e) {
        const std::string msg = e.what();
        EXPECT_EQ(msg.find('\n'), std::string::npos) << "a calibration error is one line: " << msg;
        return msg;
    }
    ADD_FAILURE() << "accepted: " << files[0];
    return "";
}

double angle_deg(const cv::Matx33d& a, const cv::Matx33d& b) {
    const cv::Matx33d d = a * b.t();
    return std::acos(std::clamp((cv::trace(d) - 1) / 2, -1.0, 1.0)) * 180 / CV_PI;
}

CalibrationOptions millimetres() {
    CalibrationOptions o;
    o.translation_scale_to_m = 0.001;
    return o;
}

}  // namespace

TEST(CalibrationRealFiles, OrbSlamEuRoCRectification) {
    REQUIRE_SHARED_DATA();
    const StereoCalibration c = read_calibration({calib("orbslam2/EuRoC.yaml")}, {});
    EXPECT_EQ(c.format, "orbslam2");
    EXPECT_EQ(c.image_size, cv::Size(752, 480));
    EXPECT_TRUE(c.has_rectification);
    EXPECT_NEAR(c.baseline_m(), 47.90639384423901 / 435.2046959714599, 1e-9);  // Camera.bf / fx
}

TEST(CalibrationRealFiles, OrbSlamKittiPreRectified) {
    REQUIRE_SHARED_DATA();
    const StereoCalibration c = read_calibration({calib("orbslam2/KITTI00-02.yaml")}, {});
    EXPECT_EQ(c.format, "orbslam2-rectified");
    EXPECT_EQ(c.image_size, cv::Size(1241, 376));
    EXPECT_NEAR(c.baseline_m(), 386.1448 / 718.856, 1e-9);
    EXPECT_NEAR(c.M1(0, 2), 607.1928, 1e-9);
}

TEST(CalibrationRealFiles, RosCameraInfoPair) {
    REQUIRE_SHARED_DATA();
    const StereoCalibration c =
        read_calibration({calib("ros_camera_info_640x480/left.yaml"), calib("ros_camera_info_640x480/right.yaml")}, {});
    EXPECT_EQ(c.format, "ros-camera-info");
    EXPECT_EQ(c.image_size, cv::Size(640, 480));
    EXPECT_NEAR(c.baseline_m(), 45.30024 / 759.36172,
                1e-4);  // the data's figure (calib/PROVENANCE-source.md), 0.0597 m
}

TEST(CalibrationRealFiles, RosSingleCameraAndIniAreRejected) {
    REQUIRE_SHARED_DATA();
    EXPECT_NE(error_of({calib("ros_camera_info_640x480/left.yaml")}).find("one camera"), std::string::npos);
    EXPECT_NE(error_of({calib("ros_camera_info_640x480/ost.txt")}).find("ost.txt"), std::string::npos);
}

TEST(CalibrationRealFiles, ThaytanExtrinsicsWithInconsistentQIsRejected) {
    REQUIRE_SHARED_DATA();
    const std::vector<std::string> files{calib("opencv_stereo_yml_thaytan/intrinsics.yml"),
                                         calib("opencv_stereo_yml_thaytan/extrinsics.yml")};
    // In the file's millimetres: the Q check and the unit check both speak.
    std::string msg = error_of(files);
    EXPECT_NE(msg.find("Q does not match P1/P2"), std::string::npos) << msg;
    EXPECT_NE(msg.find("Q[3][3] is -4.0051 but P1/P2 give 0"), std::string::npos) << msg;
    EXPECT_NE(msg.find("millimetres"), std::string::npos) << msg;
    // Scaled to metres, the Q inconsistency alone still rejects it.
    msg = error_of(files, millimetres());
    EXPECT_NE(msg.find("Q does not match P1/P2"), std::string::npos) << msg;
    EXPECT_EQ(msg.find("baseline"), std::string::npos) << msg;
}

TEST(CalibrationRealFiles, ThaytanWithoutZeroDisparityIsConsistent) {
    REQUIRE_SHARED_DATA();
    const StereoCalibration c =
        read_calibration({calib("opencv_stereo_yml_thaytan/intrinsics.yml"),
                          calib("opencv_stereo_yml_thaytan/extrinsics-without-zero-disparity.yml")},
                         millimetres());
    EXPECT_EQ(c.format, "opencv-intrinsics+extrinsics");
    EXPECT_NEAR(c.baseline_m(), 0.05979, 1e-4);
    EXPECT_TRUE(c.has_Q);
    EXPECT_EQ(c.image_size, cv::Size(0, 0));  // the files carry no size: the frames decide
}

TEST(CalibrationRealFiles, IntrinsicsOnlyAndNonCalibrationsAreRejected) {
    REQUIRE_SHARED_DATA();
    EXPECT_NE(error_of({calib("opencv_stereo_yml_thaytan/intrinsics.yml")}).find("no stereo extrinsics R and T"),
              std::string::npos);
    EXPECT_NE(error_of({calib("opencv_stereo_chessboard/intrinsics.yml")}).find("no stereo extrinsics R and T"),
              std::string::npos);
    EXPECT_NE(error_of({calib("opencv_stereo_chessboard/left_intrinsics.yml")}).find("single-camera"),
              std::string::npos);
    EXPECT_NE(error_of({calib("opencv_stereo_chessboard/calibration.yml")}).find("image list"), std::string::npos);
    EXPECT_NE(error_of({calib("opencv_stereo_chessboard/stereo_calib.xml")}).find("image list"), std::string::npos);
}

TEST(CalibrationRealFiles, EuRoCSensorYamlMatchesOrbSlamRectification) {
    REQUIRE_SHARED_DATA();
    const auto euroc = data_dir() / "euroc_v1_01_easy";
    const StereoCalibration asl =
        read_calibration({(euroc / "cam0/sensor.yaml").string(), (euroc / "cam1/sensor.yaml").string()}, {});
    EXPECT_EQ(asl.format, "asl-sensor");
    EXPECT_EQ(asl.image_size, cv::Size(752, 480));
    const StereoCalibration orb = read_calibration({calib("orbslam2/EuRoC.yaml")}, {});
    // Same rig: baseline within 0.1 %, extrinsic rotation within 0.05 degrees.
    EXPECT_NEAR(asl.baseline_m(), orb.baseline_m(), 1e-3 * orb.baseline_m());
    EXPECT_LT(angle_deg(asl.R, orb.R), 0.05);
    // Our rectification of the sensor.yaml rig orients both views as ORB-SLAM2's does.
    cv::Mat R1, R2, P1, P2, Q;
    cv::stereoRectify(asl.M1, asl.D1, asl.M2, asl.D2, asl.image_size, asl.R, asl.T, R1, R2, P1, P2, Q,
                      cv::CALIB_ZERO_DISPARITY, 0);
    EXPECT_LT(angle_deg(cv::Matx33d(R1), orb.R1), 0.05);
    EXPECT_LT(angle_deg(cv::Matx33d(R2), orb.R2), 0.05);
}

TEST(CalibrationRealFiles, DevAndMiddleburyCalibYaml) {
    REQUIRE_SHARED_DATA();
    const StereoCalibration dev = read_calibration({(data_dir() / "dev/d000/calib.yaml").string()}, {});
    EXPECT_EQ(dev.format, "opencv-stereo");
    EXPECT_EQ(dev.image_size, cv::Size(640, 480));
    EXPECT_NEAR(dev.baseline_m(), 0.05, 1e-12);
    const StereoCalibration mb = read_calibration({(data_dir() / "middlebury/cones/calib.yaml").string()}, {});
    EXPECT_NEAR(mb.baseline_m(), 0.1, 1e-9);
}

// ---------------------------------------------------------------------------------------------
// Broken files: each one rejected with a reason.
namespace {

// A consistent rectified calib.yaml with one entry replaced.
std::string dev_like(const std::string& m1_data, const std::string& t_data, const std::string& extra = "") {
    return "%YAML:1.0\n---\nimage_width: 640\nimage_height: 480\n"
           "M1: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n   data: [ " +
           m1_data +
           " ]\n"
           "D1: !!opencv-matrix\n   rows: 1\n   cols: 5\n   dt: d\n   data: [ 0., 0., 0., 0., 0. ]\n"
           "M2: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n   data: [ 400., 0., 319.5, 0., 400., 239.5, 0., "
           "0., 1. ]\n"
           "D2: !!opencv-matrix\n   rows: 1\n   cols: 5\n   dt: d\n   data: [ 0., 0., 0., 0., 0. ]\n"
           "R: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n   data: [ 1., 0., 0., 0., 1., 0., 0., 0., 1. ]\n"
           "T: !!opencv-matrix\n   rows: 3\n   cols: 1\n   dt: d\n   data: [ " +
           t_data + " ]\n" + extra;
}

const char* kGoodK = "400., 0., 319.5, 0., 400., 239.5, 0., 0., 1.";

std::string write(const ScratchDir& d, const std::string& name, const std::string& text) {
    const auto p = (d.path() / name).string();
    std::ofstream(p) << text;
    return p;
}

}  // namespace

TEST(CalibrationChecks, GoodSyntheticFileIsAccepted) {
    ScratchDir d;
    const StereoCalibration c = read_calibration({write(d, "ok.yaml", dev_like(kGoodK, "-0.06, 0., 0."))}, {});
    EXPECT_NEAR(c.baseline_m(), 0.06, 1e-12);
}

TEST(CalibrationChecks, EachProblemIsNamed) {
    ScratchDir d;
    EXPECT_NE(
        error_of({write(d, "nan.yaml", dev_like("400., 0., 319.5, 0., .nan, 239.5, 0., 0., 1.", "-0.06, 0., 0."))})
            .find("non-finite"),
        std::string::npos);
    EXPECT_NE(error_of({write(d, "zero.yaml", dev_like(kGoodK, "0., 0., 0."))}).find("baseline is 0"),
              std::string::npos);
    EXPECT_NE(
        error_of({write(d, "neg.yaml", dev_like("-400., 0., 319.5, 0., 400., 239.5, 0., 0., 1.", "-0.06, 0., 0."))})
            .find("focal lengths must be positive"),
        std::string::npos);
    EXPECT_NE(error_of({write(d, "pp.yaml", dev_like("400., 0., 919.5, 0., 400., 239.5, 0., 0., 1.", "-0.06, 0., 0."))})
                  .find("principal point"),
              std::string::npos);
    EXPECT_NE(error_of({write(d, "mm.yaml", dev_like(kGoodK, "-60., 0., 0."))}).find("looks like millimetres"),
              std::string::npos);
    const std::string bad_r =
        "%YAML:1.0\nM1: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n   data: [ 400., 0., 319.5, 0., 400., "
        "239.5, 0., 0., 1. ]\n"
        "D1: [ 0, 0, 0, 0, 0 ]\nM2: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n   data: [ 400., 0., 319.5, 0., "
        "400., 239.5, 0., 0., 1. ]\n"
        "D2: [ 0, 0, 0, 0, 0 ]\nR: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n   data: [ 2., 0., 0., 0., 1., "
        "0., 0., 0., 1. ]\n"
        "T: [ -0.06, 0, 0 ]\n";
    EXPECT_NE(error_of({write(d, "r.yaml", bad_r)}).find("R is not a rotation"), std::string::npos);
    // P2's baseline disagrees with T.
    const std::string rect =
        "R1: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n   data: [ 1., 0., 0., 0., 1., 0., 0., 0., 1. ]\n"
        "R2: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n   data: [ 1., 0., 0., 0., 1., 0., 0., 0., 1. ]\n"
        "P1: !!opencv-matrix\n   rows: 3\n   cols: 4\n   dt: d\n   data: [ 400., 0., 319.5, 0., 0., 400., 239.5, 0., "
        "0., 0., 1., 0. ]\n"
        "P2: !!opencv-matrix\n   rows: 3\n   cols: 4\n   dt: d\n   data: [ 400., 0., 319.5, -40., 0., 400., 239.5, 0., "
        "0., 0., 1., 0. ]\n";
    EXPECT_NE(
        error_of({write(d, "p2.yaml", dev_like(kGoodK, "-0.06, 0., 0.", rect))}).find("P2 implies a baseline of 0.1"),
        std::string::npos);
    EXPECT_NE(error_of({write(d, "garbage.yaml", "\x01\x02 not yaml at all {{{")}).find("garbage.yaml"),
              std::string::npos);
    EXPECT_NE(error_of({write(d, "empty.yaml", "")}).find("empty.yaml"), std::string::npos);
    EXPECT_NE(error_of({(d.path() / "missing.yaml").string()}).find("no such file"), std::string::npos);
    const std::string short_d = dev_like(kGoodK, "-0.06, 0., 0.");
    std::string three = short_d;
    three.replace(
        three.find("D1: !!opencv-matrix\n   rows: 1\n   cols: 5\n   dt: d\n   data: [ 0., 0., 0., 0., 0. ]"),
        std::string("D1: !!opencv-matrix\n   rows: 1\n   cols: 5\n   dt: d\n   data: [ 0., 0., 0., 0., 0. ]").size(),
        "D1: [ 0., 0., 0. ]");
    EXPECT_NE(error_of({write(d, "d3.yaml", three)}).find("D1 has 3 coefficients"), std::string::npos);
}

TEST(CalibrationChecks, ImageSizeMustMatchTheFrames) {
    ScratchDir d;
    StereoCalibration c = read_calibration({write(d, "ok.yaml", dev_like(kGoodK, "-0.06, 0., 0."))}, {});
    EXPECT_NO_THROW(roomsense::hal::check_image_size(c, {640, 480}, "frame"));
    try {
        roomsense::hal::check_image_size(c, {752, 480}, "cam0/data/1.png");
        ADD_FAILURE() << "size mismatch accepted";
    } catch (const CalibrationError& e) {
        EXPECT_NE(std::string(e.what()).find("image size 640x480 does not match the frames, 752x480"),
                  std::string::npos)
            << e.what();
    }
}

// ---------------------------------------------------------------------------------------------
// Found by tests/fuzz/fuzz_calib_*: headers that promise more than the file holds.
namespace {

// While it lives, the largest matrix OpenCV is asked to allocate (any over 64 MiB is refused).
class LargestAllocation : public cv::MatAllocator {
public:
    LargestAllocation() : previous_(cv::Mat::getDefaultAllocator()) { cv::Mat::setDefaultAllocator(this); }
    ~LargestAllocation() override { cv::Mat::setDefaultAllocator(previous_); }
    LargestAllocation(const LargestAllocation&) = delete;
    LargestAllocation& operator=(const LargestAllocation&) = delete;

    cv::UMatData* allocate(int dims, const int* sizes, int type, void* data, size_t* step, cv::AccessFlag flags,
                           cv::UMatUsageFlags usage) const override {
        double bytes = CV_ELEM_SIZE(type);
        for (int i = 0; i < dims; ++i) bytes *= sizes[i];
        largest_ = std::max(largest_, bytes);
        if (bytes > 64.0 * 1024 * 1024) CV_Error(cv::Error::StsNoMem, "refused by the test");
        return cv::Mat::getStdAllocator()->allocate(dims, sizes, type, data, step, flags, usage);
    }
    bool allocate(cv::UMatData* u, cv::AccessFlag flags, cv::UMatUsageFlags usage) const override {
        return cv::Mat::getStdAllocator()->allocate(u, flags, usage);
    }
    void deallocate(cv::UMatData* u) const override { cv::Mat::getStdAllocator()->deallocate(u); }
    double largest() const { return largest_; }

private:
    cv::MatAllocator* previous_;
    mutable double largest_ = 0;
};

}  // namespace

// OpenCV sizes an !!opencv-matrix from rows and cols before it counts the data: "cols: u" (read as
// INT_MAX) asked for 16 GiB. Such a header is refused before OpenCV sees it.
TEST(CalibrationChecks, MatrixHeaderThatDoesNotFitItsDataIsRefusedBeforeAllocating) {
    ScratchDir d;
    const std::string d1 = "D1: !!opencv-matrix\n   rows: 1\n   cols: 5\n";
    for (const std::string header :
         {"D1: !!opencv-matrix\n   rows: 1\n   cols: u\n", "D1: !!opencv-matrix\n   rows: 100000\n   cols: 100000\n",
          "D1: !!opencv-nd-matrix\n   sizes: [ 100000, 100000 ]\n"}) {
        std::string text = dev_like(kGoodK, "-0.06, 0., 0.");
        text.replace(text.find(d1), d1.size(), header);
        const LargestAllocation allocation;
        EXPECT_NE(error_of({write(d, "d1.yaml", text)}).find("key D1 is not a matrix"), std::string::npos) << header;
        EXPECT_LT(allocation.largest(), 1e6) << header;
    }
}

// An image size beyond int was converted to int regardless (undefined behaviour); it is refused by name.
TEST(CalibrationChecks, ImageSizeBeyondIntIsRefused) {
    ScratchDir d;
    std::string text = dev_like(kGoodK, "-0.06, 0., 0.");
    text.replace(text.find("image_width: 640"), std::string("image_width: 640").size(), "image_width: 1e30");
    EXPECT_NE(error_of({write(d, "w.yaml", text)}).find("image_width 1e+30 is not an image size"), std::string::npos);
    const std::string orbslam =
        "%YAML:1.0\nCamera.fx: 400.\nCamera.fy: 400.\nCamera.cx: 319.5\nCamera.cy: 239.5\n"
        "Camera.bf: 24.\nCamera.width: 640\nCamera.height: -1e20\n";
    EXPECT_NE(error_of({write(d, "o.yaml", orbslam)}).find("Camera.height -1e+20 is not an image size"),
              std::string::npos);
}

// OpenCV 4.6's YAML reader spins forever on a file that goes on after the end of its first document with
// anything but "---"; such a file is refused, by line, before OpenCV reads it. A final "..." is fine.
TEST(CalibrationChecks, MoreAfterTheYamlDocumentIsRefusedWithoutHanging) {
    ScratchDir d;
    const std::string good = dev_like(kGoodK, "-0.06, 0., 0.");
    const auto lines = [](const std::string& text) { return std::count(text.begin(), text.end(), '\n'); };
    EXPECT_NE(error_of({write(d, "dots.yaml", good + "...\n- extra\n")})
                  .find("line " + std::to_string(lines(good) + 2) + ": more after the end of the YAML document"),
              std::string::npos);
    EXPECT_NE(error_of({write(d, "same.yaml", good + "...- extra\n")}).find("more after the end"), std::string::npos);
    // The first content indented, a later line less so (what the fuzzer found).
    EXPECT_NE(error_of({write(d, "dedent.yaml", "%YAML:1.0\n  - a.jpg\n  - b.jpg\nx  - c.jpg\n")})
                  .find("line 4: more after the end"),
              std::string::npos);
    EXPECT_NO_THROW(read_calibration({write(d, "end.yaml", good + "... # end\n\n")}, {}));
}

// OpenCV's parser throws std::length_error on an empty key in a flow map; it comes out as a CalibrationError.
TEST(CalibrationChecks, EmptyFlowKeyIsACalibrationError) {
    ScratchDir d;
    EXPECT_NE(error_of({write(d, "key.yaml", dev_like(kGoodK, "-0.06, 0., 0.", "X: { : 3}\n"))})
                  .find("key.yaml: not readable as OpenCV FileStorage"),
              std::string::npos);
    const std::string first = write(d, "first.yaml", dev_like(kGoodK, "-0.06, 0., 0."));
    const std::string other = write(d, "other.yaml", "%YAML:1.0\nX: { : 3}\n");
    EXPECT_NE(error_of({first, other}).find("other.yaml: not readable as OpenCV FileStorage"), std::string::npos);
}

// OpenCV's XML reader follows a null pointer on a NUL byte in the file; such a file is refused before it.
TEST(CalibrationChecks, NulByteIsRefusedBeforeOpenCVReadsTheFile) {
    ScratchDir d;
    const char raw[] = "<?xml version=\0\"1.0\"?>\n<opencv_storage>\n<a>\"x\"</a>\n</opencv_storage>\n";
    const std::string xml(raw, sizeof raw - 1);
    EXPECT_NE(error_of({write(d, "nul.xml", xml)}).find("nul.xml: line 1: a NUL byte"), std::string::npos);
    std::string yaml = dev_like(kGoodK, "-0.06, 0., 0.");
    yaml[yaml.find("M2")] = '\0';
    EXPECT_NE(error_of({write(d, "nul.yaml", yaml)}).find("nul.yaml: line 15: a NUL byte"), std::string::npos);
}
