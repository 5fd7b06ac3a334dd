// V4l2Camera: one V4L2 capture node streaming into memory-mapped buffers (the V4L2 specification's
// "Streaming I/O (Memory Mapping)"). start() negotiates the format, frame rate and controls, requests
// and maps the buffers and queues them all; dequeue() takes a filled buffer without blocking and
// requeue() hands it back. After start-up nothing here allocates: a restart after an unplug reuses
// the fixed tables, and errors are written into a fixed buffer.
#pragma once

#include "hal/source/v4l2/device_io.hpp"

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

namespace roomsense::hal::v4l2 {

// A camera that cannot be set up as configured (start-up only): one line naming the node and what it offers.
class DeviceError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

enum class PixelFormat { Auto, Grey, Yuyv, Mjpeg };
enum class ControlMode { Auto, Fixed, Leave };  // Leave: whatever the camera is set to

struct CameraRequest {
    std::string path;                        // /dev/videoN
    int width = 640, height = 480;           // the node's frame (2W x H for a side-by-side stereo camera)
    PixelFormat format = PixelFormat::Auto;  // Auto: GREY, then YUYV, then MJPEG, the first offered at the size
    double frame_rate_hz = 20;
    int buffers = 4;
    ControlMode exposure_mode = ControlMode::Auto;
    int exposure_100us = 100;  // V4L2_CID_EXPOSURE_ABSOLUTE is in units of 100 us
    ControlMode gain_mode = ControlMode::Auto;
    int gain_value = 32;
};

// The format the node agreed to.
struct Negotiated {
    std::uint32_t fourcc = 0;
    int width = 0, height = 0, bytes_per_line = 0;
    std::uint32_t size_image = 0;
    double frame_rate_hz = 0;  // the node's own figure; 0 = it has no frame-rate control
    int buffers = 0;
};

struct DequeuedBuffer {
    int index = -1;
    const std::uint8_t* data = nullptr;
    std::uint32_t bytes_used = 0;
    std::uint32_t sequence = 0;  // the driver's frame count since STREAMON (lost frames leave gaps)
    std::int64_t t_ns = 0;       // the driver's timestamp (CLOCK_MONOTONIC)
    bool error = false;          // V4L2_BUF_FLAG_ERROR: the data may be corrupt
};

enum class Dequeue { Buffer, Empty, Gone, Failed };

class V4l2Camera {
public:
    static constexpr int kMaxBuffers = 32;

    V4l2Camera(DeviceIo& io, CameraRequest request);
    ~V4l2Camera();
    V4l2Camera(const V4l2Camera&) = delete;
    V4l2Camera& operator=(const V4l2Camera&) = delete;

    // Opens, negotiates, maps, queues and streams. False with error() set when the node is not there
    // or refuses (an unplugged camera: errno ENOENT or ENODEV, see gone()).
    bool start();
    // The first start: as start(), but a camera that does not offer what the config asks for
    // throws DeviceError naming what it does offer.
    void start_or_throw();
    // Streams off, unmaps, frees the buffers and closes; safe on a dead node.
    void stop();

    Dequeue dequeue(DequeuedBuffer& out);
    // False when the node is gone (ENODEV) or refuses (error() says).
    bool requeue(int index);

    bool running() const { return fd_ >= 0; }
    int fd() const { return fd_; }
    // The last failure was an unplugged or missing device (ENODEV, ENOENT, ENXIO).
    bool gone() const { return gone_; }
    const char* error() const { return error_; }
    const CameraRequest& request() const { return request_; }
    const Negotiated& negotiated() const { return negotiated_; }
    // Notes of the first start for the start-up report (a control the camera lacks, a rate it chose).
    const std::string& notes() const { return notes_; }

private:
    bool fail(int errno_value, const char* what);
    bool negotiate_format();
    void set_frame_rate();
    bool set_control(std::uint32_t id, std::int32_t value, const char* name);
    bool set_controls();

    DeviceIo& io_;
    CameraRequest request_;
    Negotiated negotiated_;
    int fd_ = -1;
    bool gone_ = false;
    bool first_start_ = true;
    bool format_mismatch_ = false;  // start() failed because the node does not offer the format or size
    char error_[320] = {};
    std::string notes_;
    struct Mapping {
        void* address = nullptr;
        std::size_t length = 0;
    };
    Mapping mappings_[kMaxBuffers];
    int mapped_ = 0;
    bool requested_ = false;
};

// The fourcc as four characters ("YUYV").
struct FourccText {
    char text[5];
};
FourccText fourcc_text(std::uint32_t fourcc);

// What a node offers: for `roomsense devices` and for the start-up error that lists the choices.
struct NodeFormat {
    std::uint32_t fourcc = 0;
    std::string description;
    struct Size {
        int width = 0, height = 0;
        std::vector<double> rates_hz;
    };
    std::vector<Size> sizes;
};
struct NodeControl {
    std::string name;  // the driver's
    std::uint32_t id = 0;
    std::int32_t minimum = 0, maximum = 0, default_value = 0;
};
struct NodeInfo {
    std::string path, driver, card, bus_info;
    std::uint32_t device_caps = 0;
    bool capture = false;  // a video capture node with streaming I/O
    std::vector<NodeFormat> formats;
    std::vector<NodeControl> controls;  // those roomsense sets: exposure and gain, auto and fixed
};
// Reads a node's identity and formats (allocates; not for the loop). False with `error` set when it
// cannot be opened or queried.
bool describe_node(DeviceIo& io, const std::string& path, NodeInfo& info, std::string& error);
// "GREY 640x480 (30, 15 Hz), ..." in one line.
std::string formats_text(const NodeInfo& info);

}  // namespace roomsense::hal::v4l2
