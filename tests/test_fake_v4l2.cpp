// The fake V4L2 driver against the V4L2 API, driven through the raw calls as a V4L2 application makes
// them (QUERYCAP, S_FMT, REQBUFS, QUERYBUF, mmap, QBUF, STREAMON, poll/DQBUF/QBUF, STREAMOFF, munmap,
// REQBUFS 0, close), so the backend's tests stand on a driver known to behave.
#include "tests/support/fake_v4l2.hpp"

#include "app/heap_counter.hpp"

#include <gtest/gtest.h>

#include <fcntl.h>
#include <sys/mman.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cerrno>
#include <cstring>
#include <string>
#include <vector>

using roomsense::testing::FakeFormat;
using roomsense::testing::FakeNodeSpec;
using roomsense::testing::FakeV4l2;

namespace {

constexpr std::int64_t kStartNs = 1'000'000'000;
constexpr std::int64_t kPeriod30Ns = 33'333'333;  // 1/30 s in whole ns, the fake's 30 Hz period
constexpr std::int64_t kMs = 1'000'000;
const char* const kLeft = "/dev/video0";
const char* const kRight = "/dev/video2";

cv::Mat solid(cv::Size size, cv::Scalar bgr) { return {size, CV_8UC3, bgr}; }

// GREY 640x480/320x240 at 30, 15, 7.5 Hz; YUYV and MJPEG at 640x480/64x48/320x240, 30 Hz.
FakeNodeSpec node_spec(const std::string& path, cv::Mat image = solid({640, 480}, {40, 80, 120})) {
    FakeNodeSpec spec;
    spec.path = path;
    spec.formats = {
        {V4L2_PIX_FMT_GREY, {{640, 480}, {320, 240}}, {30.0, 15.0, 7.5}},
        {V4L2_PIX_FMT_YUYV, {{640, 480}, {64, 48}}, {30.0}},
        {V4L2_PIX_FMT_MJPEG, {{640, 480}, {320, 240}}, {30.0}},
    };
    spec.image = std::move(image);
    return spec;
}

// The errno of a failed call, 0 when it succeeds.
template <class T>
int call(FakeV4l2& io, int fd, unsigned long request, T& arg) {
    errno = 0;
    return io.ioctl(fd, request, &arg) == 0 ? 0 : errno;
}

std::int64_t ns_of(const timeval& tv) {
    return static_cast<std::int64_t>(tv.tv_sec) * 1'000'000'000 + static_cast<std::int64_t>(tv.tv_usec) * 1000;
}

// Frame k of a stream started at t0 (timestamps carry microseconds).
std::int64_t frame_us_ns(std::int64_t t0_ns, std::int64_t k, std::int64_t period_ns = kPeriod30Ns,
                         std::int64_t offset_ns = 0) {
    return (t0_ns + (k + 1) * period_ns + offset_ns) / 1000 * 1000;
}

v4l2_buffer buffer_of(std::uint32_t index = 0) {
    v4l2_buffer b{};
    b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    b.memory = V4L2_MEMORY_MMAP;
    b.index = index;
    return b;
}

v4l2_format format_of(std::uint32_t fourcc, std::uint32_t width, std::uint32_t height) {
    v4l2_format f{};
    f.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    f.fmt.pix.pixelformat = fourcc;
    f.fmt.pix.width = width;
    f.fmt.pix.height = height;
    f.fmt.pix.field = V4L2_FIELD_ANY;
    return f;
}

v4l2_requestbuffers request_of(std::uint32_t count, std::uint32_t memory = V4L2_MEMORY_MMAP) {
    v4l2_requestbuffers r{};
    r.count = count;
    r.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    r.memory = memory;
    return r;
}

int capture_type = V4L2_BUF_TYPE_VIDEO_CAPTURE;

// One application's use of a node: open, S_FMT, REQBUFS, QUERYBUF + mmap, QBUF all, STREAMON, and the
// teardown in the spec's order. Fails the test on any unexpected error.
class Camera {
public:
    Camera(FakeV4l2& io, const std::string& path, int flags = O_RDWR) : io_(io), fd_(io.open(path.c_str(), flags)) {}
    ~Camera() {
        if (fd_ >= 0) teardown();
    }
    Camera(const Camera&) = delete;
    Camera& operator=(const Camera&) = delete;

    int fd() const { return fd_; }
    const v4l2_format& format() const { return format_; }
    std::size_t length() const { return length_; }
    std::size_t count() const { return maps_.size(); }
    const std::uint8_t* data(std::uint32_t index) const { return static_cast<const std::uint8_t*>(maps_[index]); }

    void setup(std::uint32_t fourcc = V4L2_PIX_FMT_GREY, cv::Size size = {640, 480}, std::uint32_t count = 4) {
        ASSERT_GE(fd_, 0);
        v4l2_capability cap{};
        ASSERT_EQ(call(io_, fd_, VIDIOC_QUERYCAP, cap), 0);
        ASSERT_TRUE(cap.device_caps & V4L2_CAP_VIDEO_CAPTURE);
        ASSERT_TRUE(cap.device_caps & V4L2_CAP_STREAMING);
        format_ = format_of(fourcc, static_cast<std::uint32_t>(size.width), static_cast<std::uint32_t>(size.height));
        ASSERT_EQ(call(io_, fd_, VIDIOC_S_FMT, format_), 0);
        v4l2_requestbuffers req = request_of(count);
        ASSERT_EQ(call(io_, fd_, VIDIOC_REQBUFS, req), 0);
        for (std::uint32_t i = 0; i < req.count; ++i) {
            v4l2_buffer b = buffer_of(i);
            ASSERT_EQ(call(io_, fd_, VIDIOC_QUERYBUF, b), 0);
            void* p = io_.mmap(b.length, PROT_READ | PROT_WRITE, MAP_SHARED, fd_, b.m.offset);
            ASSERT_NE(p, MAP_FAILED);
            maps_.push_back(p);
            length_ = b.length;
        }
        for (std::uint32_t i = 0; i < req.count; ++i) queue(i);
    }
    void start() { ASSERT_EQ(call(io_, fd_, VIDIOC_STREAMON, capture_type), 0); }
    void queue(std::uint32_t index) {
        v4l2_buffer b = buffer_of(index);
        ASSERT_EQ(call(io_, fd_, VIDIOC_QBUF, b), 0);
    }
    // poll (up to timeout_ms) then DQBUF; the buffer, or index ~0u when none came.
    v4l2_buffer next(int timeout_ms = 1000) {
        pollfd p{fd_, POLLIN, 0};
        v4l2_buffer b = buffer_of(~0u);
        const int n = io_.poll(&p, 1, timeout_ms);
        EXPECT_EQ(n, 1);
        if (n != 1) return b;
        EXPECT_EQ(p.revents, POLLIN);
        b = buffer_of();
        EXPECT_EQ(call(io_, fd_, VIDIOC_DQBUF, b), 0);
        return b;
    }
    void teardown() {
        EXPECT_EQ(call(io_, fd_, VIDIOC_STREAMOFF, capture_type), 0);
        for (void* p : maps_) EXPECT_EQ(io_.munmap(p, length_), 0);
        maps_.clear();
        v4l2_requestbuffers req = request_of(0);
        EXPECT_EQ(call(io_, fd_, VIDIOC_REQBUFS, req), 0);
        EXPECT_EQ(io_.close(fd_), 0);
        fd_ = -1;
    }
    // For the tests that end a camera otherwise (unplug, close without teardown).
    void forget() {
        maps_.clear();
        fd_ = -1;
    }
    std::vector<void*>& maps() { return maps_; }

private:
    FakeV4l2& io_;
    int fd_;
    v4l2_format format_{};
    std::vector<void*> maps_;
    std::size_t length_ = 0;
};

}  // namespace

TEST(FakeV4l2, QueryCapReportsTheNodeIdentity) {
    FakeV4l2 io;
    io.add_node(node_spec(kLeft));
    const int fd = io.open(kLeft, O_RDWR);
    ASSERT_GE(fd, 0);
    v4l2_capability cap{};
    ASSERT_EQ(call(io, fd, VIDIOC_QUERYCAP, cap), 0);
    EXPECT_STREQ(reinterpret_cast<const char*>(cap.driver), "fakecam");
    EXPECT_STREQ(reinterpret_cast<const char*>(cap.card), "Fake stereo camera");
    EXPECT_STREQ(reinterpret_cast<const char*>(cap.bus_info), "platform:fake");
    EXPECT_EQ(cap.device_caps, V4L2_CAP_VIDEO_CAPTURE | V4L2_CAP_STREAMING);
    EXPECT_EQ(cap.capabilities, V4L2_CAP_VIDEO_CAPTURE | V4L2_CAP_STREAMING | V4L2_CAP_DEVICE_CAPS);
    EXPECT_NE(cap.version, 0u);
    EXPECT_EQ(io.open_fds(), 1);
    EXPECT_EQ(io.opens(kLeft), 1);
    EXPECT_EQ(io.close(fd), 0);
    EXPECT_EQ(io.open_fds(), 0);
}

TEST(FakeV4l2, UnknownPathsFdsAndRequestsFail) {
    FakeV4l2 io;
    io.add_node(node_spec(kLeft));
    errno = 0;
    EXPECT_EQ(io.open("/dev/video9", O_RDWR), -1);
    EXPECT_EQ(errno, ENOENT);
    const int fd = io.open(kLeft, O_RDWR);
    int input = 0;
    EXPECT_EQ(call(io, fd, VIDIOC_G_INPUT, input), ENOTTY);
    v4l2_ext_controls ext{};
    EXPECT_EQ(call(io, fd, VIDIOC_S_EXT_CTRLS, ext), ENOTTY);
    EXPECT_EQ(call(io, fd, 0x12345678ul, input), ENOTTY);
    v4l2_capability cap{};
    EXPECT_EQ(call(io, fd + 1, VIDIOC_QUERYCAP, cap), EBADF);
    EXPECT_EQ(io.close(fd), 0);
    EXPECT_EQ(call(io, fd, VIDIOC_QUERYCAP, cap), EBADF);  // closed fds are not reused
    errno = 0;
    EXPECT_EQ(io.close(fd), -1);
    EXPECT_EQ(errno, EBADF);
    EXPECT_THROW(io.add_node(node_spec(kLeft)), std::invalid_argument);
    FakeNodeSpec odd = node_spec(kRight);
    odd.formats[1].sizes = {{641, 480}};
    EXPECT_THROW(io.add_node(odd), std::invalid_argument);
}

TEST(FakeV4l2, EnumeratesFormatsSizesAndIntervals) {
    FakeV4l2 io;
    io.add_node(node_spec(kLeft));
    const int fd = io.open(kLeft, O_RDWR);
    const std::uint32_t fourccs[] = {V4L2_PIX_FMT_GREY, V4L2_PIX_FMT_YUYV, V4L2_PIX_FMT_MJPEG};
    for (std::uint32_t i = 0; i < 3; ++i) {
        v4l2_fmtdesc d{};
        d.index = i;
        d.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
        ASSERT_EQ(call(io, fd, VIDIOC_ENUM_FMT, d), 0);
        EXPECT_EQ(d.pixelformat, fourccs[i]);
        EXPECT_EQ(d.flags, fourccs[i] == V4L2_PIX_FMT_MJPEG ? V4L2_FMT_FLAG_COMPRESSED : 0u);
        EXPECT_GT(std::strlen(reinterpret_cast<const char*>(d.description)), 0u);
    }
    v4l2_fmtdesc past{};
    past.index = 3;
    past.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    EXPECT_EQ(call(io, fd, VIDIOC_ENUM_FMT, past), EINVAL);
    v4l2_fmtdesc output{};
    output.type = V4L2_BUF_TYPE_VIDEO_OUTPUT;
    EXPECT_EQ(call(io, fd, VIDIOC_ENUM_FMT, output), EINVAL);

    v4l2_frmsizeenum s{};
    s.pixel_format = V4L2_PIX_FMT_GREY;
    ASSERT_EQ(call(io, fd, VIDIOC_ENUM_FRAMESIZES, s), 0);
    EXPECT_EQ(s.type, V4L2_FRMSIZE_TYPE_DISCRETE);
    EXPECT_EQ(s.discrete.width, 640u);
    EXPECT_EQ(s.discrete.height, 480u);
    s.index = 1;
    ASSERT_EQ(call(io, fd, VIDIOC_ENUM_FRAMESIZES, s), 0);
    EXPECT_EQ(s.discrete.width, 320u);
    s.index = 2;
    EXPECT_EQ(call(io, fd, VIDIOC_ENUM_FRAMESIZES, s), EINVAL);
    s.index = 0;
    s.pixel_format = V4L2_PIX_FMT_RGB24;
    EXPECT_EQ(call(io, fd, VIDIOC_ENUM_FRAMESIZES, s), EINVAL);

    const v4l2_fract expected[] = {{1, 30}, {1, 15}, {2, 15}};  // 30, 15, 7.5 Hz
    for (std::uint32_t i = 0; i < 3; ++i) {
        v4l2_frmivalenum f{};
        f.index = i;
        f.pixel_format = V4L2_PIX_FMT_GREY;
        f.width = 320;
        f.height = 240;
        ASSERT_EQ(call(io, fd, VIDIOC_ENUM_FRAMEINTERVALS, f), 0);
        EXPECT_EQ(f.type, V4L2_FRMIVAL_TYPE_DISCRETE);
        EXPECT_EQ(f.discrete.numerator, expected[i].numerator);
        EXPECT_EQ(f.discrete.denominator, expected[i].denominator);
    }
    v4l2_frmivalenum f{};
    f.index = 3;
    f.pixel_format = V4L2_PIX_FMT_GREY;
    f.width = 640;
    f.height = 480;
    EXPECT_EQ(call(io, fd, VIDIOC_ENUM_FRAMEINTERVALS, f), EINVAL);
    f.index = 0;
    f.width = 64;  // a YUYV size, not a GREY one
    f.height = 48;
    EXPECT_EQ(call(io, fd, VIDIOC_ENUM_FRAMEINTERVALS, f), EINVAL);
    io.close(fd);
}

TEST(FakeV4l2, FormatIsAdjustedNotRefused) {
    FakeV4l2 io;
    io.add_node(node_spec(kLeft));
    const int fd = io.open(kLeft, O_RDWR);
    v4l2_format g{};
    g.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    ASSERT_EQ(call(io, fd, VIDIOC_G_FMT, g), 0);  // the default: the first format, size
    EXPECT_EQ(g.fmt.pix.pixelformat, V4L2_PIX_FMT_GREY);
    EXPECT_EQ(g.fmt.pix.width, 640u);
    EXPECT_EQ(g.fmt.pix.height, 480u);
    EXPECT_EQ(g.fmt.pix.field, V4L2_FIELD_NONE);
    EXPECT_EQ(g.fmt.pix.colorspace, V4L2_COLORSPACE_SRGB);

    v4l2_format t = format_of(V4L2_PIX_FMT_RGB24, 641, 479);  // unsupported fourcc: the first format
    ASSERT_EQ(call(io, fd, VIDIOC_TRY_FMT, t), 0);
    EXPECT_EQ(t.fmt.pix.pixelformat, V4L2_PIX_FMT_GREY);
    EXPECT_EQ(t.fmt.pix.width, 640u);
    EXPECT_EQ(t.fmt.pix.height, 480u);
    EXPECT_EQ(t.fmt.pix.bytesperline, 640u);
    EXPECT_EQ(t.fmt.pix.sizeimage, 640u * 480u);
    t = format_of(V4L2_PIX_FMT_GREY, 300, 200);  // nearest size
    ASSERT_EQ(call(io, fd, VIDIOC_TRY_FMT, t), 0);
    EXPECT_EQ(t.fmt.pix.width, 320u);
    EXPECT_EQ(t.fmt.pix.height, 240u);

    v4l2_format s = format_of(V4L2_PIX_FMT_YUYV, 70, 50);
    ASSERT_EQ(call(io, fd, VIDIOC_S_FMT, s), 0);
    EXPECT_EQ(s.fmt.pix.pixelformat, V4L2_PIX_FMT_YUYV);
    EXPECT_EQ(s.fmt.pix.width, 64u);
    EXPECT_EQ(s.fmt.pix.height, 48u);
    EXPECT_EQ(s.fmt.pix.bytesperline, 128u);
    EXPECT_EQ(s.fmt.pix.sizeimage, 128u * 48u);
    ASSERT_EQ(call(io, fd, VIDIOC_G_FMT, g), 0);  // TRY_FMT changed nothing, S_FMT did
    EXPECT_EQ(g.fmt.pix.pixelformat, V4L2_PIX_FMT_YUYV);
    EXPECT_EQ(g.fmt.pix.width, 64u);

    v4l2_format m = format_of(V4L2_PIX_FMT_MJPEG, 640, 480);
    ASSERT_EQ(call(io, fd, VIDIOC_S_FMT, m), 0);
    EXPECT_EQ(m.fmt.pix.bytesperline, 0u);  // compressed: no line pitch
    EXPECT_GE(m.fmt.pix.sizeimage, 640u * 480u * 2);

    v4l2_format bad = format_of(V4L2_PIX_FMT_GREY, 640, 480);
    bad.type = V4L2_BUF_TYPE_VIDEO_OUTPUT;
    EXPECT_EQ(call(io, fd, VIDIOC_S_FMT, bad), EINVAL);

    v4l2_requestbuffers req = request_of(2);
    ASSERT_EQ(call(io, fd, VIDIOC_REQBUFS, req), 0);
    v4l2_format busy = format_of(V4L2_PIX_FMT_GREY, 640, 480);
    EXPECT_EQ(call(io, fd, VIDIOC_S_FMT, busy), EBUSY);
    EXPECT_EQ(call(io, fd, VIDIOC_TRY_FMT, busy), 0);  // TRY_FMT is never busy
    io.close(fd);
}

TEST(FakeV4l2, ReqbufsClampsAndGuardsTheBuffers) {
    FakeV4l2 io;
    io.add_node(node_spec(kLeft));
    const int fd = io.open(kLeft, O_RDWR);
    v4l2_requestbuffers req = request_of(1);
    ASSERT_EQ(call(io, fd, VIDIOC_REQBUFS, req), 0);
    EXPECT_EQ(req.count, 2u);
    EXPECT_TRUE(req.capabilities & V4L2_BUF_CAP_SUPPORTS_MMAP);
    v4l2_requestbuffers again = request_of(4);
    EXPECT_EQ(call(io, fd, VIDIOC_REQBUFS, again), EBUSY);
    v4l2_requestbuffers free = request_of(0);
    ASSERT_EQ(call(io, fd, VIDIOC_REQBUFS, free), 0);
    EXPECT_EQ(free.count, 0u);
    req = request_of(100);
    ASSERT_EQ(call(io, fd, VIDIOC_REQBUFS, req), 0);
    EXPECT_EQ(req.count, 8u);
    ASSERT_EQ(call(io, fd, VIDIOC_REQBUFS, free), 0);

    v4l2_requestbuffers userptr = request_of(4, V4L2_MEMORY_USERPTR);
    EXPECT_EQ(call(io, fd, VIDIOC_REQBUFS, userptr), EINVAL);
    v4l2_requestbuffers output = request_of(4);
    output.type = V4L2_BUF_TYPE_VIDEO_OUTPUT;
    EXPECT_EQ(call(io, fd, VIDIOC_REQBUFS, output), EINVAL);

    req = request_of(3);
    ASSERT_EQ(call(io, fd, VIDIOC_REQBUFS, req), 0);
    v4l2_buffer b = buffer_of(1);
    ASSERT_EQ(call(io, fd, VIDIOC_QUERYBUF, b), 0);
    void* p = io.mmap(b.length, PROT_READ | PROT_WRITE, MAP_SHARED, fd, b.m.offset);
    ASSERT_NE(p, MAP_FAILED);
    EXPECT_EQ(call(io, fd, VIDIOC_REQBUFS, free), EBUSY);  // still mapped
    ASSERT_EQ(io.munmap(p, b.length), 0);
    ASSERT_EQ(call(io, fd, VIDIOC_QBUF, b), 0);
    ASSERT_EQ(call(io, fd, VIDIOC_STREAMON, capture_type), 0);
    EXPECT_EQ(call(io, fd, VIDIOC_REQBUFS, free), EBUSY);  // streaming
    ASSERT_EQ(call(io, fd, VIDIOC_STREAMOFF, capture_type), 0);
    EXPECT_EQ(call(io, fd, VIDIOC_REQBUFS, free), 0);
    io.close(fd);

    FakeNodeSpec few = node_spec(kRight);
    few.max_buffers = 3;
    io.add_node(few);
    const int fd2 = io.open(kRight, O_RDWR);
    req = request_of(6);
    ASSERT_EQ(call(io, fd2, VIDIOC_REQBUFS, req), 0);
    EXPECT_EQ(req.count, 3u);
    io.close(fd2);
}

TEST(FakeV4l2, QuerybufAndMmapFollowTheBuffers) {
    FakeV4l2 io;
    io.add_node(node_spec(kLeft));
    const int fd = io.open(kLeft, O_RDWR);
    v4l2_format f = format_of(V4L2_PIX_FMT_YUYV, 64, 48);
    ASSERT_EQ(call(io, fd, VIDIOC_S_FMT, f), 0);
    v4l2_buffer none = buffer_of(0);
    EXPECT_EQ(call(io, fd, VIDIOC_QUERYBUF, none), EINVAL);  // no buffers yet
    v4l2_requestbuffers req = request_of(4);
    ASSERT_EQ(call(io, fd, VIDIOC_REQBUFS, req), 0);
    std::vector<void*> maps;
    std::uint32_t previous_offset = 0;
    for (std::uint32_t i = 0; i < 4; ++i) {
        v4l2_buffer b = buffer_of(i);
        ASSERT_EQ(call(io, fd, VIDIOC_QUERYBUF, b), 0);
        EXPECT_EQ(b.length, f.fmt.pix.sizeimage);
        EXPECT_EQ(b.m.offset % 4096, 0u);
        if (i > 0) {
            EXPECT_GE(b.m.offset, previous_offset + b.length);
        }
        previous_offset = b.m.offset;
        EXPECT_EQ(b.flags, V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC);
        EXPECT_EQ(b.memory, V4L2_MEMORY_MMAP);
        errno = 0;
        EXPECT_EQ(io.mmap(b.length + 1, PROT_READ | PROT_WRITE, MAP_SHARED, fd, b.m.offset), MAP_FAILED);
        EXPECT_EQ(errno, EINVAL);
        EXPECT_EQ(io.mmap(b.length, PROT_READ | PROT_WRITE, MAP_PRIVATE, fd, b.m.offset), MAP_FAILED);
        EXPECT_EQ(io.mmap(b.length, PROT_READ, MAP_SHARED, fd, b.m.offset + 16), MAP_FAILED);
        void* p = io.mmap(b.length, PROT_READ | PROT_WRITE, MAP_SHARED, fd, b.m.offset);
        ASSERT_NE(p, MAP_FAILED);
        maps.push_back(p);
        ASSERT_EQ(call(io, fd, VIDIOC_QUERYBUF, b), 0);
        EXPECT_TRUE(b.flags & V4L2_BUF_FLAG_MAPPED);
    }
    EXPECT_EQ(io.mapped_regions(), 4);
    v4l2_buffer past = buffer_of(4);
    EXPECT_EQ(call(io, fd, VIDIOC_QUERYBUF, past), EINVAL);
    EXPECT_EQ(call(io, fd, VIDIOC_QBUF, past), EINVAL);
    v4l2_buffer userptr = buffer_of(0);
    userptr.memory = V4L2_MEMORY_USERPTR;
    EXPECT_EQ(call(io, fd, VIDIOC_QBUF, userptr), EINVAL);
    v4l2_buffer b = buffer_of(2);
    ASSERT_EQ(call(io, fd, VIDIOC_QBUF, b), 0);
    EXPECT_TRUE(b.flags & V4L2_BUF_FLAG_QUEUED);
    EXPECT_EQ(io.queued_buffers(kLeft), 1);
    EXPECT_EQ(call(io, fd, VIDIOC_QBUF, b), EINVAL);  // already queued
    ASSERT_EQ(call(io, fd, VIDIOC_QUERYBUF, b), 0);
    EXPECT_EQ(b.flags & (V4L2_BUF_FLAG_QUEUED | V4L2_BUF_FLAG_DONE), V4L2_BUF_FLAG_QUEUED);

    errno = 0;
    EXPECT_EQ(io.munmap(maps[0], b.length - 1), -1);
    EXPECT_EQ(errno, EINVAL);
    for (void* p : maps) EXPECT_EQ(io.munmap(p, b.length), 0);
    EXPECT_EQ(io.mapped_regions(), 0);
    io.close(fd);
}

TEST(FakeV4l2, CaptureLoopDeliversFramesOnThePeriod) {
    FakeV4l2 io;
    io.add_node(node_spec(kLeft, cv::Mat(480, 640, CV_8UC1, cv::Scalar(77))));
    Camera cam(io, kLeft);
    cam.setup();
    EXPECT_EQ(io.queued_buffers(kLeft), 4);
    const std::int64_t t0 = io.now();
    EXPECT_EQ(t0, kStartNs);
    cam.start();
    EXPECT_TRUE(io.streaming(kLeft));
    for (std::uint32_t k = 0; k < 10; ++k) {
        const v4l2_buffer b = cam.next();
        ASSERT_LT(b.index, cam.count());
        EXPECT_EQ(b.sequence, k);
        EXPECT_EQ(io.now(), t0 + (k + 1) * kPeriod30Ns);  // poll woke at the frame
        EXPECT_EQ(io.now_ns(), io.now());
        EXPECT_EQ(ns_of(b.timestamp), frame_us_ns(t0, k));
        EXPECT_EQ(b.flags, V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC | V4L2_BUF_FLAG_DONE | V4L2_BUF_FLAG_MAPPED);
        EXPECT_EQ(b.field, V4L2_FIELD_NONE);
        EXPECT_EQ(b.memory, V4L2_MEMORY_MMAP);
        EXPECT_EQ(b.bytesused, 640u * 480u);
        EXPECT_EQ(b.length, cam.length());
        EXPECT_EQ(cam.data(b.index)[0], 77);
        EXPECT_EQ(cam.data(b.index)[640 * 480 - 1], 77);
        v4l2_buffer q = buffer_of(b.index);
        ASSERT_EQ(call(io, cam.fd(), VIDIOC_QUERYBUF, q), 0);
        EXPECT_EQ(q.flags & (V4L2_BUF_FLAG_QUEUED | V4L2_BUF_FLAG_DONE), 0u);  // dequeued
        cam.queue(b.index);
    }
    EXPECT_EQ(io.frames_produced(kLeft), 10u);
    ASSERT_EQ(call(io, cam.fd(), VIDIOC_STREAMOFF, capture_type), 0);
    EXPECT_FALSE(io.streaming(kLeft));
    EXPECT_EQ(io.queued_buffers(kLeft), 0);
    for (std::uint32_t i = 0; i < cam.count(); ++i) {
        v4l2_buffer q = buffer_of(i);
        ASSERT_EQ(call(io, cam.fd(), VIDIOC_QUERYBUF, q), 0);
        EXPECT_EQ(q.flags & (V4L2_BUF_FLAG_QUEUED | V4L2_BUF_FLAG_DONE), 0u);
    }
    EXPECT_EQ(call(io, cam.fd(), VIDIOC_STREAMOFF, capture_type), 0);  // idempotent
    v4l2_buffer b = buffer_of();
    EXPECT_EQ(call(io, cam.fd(), VIDIOC_DQBUF, b), EINVAL);
    cam.teardown();
    EXPECT_EQ(io.open_fds(), 0);
    EXPECT_EQ(io.mapped_regions(), 0);
}

TEST(FakeV4l2, NonBlockingDqbufIsEagainAndBlockingDqbufWaits) {
    FakeV4l2 io;
    io.add_node(node_spec(kLeft));
    io.add_node(node_spec(kRight));
    Camera nonblocking(io, kLeft, O_RDWR | O_NONBLOCK);
    nonblocking.setup();
    nonblocking.start();
    v4l2_buffer b = buffer_of();
    EXPECT_EQ(call(io, nonblocking.fd(), VIDIOC_DQBUF, b), EAGAIN);
    EXPECT_EQ(io.now(), kStartNs);  // did not wait

    Camera blocking(io, kRight, O_RDWR);
    blocking.setup();
    blocking.start();
    b = buffer_of();
    ASSERT_EQ(call(io, blocking.fd(), VIDIOC_DQBUF, b), 0);  // waited for the first frame
    EXPECT_EQ(b.sequence, 0u);
    EXPECT_EQ(io.now(), kStartNs + kPeriod30Ns);
    EXPECT_EQ(ns_of(b.timestamp), frame_us_ns(kStartNs, 0));
    b = buffer_of();
    ASSERT_EQ(call(io, nonblocking.fd(), VIDIOC_DQBUF, b), 0);  // the other node's frame came meanwhile
    EXPECT_EQ(b.sequence, 0u);
}

TEST(FakeV4l2, DqbufStreamonAndPollNeedTheirState) {
    FakeV4l2 io;
    io.add_node(node_spec(kLeft));
    const int fd = io.open(kLeft, O_RDWR);
    EXPECT_EQ(call(io, fd, VIDIOC_STREAMON, capture_type), EINVAL);  // no buffers
    v4l2_requestbuffers req = request_of(2);
    ASSERT_EQ(call(io, fd, VIDIOC_REQBUFS, req), 0);
    v4l2_buffer b = buffer_of();
    EXPECT_EQ(call(io, fd, VIDIOC_DQBUF, b), EINVAL);  // not streaming
    int output = V4L2_BUF_TYPE_VIDEO_OUTPUT;
    EXPECT_EQ(call(io, fd, VIDIOC_STREAMON, output), EINVAL);
    pollfd p{fd, POLLIN, 0};
    EXPECT_EQ(io.poll(&p, 1, 1000), 1);  // not streaming: POLLERR at once
    EXPECT_EQ(p.revents, POLLERR);
    EXPECT_EQ(io.now(), kStartNs);
    ASSERT_EQ(call(io, fd, VIDIOC_STREAMON, capture_type), 0);
    EXPECT_EQ(call(io, fd, VIDIOC_STREAMON, capture_type), 0);  // already streaming: fine
    EXPECT_EQ(io.poll(&p, 1, 1000), 1);                         // streaming but no QBUF yet: POLLERR too (the spec)
    EXPECT_EQ(p.revents, POLLERR);
    ASSERT_EQ(call(io, fd, VIDIOC_QBUF, b), 0);
    EXPECT_EQ(io.poll(&p, 1, 1000), 1);
    EXPECT_EQ(p.revents, POLLIN);
    pollfd output_only{fd, POLLOUT, 0};
    EXPECT_EQ(io.poll(&output_only, 1, 0), 0);  // only what was asked for is reported
    pollfd ignored[2] = {{-1, POLLIN, 0}, {fd + 7, POLLIN, 0}};
    EXPECT_EQ(io.poll(ignored, 2, 0), 1);
    EXPECT_EQ(ignored[0].revents, 0);
    EXPECT_EQ(ignored[1].revents, POLLNVAL);
    io.close(fd);
}

TEST(FakeV4l2, PollSleepsAndNeverHangs) {
    FakeV4l2 io(5'000'000'000);
    io.add_node(node_spec(kLeft));
    EXPECT_EQ(io.poll(nullptr, 0, 250), 0);
    EXPECT_EQ(io.now(), 5'250'000'000);
    Camera cam(io, kLeft);
    cam.setup(V4L2_PIX_FMT_GREY, {640, 480}, 2);
    cam.start();
    const v4l2_buffer a = cam.next();
    const v4l2_buffer b = cam.next();
    ASSERT_EQ(b.sequence, 1u);
    // Both buffers held by the application: nothing can ever come; a -1 wait returns after a second.
    pollfd p{cam.fd(), POLLIN, 0};
    const std::int64_t before = io.now();
    EXPECT_EQ(io.poll(&p, 1, -1), 0);
    EXPECT_EQ(io.now(), before + 1'000'000'000);
    v4l2_buffer d = buffer_of();
    EXPECT_EQ(call(io, cam.fd(), VIDIOC_DQBUF, d), EINTR);  // a blocking DQBUF likewise
    cam.queue(a.index);
    cam.queue(b.index);
}

TEST(FakeV4l2, FramesWithNoQueuedBufferAreLost) {
    FakeV4l2 io;
    io.add_node(node_spec(kLeft));
    Camera cam(io, kLeft);
    cam.setup(V4L2_PIX_FMT_GREY, {640, 480}, 2);
    cam.start();
    const v4l2_buffer a = cam.next();
    const v4l2_buffer b = cam.next();
    EXPECT_EQ(a.sequence, 0u);
    EXPECT_EQ(b.sequence, 1u);
    EXPECT_EQ(io.poll(nullptr, 0, 100), 0);  // frames 2, 3, 4 come with no buffer queued
    EXPECT_EQ(io.now(), kStartNs + 2 * kPeriod30Ns + 100 * kMs);
    EXPECT_EQ(io.frames_produced(kLeft), 5u);
    cam.queue(a.index);
    cam.queue(b.index);
    const v4l2_buffer c = cam.next();
    EXPECT_EQ(c.sequence, 5u);  // the gap counts the lost frames
    EXPECT_EQ(ns_of(c.timestamp), frame_us_ns(kStartNs, 5));
}

TEST(FakeV4l2, DropSequencesLeaveAGap) {
    FakeV4l2 io;
    io.add_node(node_spec(kLeft));
    io.drop_sequences(kLeft, 3, 2);
    Camera cam(io, kLeft);
    cam.setup();
    cam.start();
    const std::uint32_t expected[] = {0, 1, 2, 5, 6};
    for (std::uint32_t want : expected) {
        const v4l2_buffer b = cam.next();
        EXPECT_EQ(b.sequence, want);
        EXPECT_EQ(ns_of(b.timestamp), frame_us_ns(kStartNs, want));
        cam.queue(b.index);
    }
    EXPECT_EQ(io.frames_produced(kLeft), 7u);
}

TEST(FakeV4l2, FlagErrorMarksThatBufferOnce) {
    FakeV4l2 io;
    io.add_node(node_spec(kLeft));
    io.flag_error(kLeft, 2);
    Camera cam(io, kLeft);
    cam.setup();
    cam.start();
    for (std::uint32_t k = 0; k < 4; ++k) {
        const v4l2_buffer b = cam.next();
        EXPECT_EQ(b.sequence, k);
        EXPECT_TRUE(b.flags & V4L2_BUF_FLAG_DONE);
        if (k == 2) {
            EXPECT_TRUE(b.flags & V4L2_BUF_FLAG_ERROR);
            EXPECT_LT(b.bytesused, 640u * 480u);
        } else {
            EXPECT_FALSE(b.flags & V4L2_BUF_FLAG_ERROR);
            EXPECT_EQ(b.bytesused, 640u * 480u);
        }
        cam.queue(b.index);
    }
    // A new stream's sequence 2 is clean: the scripted error fired once.
    ASSERT_EQ(call(io, cam.fd(), VIDIOC_STREAMOFF, capture_type), 0);
    for (std::uint32_t i = 0; i < cam.count(); ++i) cam.queue(i);
    cam.start();
    for (std::uint32_t k = 0; k < 4; ++k) {
        const v4l2_buffer b = cam.next();
        EXPECT_EQ(b.sequence, k);
        EXPECT_FALSE(b.flags & V4L2_BUF_FLAG_ERROR);
        cam.queue(b.index);
    }
}

TEST(FakeV4l2, TimestampOffsetSkewsOneNode) {
    FakeV4l2 io;
    io.add_node(node_spec(kLeft));
    FakeNodeSpec right = node_spec(kRight);
    right.timestamp_offset_ns = 2 * kMs;
    io.add_node(right);
    Camera left_cam(io, kLeft);
    Camera right_cam(io, kRight);
    left_cam.setup();
    right_cam.setup();
    left_cam.start();
    right_cam.start();
    for (std::uint32_t k = 0; k < 6; ++k) {
        if (k == 3) io.set_timestamp_offset(kRight, -500'000);
        pollfd p[2] = {{left_cam.fd(), POLLIN, 0}, {right_cam.fd(), POLLIN, 0}};
        ASSERT_EQ(io.poll(p, 2, 1000), 2);  // same phase: both ready at once
        v4l2_buffer l = buffer_of(), r = buffer_of();
        ASSERT_EQ(call(io, left_cam.fd(), VIDIOC_DQBUF, l), 0);
        ASSERT_EQ(call(io, right_cam.fd(), VIDIOC_DQBUF, r), 0);
        EXPECT_EQ(l.sequence, k);
        EXPECT_EQ(r.sequence, k);
        EXPECT_EQ(ns_of(l.timestamp), frame_us_ns(kStartNs, k));
        EXPECT_EQ(ns_of(r.timestamp), frame_us_ns(kStartNs, k, kPeriod30Ns, k < 3 ? 2 * kMs : -500'000));
        left_cam.queue(l.index);
        right_cam.queue(r.index);
    }
}

TEST(FakeV4l2, PhaseShiftsTheFrameTimes) {
    FakeV4l2 io;
    io.add_node(node_spec(kLeft));
    FakeNodeSpec right = node_spec(kRight);
    right.phase_ns = 10 * kMs;
    io.add_node(right);
    Camera left_cam(io, kLeft);
    Camera right_cam(io, kRight);
    left_cam.setup();
    right_cam.setup();
    left_cam.start();
    right_cam.start();
    pollfd p[2] = {{left_cam.fd(), POLLIN, 0}, {right_cam.fd(), POLLIN, 0}};
    ASSERT_EQ(io.poll(p, 2, 1000), 1);
    EXPECT_EQ(p[0].revents, POLLIN);
    EXPECT_EQ(p[1].revents, 0);
    EXPECT_EQ(io.now(), kStartNs + kPeriod30Ns);
    v4l2_buffer l = buffer_of();
    ASSERT_EQ(call(io, left_cam.fd(), VIDIOC_DQBUF, l), 0);
    ASSERT_EQ(io.poll(p, 2, 1000), 1);
    EXPECT_EQ(p[1].revents, POLLIN);
    EXPECT_EQ(io.now(), kStartNs + kPeriod30Ns + 10 * kMs);
    v4l2_buffer r = buffer_of();
    ASSERT_EQ(call(io, right_cam.fd(), VIDIOC_DQBUF, r), 0);
    EXPECT_EQ(ns_of(r.timestamp) - ns_of(l.timestamp), 10 * kMs);
}

TEST(FakeV4l2, UnplugKillsTheFdsAndTheNode) {
    FakeV4l2 io;
    io.add_node(node_spec(kLeft, cv::Mat(480, 640, CV_8UC1, cv::Scalar(99))));
    Camera cam(io, kLeft);
    cam.setup();
    cam.start();
    io.unplug(kLeft, kStartNs + 50 * kMs);
    const v4l2_buffer held = cam.next();  // the frame at 33 ms still comes
    EXPECT_EQ(held.sequence, 0u);
    pollfd p{cam.fd(), POLLIN, 0};
    ASSERT_EQ(io.poll(&p, 1, 1000), 1);
    EXPECT_EQ(p.revents, POLLERR | POLLHUP);
    EXPECT_EQ(io.now(), kStartNs + 50 * kMs);  // woke at the unplug
    EXPECT_FALSE(io.streaming(kLeft));
    EXPECT_EQ(io.frames_produced(kLeft), 1u);

    v4l2_capability cap{};
    EXPECT_EQ(call(io, cam.fd(), VIDIOC_QUERYCAP, cap), ENODEV);
    v4l2_buffer b = buffer_of(held.index);
    EXPECT_EQ(call(io, cam.fd(), VIDIOC_QBUF, b), ENODEV);
    EXPECT_EQ(call(io, cam.fd(), VIDIOC_DQBUF, b), ENODEV);
    EXPECT_EQ(call(io, cam.fd(), VIDIOC_STREAMOFF, capture_type), ENODEV);
    int unknown = 0;
    EXPECT_EQ(call(io, cam.fd(), VIDIOC_G_INPUT, unknown), ENODEV);
    errno = 0;
    EXPECT_EQ(io.mmap(cam.length(), PROT_READ, MAP_SHARED, cam.fd(), 0), MAP_FAILED);
    EXPECT_EQ(errno, ENODEV);
    errno = 0;
    EXPECT_EQ(io.open(kLeft, O_RDWR), -1);
    EXPECT_EQ(errno, ENOENT);
    EXPECT_EQ(cam.data(held.index)[0], 99);  // mapped memory stays valid
    for (void* m : cam.maps()) EXPECT_EQ(io.munmap(m, cam.length()), 0);
    EXPECT_EQ(io.close(cam.fd()), 0);
    cam.forget();
    EXPECT_EQ(io.open_fds(), 0);
    EXPECT_EQ(io.mapped_regions(), 0);
}

TEST(FakeV4l2, ReplugGivesAFreshDevice) {
    FakeV4l2 io;
    io.add_node(node_spec(kLeft));
    const int old_fd = io.open(kLeft, O_RDWR);
    v4l2_format f = format_of(V4L2_PIX_FMT_YUYV, 640, 480);
    ASSERT_EQ(call(io, old_fd, VIDIOC_S_FMT, f), 0);
    v4l2_control gain{V4L2_CID_GAIN, 100};
    ASSERT_EQ(call(io, old_fd, VIDIOC_S_CTRL, gain), 0);
    io.unplug(kLeft, io.now());  // at once
    io.replug(kLeft, io.now() + 1'000'000'000);
    EXPECT_EQ(io.open(kLeft, O_RDWR), -1);
    EXPECT_EQ(io.poll(nullptr, 0, 1000), 0);
    Camera cam(io, kLeft);
    ASSERT_GE(cam.fd(), 0);
    EXPECT_EQ(io.opens(kLeft), 2);
    EXPECT_NE(cam.fd(), old_fd);
    v4l2_format g{};
    g.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    ASSERT_EQ(call(io, cam.fd(), VIDIOC_G_FMT, g), 0);
    EXPECT_EQ(g.fmt.pix.pixelformat, V4L2_PIX_FMT_GREY);  // defaults again
    EXPECT_EQ(io.control(kLeft, V4L2_CID_GAIN), 32);
    EXPECT_EQ(call(io, old_fd, VIDIOC_G_FMT, g), ENODEV);  // the old fd stays dead
    cam.setup();
    const std::int64_t t0 = io.now();
    cam.start();
    const v4l2_buffer b = cam.next();
    EXPECT_EQ(b.sequence, 0u);
    EXPECT_EQ(ns_of(b.timestamp), frame_us_ns(t0, 0));
    EXPECT_EQ(io.close(old_fd), 0);
}

TEST(FakeV4l2, StallTimesOutPollAndResumes) {
    FakeV4l2 io;
    io.add_node(node_spec(kLeft));
    Camera cam(io, kLeft);
    cam.setup();
    cam.start();
    v4l2_buffer b = cam.next();
    cam.queue(b.index);
    const std::int64_t stall_from = io.now(), stall_until = io.now() + 500 * kMs;
    io.stall(kLeft, stall_from, stall_until);
    pollfd p{cam.fd(), POLLIN, 0};
    EXPECT_EQ(io.poll(&p, 1, 100), 0);
    EXPECT_EQ(p.revents, 0);
    EXPECT_EQ(io.now(), stall_from + 100 * kMs);  // the clock moved by the timeout
    EXPECT_EQ(io.frames_produced(kLeft), 1u);
    b = cam.next(-1);
    EXPECT_EQ(b.sequence, 1u);  // a stall uses no sequence numbers
    EXPECT_GE(io.now(), stall_until);
    EXPECT_LT(io.now(), stall_until + kPeriod30Ns);
    EXPECT_EQ((io.now() - kStartNs) % kPeriod30Ns, 0);  // back on the frame grid
}

TEST(FakeV4l2, SParmPicksTheNearestRate) {
    FakeV4l2 io;
    io.add_node(node_spec(kLeft));
    const int fd = io.open(kLeft, O_RDWR);
    v4l2_streamparm parm{};
    parm.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    ASSERT_EQ(call(io, fd, VIDIOC_G_PARM, parm), 0);
    EXPECT_EQ(parm.parm.capture.capability, V4L2_CAP_TIMEPERFRAME);
    EXPECT_EQ(parm.parm.capture.timeperframe.numerator, 1u);
    EXPECT_EQ(parm.parm.capture.timeperframe.denominator, 30u);
    parm.parm.capture.timeperframe = {1, 20};  // 20 Hz: 15 is nearest
    ASSERT_EQ(call(io, fd, VIDIOC_S_PARM, parm), 0);
    EXPECT_EQ(parm.parm.capture.timeperframe.numerator, 1u);
    EXPECT_EQ(parm.parm.capture.timeperframe.denominator, 15u);
    EXPECT_DOUBLE_EQ(io.frame_rate_hz(kLeft), 15.0);
    parm.parm.capture.timeperframe = {0, 0};  // the spec: zero resets to the nominal rate
    ASSERT_EQ(call(io, fd, VIDIOC_S_PARM, parm), 0);
    EXPECT_DOUBLE_EQ(io.frame_rate_hz(kLeft), 30.0);
    parm.parm.capture.timeperframe = {1, 8};
    ASSERT_EQ(call(io, fd, VIDIOC_S_PARM, parm), 0);
    EXPECT_EQ(parm.parm.capture.timeperframe.numerator, 2u);
    EXPECT_EQ(parm.parm.capture.timeperframe.denominator, 15u);
    v4l2_streamparm read{};
    read.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    ASSERT_EQ(call(io, fd, VIDIOC_G_PARM, read), 0);
    EXPECT_EQ(read.parm.capture.timeperframe.denominator, 15u);
    io.close(fd);

    Camera cam(io, kLeft);
    cam.setup();
    const std::int64_t t0 = io.now();
    cam.start();
    for (std::uint32_t k = 0; k < 3; ++k) {
        const v4l2_buffer b = cam.next();
        EXPECT_EQ(ns_of(b.timestamp), frame_us_ns(t0, k, 133'333'333));  // 7.5 Hz
        cam.queue(b.index);
    }
    EXPECT_EQ(call(io, cam.fd(), VIDIOC_S_PARM, parm), EBUSY);  // not while streaming

    FakeNodeSpec fixed = node_spec(kRight);
    fixed.has_frame_rate = false;
    io.add_node(fixed);
    const int fd2 = io.open(kRight, O_RDWR);
    v4l2_streamparm p2{};
    p2.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    p2.parm.capture.timeperframe = {1, 15};
    ASSERT_EQ(call(io, fd2, VIDIOC_S_PARM, p2), 0);  // accepted, changes nothing
    EXPECT_EQ(p2.parm.capture.capability, 0u);
    EXPECT_EQ(p2.parm.capture.timeperframe.denominator, 30u);
    EXPECT_DOUBLE_EQ(io.frame_rate_hz(kRight), 30.0);
    io.close(fd2);
}

TEST(FakeV4l2, ControlsHaveRangesDefaultsAndAutoClusters) {
    FakeV4l2 io;
    io.add_node(node_spec(kLeft));
    const int fd = io.open(kLeft, O_RDWR);
    const auto query = [&](std::uint32_t id) {
        v4l2_queryctrl q{};
        q.id = id;
        EXPECT_EQ(call(io, fd, VIDIOC_QUERYCTRL, q), 0) << id;
        return q;
    };
    v4l2_queryctrl q = query(V4L2_CID_EXPOSURE_AUTO);
    EXPECT_EQ(q.type, V4L2_CTRL_TYPE_MENU);
    EXPECT_EQ(q.minimum, V4L2_EXPOSURE_AUTO);
    EXPECT_EQ(q.maximum, V4L2_EXPOSURE_MANUAL);
    EXPECT_EQ(q.default_value, V4L2_EXPOSURE_AUTO);
    q = query(V4L2_CID_EXPOSURE_ABSOLUTE);
    EXPECT_EQ(q.type, V4L2_CTRL_TYPE_INTEGER);
    EXPECT_EQ(q.minimum, 1);
    EXPECT_EQ(q.maximum, 10000);
    EXPECT_EQ(q.default_value, 100);
    EXPECT_TRUE(q.flags & V4L2_CTRL_FLAG_INACTIVE);  // auto exposure is on
    q = query(V4L2_CID_AUTOGAIN);
    EXPECT_EQ(q.type, V4L2_CTRL_TYPE_BOOLEAN);
    EXPECT_EQ(q.default_value, 1);
    q = query(V4L2_CID_GAIN);
    EXPECT_EQ(q.minimum, 0);
    EXPECT_EQ(q.maximum, 255);
    EXPECT_EQ(q.default_value, 32);
    EXPECT_TRUE(q.flags & V4L2_CTRL_FLAG_INACTIVE);

    v4l2_querymenu menu{};
    menu.id = V4L2_CID_EXPOSURE_AUTO;
    EXPECT_EQ(call(io, fd, VIDIOC_QUERYMENU, menu), 0);
    menu.index = 2;
    EXPECT_EQ(call(io, fd, VIDIOC_QUERYMENU, menu), EINVAL);

    // NEXT_CTRL walks the controls in id order.
    std::vector<std::uint32_t> ids;
    v4l2_queryctrl walk{};
    walk.id = V4L2_CTRL_FLAG_NEXT_CTRL;
    while (call(io, fd, VIDIOC_QUERYCTRL, walk) == 0) {
        ids.push_back(walk.id);
        walk.id |= V4L2_CTRL_FLAG_NEXT_CTRL;
    }
    EXPECT_EQ(ids, (std::vector<std::uint32_t>{V4L2_CID_AUTOGAIN, V4L2_CID_GAIN, V4L2_CID_EXPOSURE_AUTO,
                                               V4L2_CID_EXPOSURE_ABSOLUTE}));

    v4l2_control c{V4L2_CID_GAIN, 0};
    ASSERT_EQ(call(io, fd, VIDIOC_G_CTRL, c), 0);
    EXPECT_EQ(c.value, 32);
    c.value = 200;  // inactive, still taken
    ASSERT_EQ(call(io, fd, VIDIOC_S_CTRL, c), 0);
    EXPECT_EQ(io.control(kLeft, V4L2_CID_GAIN), 200);
    c.value = 256;
    EXPECT_EQ(call(io, fd, VIDIOC_S_CTRL, c), ERANGE);
    c.value = -1;
    EXPECT_EQ(call(io, fd, VIDIOC_S_CTRL, c), ERANGE);
    EXPECT_EQ(io.control(kLeft, V4L2_CID_GAIN), 200);
    v4l2_control autogain{V4L2_CID_AUTOGAIN, 0};
    ASSERT_EQ(call(io, fd, VIDIOC_S_CTRL, autogain), 0);
    EXPECT_FALSE(query(V4L2_CID_GAIN).flags & V4L2_CTRL_FLAG_INACTIVE);
    v4l2_control mode{V4L2_CID_EXPOSURE_AUTO, V4L2_EXPOSURE_MANUAL};
    ASSERT_EQ(call(io, fd, VIDIOC_S_CTRL, mode), 0);
    EXPECT_FALSE(query(V4L2_CID_EXPOSURE_ABSOLUTE).flags & V4L2_CTRL_FLAG_INACTIVE);
    mode.value = V4L2_EXPOSURE_APERTURE_PRIORITY;  // not in this menu
    EXPECT_EQ(call(io, fd, VIDIOC_S_CTRL, mode), ERANGE);
    v4l2_control exposure{V4L2_CID_EXPOSURE_ABSOLUTE, 0};
    EXPECT_EQ(call(io, fd, VIDIOC_S_CTRL, exposure), ERANGE);
    exposure.value = 10000;
    ASSERT_EQ(call(io, fd, VIDIOC_S_CTRL, exposure), 0);
    EXPECT_EQ(io.control(kLeft, V4L2_CID_EXPOSURE_ABSOLUTE), 10000);

    v4l2_control brightness{V4L2_CID_BRIGHTNESS, 0};
    EXPECT_EQ(call(io, fd, VIDIOC_G_CTRL, brightness), EINVAL);
    EXPECT_EQ(call(io, fd, VIDIOC_S_CTRL, brightness), EINVAL);
    v4l2_queryctrl unknown{};
    unknown.id = V4L2_CID_BRIGHTNESS;
    EXPECT_EQ(call(io, fd, VIDIOC_QUERYCTRL, unknown), EINVAL);
    io.close(fd);

    FakeNodeSpec bare = node_spec(kRight);
    bare.has_exposure_controls = false;
    bare.has_gain_controls = false;
    io.add_node(bare);
    const int fd2 = io.open(kRight, O_RDWR);
    v4l2_control g{V4L2_CID_GAIN, 10};
    EXPECT_EQ(call(io, fd2, VIDIOC_S_CTRL, g), EINVAL);
    v4l2_queryctrl first{};
    first.id = V4L2_CTRL_FLAG_NEXT_CTRL;
    EXPECT_EQ(call(io, fd2, VIDIOC_QUERYCTRL, first), EINVAL);
    EXPECT_THROW(io.control(kRight, V4L2_CID_GAIN), std::invalid_argument);
    io.close(fd2);
}

TEST(FakeV4l2, YuyvPacksAKnownColourAndGrey) {
    const cv::Scalar bgr(30, 120, 200);
    cv::Mat one(1, 1, CV_8UC3, bgr), yuv;
    cv::cvtColor(one, yuv, cv::COLOR_BGR2YUV);
    const cv::Vec3b want = yuv.at<cv::Vec3b>(0, 0);
    // Y = 0.299 R + 0.587 G + 0.114 B = 133.7; U = 0.492 (B - Y) + 128 = 77.0; V = 0.877 (R - Y) + 128 = 186.1.
    EXPECT_NEAR(want[0], 134, 1);
    EXPECT_NEAR(want[1], 77, 1);
    EXPECT_NEAR(want[2], 186, 1);

    FakeV4l2 io;
    io.add_node(node_spec(kLeft, solid({640, 480}, bgr)));
    io.add_node(node_spec(kRight, cv::Mat(480, 640, CV_8UC1, cv::Scalar(90))));
    Camera colour(io, kLeft);
    Camera grey(io, kRight);
    colour.setup(V4L2_PIX_FMT_YUYV, {64, 48});
    grey.setup(V4L2_PIX_FMT_YUYV, {64, 48});
    colour.start();
    grey.start();
    const v4l2_buffer c = colour.next();
    const v4l2_buffer g = grey.next();
    ASSERT_EQ(c.bytesused, 64u * 48u * 2u);
    ASSERT_EQ(g.bytesused, 64u * 48u * 2u);
    const std::uint8_t* cp = colour.data(c.index);
    const std::uint8_t* gp = grey.data(g.index);
    int mismatches = 0;
    for (std::size_t i = 0; i < 64 * 48 * 2; i += 4) {
        mismatches += cp[i] != want[0] || cp[i + 1] != want[1] || cp[i + 2] != want[0] || cp[i + 3] != want[2];
        mismatches += gp[i] != 90 || gp[i + 1] != 128 || gp[i + 2] != 90 || gp[i + 3] != 128;
    }
    EXPECT_EQ(mismatches, 0);
}

TEST(FakeV4l2, GreyIsTheImageAsGreyAtTheNegotiatedSize) {
    const cv::Scalar bgr(30, 120, 200);
    cv::Mat one(1, 1, CV_8UC3, bgr), grey_one;
    cv::cvtColor(one, grey_one, cv::COLOR_BGR2GRAY);
    FakeV4l2 io;
    io.add_node(node_spec(kLeft, solid({640, 480}, bgr)));
    Camera cam(io, kLeft);
    cam.setup(V4L2_PIX_FMT_GREY, {320, 240});
    EXPECT_EQ(cam.format().fmt.pix.width, 320u);
    cam.start();
    const v4l2_buffer b = cam.next();
    ASSERT_EQ(b.bytesused, 320u * 240u);
    const cv::Mat view(240, 320, CV_8UC1, const_cast<std::uint8_t*>(cam.data(b.index)));
    EXPECT_EQ(cv::countNonZero(view != grey_one.at<std::uint8_t>(0, 0)), 0);
}

TEST(FakeV4l2, MjpegDecodesBackToTheImage) {
    cv::Mat image(240, 320, CV_8UC3);
    for (int y = 0; y < image.rows; ++y)
        for (int x = 0; x < image.cols; ++x)
            image.at<cv::Vec3b>(y, x) =
                cv::Vec3b(static_cast<std::uint8_t>(x * 255 / 319), static_cast<std::uint8_t>(y * 255 / 239), 128);
    cv::rectangle(image, {60, 40}, {200, 160}, cv::Scalar(20, 200, 40), cv::FILLED);
    FakeV4l2 io;
    io.add_node(node_spec(kLeft, image));
    Camera cam(io, kLeft);
    cam.setup(V4L2_PIX_FMT_MJPEG, {320, 240});
    cam.start();
    const v4l2_buffer b = cam.next();
    ASSERT_GT(b.bytesused, 100u);
    EXPECT_LT(b.bytesused, cam.format().fmt.pix.sizeimage);
    const std::uint8_t* p = cam.data(b.index);
    EXPECT_EQ(p[0], 0xFF);  // SOI
    EXPECT_EQ(p[1], 0xD8);
    const std::vector<std::uint8_t> bytes(p, p + b.bytesused);
    const cv::Mat decoded = cv::imdecode(bytes, cv::IMREAD_COLOR);
    ASSERT_EQ(decoded.size(), image.size());
    cv::Mat diff;
    cv::absdiff(decoded, image, diff);
    const cv::Scalar mean = cv::mean(diff);
    for (int c = 0; c < 3; ++c) EXPECT_LT(mean[c], 3.0) << c;
    // The same bytes every frame.
    cam.queue(b.index);
    const v4l2_buffer b2 = cam.next();
    ASSERT_EQ(b2.bytesused, b.bytesused);
    EXPECT_EQ(std::memcmp(cam.data(b2.index), bytes.data(), bytes.size()), 0);
}

TEST(FakeV4l2, CloseStopsTheStreamAndKeepsMappings) {
    FakeV4l2 io;
    io.add_node(node_spec(kLeft, cv::Mat(480, 640, CV_8UC1, cv::Scalar(55))));
    Camera cam(io, kLeft);
    cam.setup();
    cam.start();
    const v4l2_buffer b = cam.next();
    ASSERT_EQ(io.close(cam.fd()), 0);  // no STREAMOFF, no munmap, no REQBUFS 0
    EXPECT_FALSE(io.streaming(kLeft));
    EXPECT_EQ(io.queued_buffers(kLeft), 0);
    EXPECT_EQ(io.open_fds(), 0);
    EXPECT_EQ(io.mapped_regions(), 4);
    EXPECT_EQ(cam.data(b.index)[0], 55);  // still mapped
    for (void* m : cam.maps()) EXPECT_EQ(io.munmap(m, cam.length()), 0);
    EXPECT_EQ(io.mapped_regions(), 0);
    cam.forget();
    Camera again(io, kLeft);  // the buffers went with the owner: a new open can take them
    again.setup();
    again.start();
    EXPECT_EQ(again.next().sequence, 0u);
}

TEST(FakeV4l2, SecondFdCannotTakeTheBuffers) {
    FakeV4l2 io;
    io.add_node(node_spec(kLeft));
    Camera owner(io, kLeft);
    owner.setup();
    const int other = io.open(kLeft, O_RDWR);
    ASSERT_GE(other, 0);
    v4l2_capability cap{};
    EXPECT_EQ(call(io, other, VIDIOC_QUERYCAP, cap), 0);
    v4l2_format g{};
    g.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    EXPECT_EQ(call(io, other, VIDIOC_G_FMT, g), 0);
    EXPECT_EQ(call(io, other, VIDIOC_S_FMT, g), EBUSY);
    v4l2_requestbuffers req = request_of(2);
    EXPECT_EQ(call(io, other, VIDIOC_REQBUFS, req), EBUSY);
    v4l2_buffer b = buffer_of(0);
    EXPECT_EQ(call(io, other, VIDIOC_QUERYBUF, b), 0);  // anyone may query
    EXPECT_EQ(call(io, other, VIDIOC_QBUF, b), EBUSY);
    EXPECT_EQ(call(io, other, VIDIOC_STREAMON, capture_type), EBUSY);
    EXPECT_EQ(io.close(other), 0);  // not the owner: the buffers stay
    owner.start();
    EXPECT_EQ(owner.next().sequence, 0u);
}

TEST(FakeV4l2, SteadyStateAllocatesNothing) {
    if (!roomsense::app::heap_counting_enabled()) GTEST_SKIP() << "heap counting is off in this build";
    FakeV4l2 io;
    io.add_node(node_spec(kLeft));
    FakeNodeSpec right = node_spec(kRight);
    right.phase_ns = 3 * kMs;
    io.add_node(right);
    io.drop_sequences(kRight, 50, 3);
    io.flag_error(kLeft, 60);
    io.stall(kLeft, kStartNs + 2'000'000'000, kStartNs + 2'200'000'000);
    Camera left_cam(io, kLeft);
    Camera right_cam(io, kRight);
    left_cam.setup(V4L2_PIX_FMT_YUYV, {640, 480});
    right_cam.setup(V4L2_PIX_FMT_MJPEG, {640, 480});
    left_cam.start();
    right_cam.start();
    pollfd p[2] = {{left_cam.fd(), POLLIN, 0}, {right_cam.fd(), POLLIN, 0}};
    const auto run = [&](int frames) {
        int failures = 0, got = 0;
        while (got < frames) {
            if (io.poll(p, 2, 200) < 0) ++failures;
            for (int i = 0; i < 2; ++i) {
                if ((p[i].revents & POLLIN) == 0) continue;
                v4l2_buffer b{};
                b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
                b.memory = V4L2_MEMORY_MMAP;
                if (io.ioctl(p[i].fd, VIDIOC_DQBUF, &b) != 0) ++failures;
                if (io.ioctl(p[i].fd, VIDIOC_QBUF, &b) != 0) ++failures;
                ++got;
            }
            if (io.now_ns() <= 0) ++failures;
        }
        return failures;
    };
    ASSERT_EQ(run(20), 0);  // warm-up
    const std::uint64_t before = roomsense::app::heap_allocation_count();
    const int failures = run(300);  // through the drops, the error and the stall
    const std::uint64_t allocations = roomsense::app::heap_allocation_count() - before;
    EXPECT_EQ(failures, 0);
    EXPECT_EQ(allocations, 0u);
}
