// The V4L2 source against an in-process driver (tests/support/fake_v4l2): formats, pairing, gaps,
// error-flagged buffers, skew, stalls, unplug and replug, controls, the device listing.
#include "app/devices.hpp"
#include "app/heap_counter.hpp"
#include "hal/source/v4l2/v4l2_source.hpp"
#include "tests/support/fake_v4l2.hpp"

#include <gtest/gtest.h>

#include <linux/videodev2.h>

#include <opencv2/imgproc.hpp>

#include <chrono>
#include <cstdio>
#include <string>
#include <vector>

namespace {

using roomsense::hal::NextResult;
using roomsense::hal::StereoCalibration;
using roomsense::hal::StereoFrame;
using roomsense::hal::v4l2::ControlMode;
using roomsense::hal::v4l2::DeviceError;
using roomsense::hal::v4l2::PixelFormat;
using roomsense::hal::v4l2::V4l2Options;
using roomsense::hal::v4l2::V4l2Source;
using roomsense::testing::FakeFormat;
using roomsense::testing::FakeNodeSpec;
using roomsense::testing::FakeV4l2;

constexpr int kWidth = 160, kHeight = 120;
constexpr std::int64_t kPeriodNs = 50'000'000;  // 20 Hz

// A textured image, different per seed: what a camera sees.
cv::Mat texture(int seed, int width = kWidth, int height = kHeight, int type = CV_8UC1) {
    cv::Mat image(height, width, type);
    cv::RNG rng(static_cast<std::uint64_t>(seed) + 1);
    rng.fill(image, cv::RNG::UNIFORM, 0, 256);
    cv::GaussianBlur(image, image, {5, 5}, 1.2);
    return image;
}

FakeNodeSpec node(const std::string& path, const cv::Mat& image,
                  std::vector<std::uint32_t> fourccs = {V4L2_PIX_FMT_GREY}) {
    FakeNodeSpec spec;
    spec.path = path;
    for (const auto f : fourccs)
        spec.formats.push_back(
            FakeFormat{f, {{image.cols, image.rows}, {2 * image.cols, 2 * image.rows}}, {20.0, 10.0}});
    spec.image = image;
    return spec;
}

// A calibration without a size: the frames decide it.
StereoCalibration calibration() {
    StereoCalibration c;
    c.source = "test";
    c.format = "opencv-stereo";
    c.M1 = c.M2 = cv::Matx33d(100, 0, kWidth / 2.0, 0, 100, kHeight / 2.0, 0, 0, 1);
    c.D1 = c.D2 = cv::Mat::zeros(1, 5, CV_64F);
    c.T = {-0.06, 0, 0};
    return c;
}

V4l2Options two_nodes(PixelFormat format = PixelFormat::Auto) {
    V4l2Options o;
    o.left.path = "/dev/video0";
    o.right.path = "/dev/video1";
    o.left.width = kWidth;
    o.left.height = kHeight;
    o.left.format = format;
    o.left.frame_rate_hz = 20;
    o.left.buffers = 4;
    o.max_skew_ns = 5'000'000;
    o.stall_periods = 5;
    return o;
}

double mean_abs_diff(const cv::Mat& a, const cv::Mat& b) {
    cv::Mat d;
    cv::absdiff(a, b, d);
    return cv::mean(d.reshape(1))[0];
}

struct Rig {
    FakeV4l2 driver;
    cv::Mat left = texture(1), right = texture(2);
    Rig(std::vector<std::uint32_t> fourccs = {V4L2_PIX_FMT_GREY}) {
        driver.add_node(node("/dev/video0", left, fourccs));
        driver.add_node(node("/dev/video1", right, fourccs));
    }
};

}  // namespace

TEST(V4l2, TwoGreyNodesGivePairsAtTheCamerasTimes) {
    Rig rig;
    V4l2Source source(rig.driver, two_nodes(), calibration());
    EXPECT_EQ(source.frame_size(), cv::Size(kWidth, kHeight));
    EXPECT_EQ(source.left_type(), CV_8UC1);
    EXPECT_NE(std::string(source.description()).find("GREY 160x120 per view, 20.00 Hz, 4 buffers"), std::string::npos)
        << source.description();
    StereoFrame frame;
    std::int64_t previous_t_ns = 0;
    for (std::uint64_t k = 0; k < 10; ++k) {
        ASSERT_EQ(source.next(frame), NextResult::Frame);
        ASSERT_TRUE(frame.valid) << frame.reason;
        EXPECT_EQ(frame.sequence, k);
        EXPECT_EQ(frame.skew_ns, 0);
        if (k > 0) {
            EXPECT_EQ(frame.t_ns - previous_t_ns, kPeriodNs);
        }
        previous_t_ns = frame.t_ns;
        EXPECT_EQ(mean_abs_diff(frame.left, rig.left), 0.0);
        EXPECT_EQ(mean_abs_diff(frame.right, rig.right), 0.0);
    }
    EXPECT_EQ(source.counters().pairs, 10u);
    EXPECT_EQ(rig.driver.mapped_regions(), 8);
}

TEST(V4l2, AutoFormatTakesGreyBeforeYuyvAndMjpeg) {
    Rig rig({V4L2_PIX_FMT_MJPEG, V4L2_PIX_FMT_YUYV, V4L2_PIX_FMT_GREY});
    V4l2Source source(rig.driver, two_nodes(), calibration());
    EXPECT_NE(std::string(source.description()).find("GREY"), std::string::npos) << source.description();
}

TEST(V4l2, YuyvGivesGreyOrAColourLeftView) {
    FakeV4l2 driver;
    const cv::Mat colour = texture(3, kWidth, kHeight, CV_8UC3), right = texture(4);
    driver.add_node(node("/dev/video0", colour, {V4L2_PIX_FMT_YUYV}));
    driver.add_node(node("/dev/video1", right, {V4L2_PIX_FMT_YUYV}));
    cv::Mat grey;
    cv::cvtColor(colour, grey, cv::COLOR_BGR2GRAY);
    {
        V4l2Source source(driver, two_nodes(), calibration());
        StereoFrame frame;
        ASSERT_EQ(source.next(frame), NextResult::Frame);
        ASSERT_TRUE(frame.valid) << frame.reason;
        EXPECT_EQ(frame.left.type(), CV_8UC1);
        EXPECT_LT(mean_abs_diff(frame.left, grey), 1.5);  // Y is the luma, as BGR2GRAY's weights
        EXPECT_LT(mean_abs_diff(frame.right, right), 1.5);
    }
    V4l2Options o = two_nodes(PixelFormat::Yuyv);
    o.colour_left = true;
    V4l2Source source(driver, o, calibration());
    EXPECT_EQ(source.left_type(), CV_8UC3);
    StereoFrame frame;
    ASSERT_EQ(source.next(frame), NextResult::Frame);
    ASSERT_TRUE(frame.valid) << frame.reason;
    EXPECT_LT(mean_abs_diff(frame.left, colour), 6.0);  // chroma is shared by pixel pairs in YUYV
    EXPECT_EQ(frame.right.type(), CV_8UC1);
}

TEST(V4l2, SideBySideNodeIsSplitIntoTheTwoViews) {
    FakeV4l2 driver;
    const cv::Mat left = texture(5), right = texture(6);
    cv::Mat both;
    cv::hconcat(left, right, both);
    driver.add_node(node("/dev/video2", both, {V4L2_PIX_FMT_YUYV}));
    V4l2Options o = two_nodes();
    o.side_by_side = true;
    o.left.path = "/dev/video2";
    o.left.width = 2 * kWidth;
    V4l2Source source(driver, o, calibration());
    EXPECT_EQ(source.frame_size(), cv::Size(kWidth, kHeight));
    StereoFrame frame;
    for (int k = 0; k < 3; ++k) {
        ASSERT_EQ(source.next(frame), NextResult::Frame);
        ASSERT_TRUE(frame.valid) << frame.reason;
        EXPECT_LT(mean_abs_diff(frame.left, left), 1.5);
        EXPECT_LT(mean_abs_diff(frame.right, right), 1.5);
        EXPECT_EQ(frame.skew_ns, 0);
    }
}

TEST(V4l2, MjpegIsDecodedIntoTheFrame) {
    Rig rig({V4L2_PIX_FMT_MJPEG});
    V4l2Source source(rig.driver, two_nodes(), calibration());
    EXPECT_NE(std::string(source.description()).find("MJPG"), std::string::npos) << source.description();
    StereoFrame frame;
    for (int k = 0; k < 3; ++k) {
        ASSERT_EQ(source.next(frame), NextResult::Frame);
        ASSERT_TRUE(frame.valid) << frame.reason;
        EXPECT_LT(mean_abs_diff(frame.left, rig.left), 4.0);  // JPEG's loss at OpenCV's default quality
        EXPECT_LT(mean_abs_diff(frame.right, rig.right), 4.0);
    }
}

TEST(V4l2, GreyAndYuyvFramesTakeNoHeapMjpegTakesLibjpegsFixedShare) {
    if (!roomsense::app::heap_counting_enabled()) GTEST_SKIP() << "heap counting is off in this build";
    const auto per_frame = [](std::uint32_t fourcc) {
        Rig rig({fourcc});
        V4l2Source source(rig.driver, two_nodes(), calibration());
        StereoFrame frame;
        std::vector<std::uint64_t> counts;
        for (int k = 0; k < 12; ++k) {
            const std::uint64_t before = roomsense::app::heap_allocation_count();
            EXPECT_EQ(source.next(frame), NextResult::Frame);
            EXPECT_TRUE(frame.valid) << frame.reason;
            counts.push_back(roomsense::app::heap_allocation_count() - before);
        }
        return std::vector<std::uint64_t>(counts.begin() + 2, counts.end());  // after warm-up
    };
    EXPECT_EQ(per_frame(V4L2_PIX_FMT_GREY), std::vector<std::uint64_t>(10, 0));
    EXPECT_EQ(per_frame(V4L2_PIX_FMT_YUYV), std::vector<std::uint64_t>(10, 0));
    // libjpeg takes its working memory per image and frees it at the image's end: the same count every
    // frame (docs/results.md has it), never growing.
    const auto mjpeg = per_frame(V4L2_PIX_FMT_MJPEG);
    EXPECT_GT(mjpeg.front(), 0u);
    EXPECT_EQ(mjpeg, std::vector<std::uint64_t>(10, mjpeg.front()));
    // What a 640x480 pair costs to deliver, GREY against MJPEG (a figure for people, not a check).
    const auto ms_per_pair = [](std::uint32_t fourcc) {
        FakeV4l2 driver;
        driver.add_node(node("/dev/video0", texture(11, 640, 480), {fourcc}));
        driver.add_node(node("/dev/video1", texture(12, 640, 480), {fourcc}));
        V4l2Options o = two_nodes();
        o.left.width = 640;
        o.left.height = 480;
        StereoCalibration c = calibration();
        V4l2Source source(driver, o, c);
        StereoFrame frame;
        source.next(frame);
        const auto t0 = std::chrono::steady_clock::now();
        for (int k = 0; k < 20; ++k) source.next(frame);
        return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count() / 20;
    };
    std::printf("[ measured ] MJPEG: %llu heap allocations per stereo pair (libjpeg's pools, two decodes); "
                "640x480 pair delivered in %.2f ms (GREY: %.2f ms)\n",
                static_cast<unsigned long long>(mjpeg.front()), ms_per_pair(V4L2_PIX_FMT_MJPEG),
                ms_per_pair(V4L2_PIX_FMT_GREY));
}

TEST(V4l2, SideBySideMjpegInColour) {
    FakeV4l2 driver;
    const cv::Mat left = texture(7, kWidth, kHeight, CV_8UC3), right = texture(8, kWidth, kHeight, CV_8UC3);
    cv::Mat both;
    cv::hconcat(left, right, both);
    driver.add_node(node("/dev/video0", both, {V4L2_PIX_FMT_MJPEG}));
    V4l2Options o = two_nodes();
    o.side_by_side = true;
    o.left.width = 2 * kWidth;
    o.colour_left = true;
    V4l2Source source(driver, o, calibration());
    StereoFrame frame;
    ASSERT_EQ(source.next(frame), NextResult::Frame);
    ASSERT_TRUE(frame.valid) << frame.reason;
    cv::Mat right_grey;
    cv::cvtColor(right, right_grey, cv::COLOR_BGR2GRAY);
    EXPECT_EQ(frame.left.type(), CV_8UC3);
    EXPECT_LT(mean_abs_diff(frame.left, left), 6.0);
    EXPECT_LT(mean_abs_diff(frame.right, right_grey), 4.0);
}

TEST(V4l2, ASizeTheCameraDoesNotOfferIsAStartUpErrorThatListsWhatItDoes) {
    Rig rig;
    V4l2Options o = two_nodes(PixelFormat::Yuyv);
    try {
        V4l2Source source(rig.driver, o, calibration());
        FAIL() << "no error";
    } catch (const DeviceError& e) {
        const std::string m = e.what();
        EXPECT_NE(m.find("/dev/video0: the camera does not offer 160x120 in YUYV"), std::string::npos) << m;
        EXPECT_NE(m.find("it offers: GREY 160x120 (20 10 Hz), 320x240 (20 10 Hz)"), std::string::npos) << m;
    }
    o = two_nodes();
    o.right.path = "/dev/video7";
    try {
        V4l2Source source(rig.driver, o, calibration());
        FAIL() << "no error";
    } catch (const DeviceError& e) {
        EXPECT_NE(std::string(e.what()).find("/dev/video7: open: No such file or directory"), std::string::npos)
            << e.what();
    }
    EXPECT_EQ(rig.driver.open_fds(), 0) << "a failed start closes what it opened";
    EXPECT_EQ(rig.driver.mapped_regions(), 0);
}

TEST(V4l2, ACalibrationForAnotherSizeIsRefused) {
    Rig rig;
    StereoCalibration c = calibration();
    c.image_size = {640, 480};
    EXPECT_THROW(V4l2Source(rig.driver, two_nodes(), c), roomsense::hal::CalibrationError);
}

TEST(V4l2, FrameRateAndControlsAreSetAsAsked) {
    Rig rig;
    V4l2Options o = two_nodes();
    o.left.frame_rate_hz = 12;  // the cameras offer 20 and 10 Hz
    o.left.exposure_mode = ControlMode::Fixed;
    o.left.exposure_100us = 80;
    o.left.gain_mode = ControlMode::Fixed;
    o.left.gain_value = 40;
    V4l2Source source(rig.driver, o, calibration());
    for (const char* path : {"/dev/video0", "/dev/video1"}) {
        EXPECT_DOUBLE_EQ(rig.driver.frame_rate_hz(path), 10.0);
        EXPECT_EQ(rig.driver.control(path, V4L2_CID_EXPOSURE_AUTO), V4L2_EXPOSURE_MANUAL);
        EXPECT_EQ(rig.driver.control(path, V4L2_CID_EXPOSURE_ABSOLUTE), 80);
        EXPECT_EQ(rig.driver.control(path, V4L2_CID_AUTOGAIN), 0);
        EXPECT_EQ(rig.driver.control(path, V4L2_CID_GAIN), 40);
    }
    EXPECT_NE(std::string(source.description()).find("12.00 Hz asked, the camera runs at 10.00 Hz"), std::string::npos)
        << source.description();
    StereoFrame a, b;
    ASSERT_EQ(source.next(a), NextResult::Frame);
    ASSERT_EQ(source.next(b), NextResult::Frame);
    EXPECT_EQ(b.t_ns - a.t_ns, 100'000'000);
}

TEST(V4l2, AFixedExposureOnACameraWithoutTheControlIsAnError) {
    FakeV4l2 driver;
    FakeNodeSpec left = node("/dev/video0", texture(1)), right = node("/dev/video1", texture(2));
    left.has_exposure_controls = right.has_exposure_controls = false;
    left.has_gain_controls = right.has_gain_controls = false;
    driver.add_node(left);
    driver.add_node(right);
    {
        // Automatic where the camera has no such control: a note, not an error.
        V4l2Source source(driver, two_nodes(), calibration());
        EXPECT_NE(std::string(source.description()).find("no automatic exposure control"), std::string::npos)
            << source.description();
    }
    V4l2Options o = two_nodes();
    o.left.exposure_mode = ControlMode::Fixed;
    try {
        V4l2Source source(driver, o, calibration());
        FAIL() << "no error";
    } catch (const DeviceError& e) {
        EXPECT_NE(std::string(e.what()).find("/dev/video0: exposure auto (V4L2_CID_EXPOSURE_AUTO)"), std::string::npos)
            << e.what();
    }
    o = two_nodes();
    o.left.gain_mode = ControlMode::Fixed;
    o.left.gain_value = 100000;
    FakeV4l2 with_gain;
    with_gain.add_node(node("/dev/video0", texture(1)));
    with_gain.add_node(node("/dev/video1", texture(2)));
    try {
        V4l2Source source(with_gain, o, calibration());
        FAIL() << "no error";
    } catch (const DeviceError& e) {
        EXPECT_NE(std::string(e.what()).find("gain (V4L2_CID_GAIN) = 100000 is out of the camera's range 0..255"),
                  std::string::npos)
            << e.what();
    }
}

TEST(V4l2, DriverGapsShowAsSequenceGapsAndUnpairedFramesAreCounted) {
    Rig rig;
    rig.driver.drop_sequences("/dev/video0", 3, 2);  // the left camera loses frames 3 and 4
    V4l2Source source(rig.driver, two_nodes(), calibration());
    StereoFrame frame;
    std::vector<std::uint64_t> sequences;
    for (int k = 0; k < 6; ++k) {
        ASSERT_EQ(source.next(frame), NextResult::Frame);
        ASSERT_TRUE(frame.valid) << frame.reason;
        sequences.push_back(frame.sequence);
    }
    EXPECT_EQ(sequences, (std::vector<std::uint64_t>{0, 1, 2, 5, 6, 7}));
    // The right camera's frames 3 and 4 had no partner: superseded by its next ones while the left one was away.
    EXPECT_EQ(source.counters().skew_drops + source.counters().stale_drops, 2u);
}

TEST(V4l2, AnErrorFlaggedBufferIsAnInvalidFrameWithTheReason) {
    Rig rig;
    rig.driver.flag_error("/dev/video1", 2);
    V4l2Source source(rig.driver, two_nodes(), calibration());
    StereoFrame frame;
    for (std::uint64_t k = 0; k < 4; ++k) {
        ASSERT_EQ(source.next(frame), NextResult::Frame);
        EXPECT_EQ(frame.sequence, k);
        if (k == 2) {
            EXPECT_FALSE(frame.valid);
            EXPECT_NE(std::string(frame.reason)
                          .find("/dev/video1 (sequence 2): the driver flagged the buffer "
                                "(V4L2_BUF_FLAG_ERROR)"),
                      std::string::npos)
                << frame.reason;
        } else {
            EXPECT_TRUE(frame.valid) << frame.reason;
        }
    }
    EXPECT_EQ(source.counters().error_buffers, 1u);
}

TEST(V4l2, LeftAndRightArePairedWithinTheSkewLimitOnly) {
    Rig rig;
    rig.driver.set_timestamp_offset("/dev/video1", 3'000'000);
    V4l2Source source(rig.driver, two_nodes(), calibration());
    StereoFrame frame;
    ASSERT_EQ(source.next(frame), NextResult::Frame);
    ASSERT_TRUE(frame.valid) << frame.reason;
    EXPECT_EQ(frame.skew_ns, 3'000'000);
    // 20 ms apart, 5 allowed: nothing pairs; after five periods the loop is told why.
    rig.driver.set_timestamp_offset("/dev/video1", 20'000'000);
    const std::int64_t before_ns = rig.driver.now();
    ASSERT_EQ(source.next(frame), NextResult::Frame);
    EXPECT_FALSE(frame.valid);
    EXPECT_FALSE(frame.stalled) << "both cameras deliver: not a stall";
    EXPECT_NE(std::string(frame.reason).find("no pair for 250 ms"), std::string::npos) << frame.reason;
    EXPECT_NE(std::string(frame.reason).find("+20.0 ms from its left one (v4l2.max_skew_ms 5.0)"), std::string::npos)
        << frame.reason;
    EXPECT_EQ(rig.driver.now() - before_ns, 5 * kPeriodNs);
    EXPECT_GE(source.counters().skew_drops, 4u);
    rig.driver.set_timestamp_offset("/dev/video1", -2'000'000);
    ASSERT_EQ(source.next(frame), NextResult::Frame);
    EXPECT_TRUE(frame.valid) << frame.reason;
    EXPECT_EQ(frame.skew_ns, -2'000'000);
}

TEST(V4l2, AStalledCameraIsFlaggedAndTheStreamGoesOnWhenItComesBack) {
    Rig rig;
    const std::int64_t t0 = rig.driver.now();
    rig.driver.stall("/dev/video0", t0 + 120'000'000, t0 + 900'000'000);
    V4l2Source source(rig.driver, two_nodes(), calibration());
    StereoFrame frame;
    int valid = 0, stalled = 0;
    std::uint64_t last_sequence = 0;
    while (rig.driver.now() < t0 + 1'200'000'000) {
        ASSERT_EQ(source.next(frame), NextResult::Frame);
        if (frame.valid) {
            ++valid;
            EXPECT_GE(frame.sequence, last_sequence);
            last_sequence = frame.sequence;
        } else {
            ++stalled;
            EXPECT_TRUE(frame.stalled);
            EXPECT_NE(std::string(frame.reason)
                          .find("no frame from /dev/video0 for 250 ms (5 frame periods): the "
                                "camera stalled"),
                      std::string::npos)
                << frame.reason;
        }
    }
    EXPECT_EQ(stalled, 3) << "about 780 ms without the left camera: one report per 250 ms";
    EXPECT_GE(valid, 7);
    EXPECT_TRUE(frame.valid) << "the stream goes on after the stall";
    EXPECT_EQ(source.counters().stalls, 3u);
}

TEST(V4l2, AnUnpluggedCameraIsReopenedWithBackoffAndTheStreamGoesOn) {
    Rig rig;
    const std::int64_t t0 = rig.driver.now();
    rig.driver.unplug("/dev/video1", t0 + 275'000'000);
    rig.driver.replug("/dev/video1", t0 + 1'400'000'000);
    V4l2Options o = two_nodes();
    o.reopen_backoff_ns = 200'000'000;
    o.reopen_backoff_max_ns = 400'000'000;
    V4l2Source source(rig.driver, o, calibration());
    StereoFrame frame;
    int before = 0, during = 0, after = 0;
    std::int64_t first_after_ns = 0, last_invalid_ns = 0;
    std::uint64_t last_sequence = 0;
    std::vector<std::string> reasons;
    while (rig.driver.now() < t0 + 2'500'000'000) {
        const std::int64_t asked_ns = rig.driver.now();
        ASSERT_EQ(source.next(frame), NextResult::Frame);
        EXPECT_LE(rig.driver.now() - asked_ns, 5 * kPeriodNs) << "an outage still gives a frame each period";
        EXPECT_GE(frame.sequence, last_sequence);
        last_sequence = frame.sequence;
        if (frame.valid) {
            (during == 0 ? before : after)++;
            if (during > 0 && first_after_ns == 0) first_after_ns = rig.driver.now();
        } else {
            ++during;
            last_invalid_ns = rig.driver.now();
            reasons.push_back(frame.reason);
        }
    }
    EXPECT_EQ(before, 5);
    ASSERT_FALSE(reasons.empty());
    EXPECT_NE(reasons.front().find("/dev/video1: VIDIOC_DQBUF: No such device (unplugged); reopening in 200 ms"),
              std::string::npos)
        << reasons.front();
    bool attempt_failed = false;
    for (const auto& r : reasons)
        attempt_failed |= r.find(
                              "reopen attempt 1 failed (/dev/video1: open: No such file or directory); next in "
                              "400 ms") != std::string::npos;
    EXPECT_TRUE(attempt_failed) << reasons.back();
    EXPECT_GE(after, 10);  // reopened at 1.675 s (attempts at 0.475, 0.875, 1.275 s failed)
    EXPECT_GE(first_after_ns, t0 + 1'400'000'000);
    EXPECT_LE(first_after_ns, t0 + 1'400'000'000 + 400'000'000 + 2 * kPeriodNs) << "reopened within one backoff";
    EXPECT_LT(last_invalid_ns, first_after_ns);
    EXPECT_EQ(source.counters().unplugs, 1u);
    EXPECT_EQ(source.counters().reopens, 1u);
    EXPECT_GE(source.counters().reopen_attempts, 3u);
    EXPECT_EQ(rig.driver.open_fds(), 2) << "the dead fds are closed";
    EXPECT_EQ(rig.driver.mapped_regions(), 8) << "the dead node's buffers are unmapped";
    EXPECT_TRUE(rig.driver.streaming("/dev/video0"));
    EXPECT_TRUE(rig.driver.streaming("/dev/video1"));
}

TEST(V4l2, DevicesListsTheNodesFormatsRatesAndControls) {
    Rig rig({V4L2_PIX_FMT_YUYV, V4L2_PIX_FMT_MJPEG});
    const std::string text = roomsense::app::v4l2_devices_text(rig.driver, {"/dev/video0", "/dev/video5"});
    EXPECT_NE(text.find("/dev/video0: fakecam, \"Fake stereo camera\" (platform:fake)\n"), std::string::npos) << text;
    EXPECT_NE(text.find("YUYV ("), std::string::npos) << text;
    EXPECT_NE(text.find("): 160x120 at 20, 10 Hz, 320x240 at 20, 10 Hz\n"), std::string::npos) << text;
    EXPECT_NE(text.find("MJPG ("), std::string::npos) << text;
    EXPECT_NE(text.find("control \""), std::string::npos) << text;
    EXPECT_NE(text.find("0..255"), std::string::npos) << text;
    EXPECT_NE(text.find("/dev/video5: open: No such file or directory"), std::string::npos) << text;
}
