// FakeV4l2: an in-process V4L2 capture driver behind DeviceIo, so the V4L2 backend can be tested with no
// camera. It follows the V4L2 API (videodev2.h, the kernel's V4L2 documentation and videobuf2's behaviour)
// for the calls the backend makes: QUERYCAP, ENUM_FMT/FRAMESIZES/FRAMEINTERVALS, G/TRY/S_FMT, REQBUFS
// (MMAP), QUERYBUF, mmap/munmap, QBUF/DQBUF, STREAMON/OFF, G/S_PARM, QUERYCTRL/QUERYMENU/G_CTRL/S_CTRL;
// any other request fails with ENOTTY.
//
// The clock is virtual: it moves only in poll() (and a blocking DQBUF, which waits as poll would), and
// frames are produced as it moves: frame k of a stream at streamon_ns + phase_ns + (k + 1) * period_ns.
// Scripted events (drops, error-flagged buffers, stalls, unplug/replug, skew) model what goes wrong with
// real cameras. Once buffers are allocated and streaming, poll, QBUF, DQBUF, frame production and
// now_ns take no heap memory (the allocation guard counts this fake too).
//
// Behaviours worth knowing (videobuf2's, the V4L2 documentation's):
// - poll: POLLIN|POLLRDNORM (as asked in events) for a done buffer; POLLERR when the fd is not streaming
//   or no QBUF came since REQBUFS/STREAMOFF; POLLERR|POLLHUP once unplugged; POLLNVAL for an unknown fd.
//   A wait that nothing can ever end (timeout < 0, no buffer queued, no unplug to come) returns 0 after
//   1 s of fake time instead of hanging; a blocking DQBUF in that state fails with EINTR after 1 s.
// - The fd that called REQBUFS owns the buffers: REQBUFS/QBUF/DQBUF/STREAMON/STREAMOFF from another fd
//   fail with EBUSY; closing the owner stops the stream and frees the buffers (mappings stay valid).
// - S_PARM while streaming fails with EBUSY (as uvcvideo); S_FMT with buffers allocated with EBUSY.
// - fds count up from 1000 and are never reused, so a closed or invented fd gives EBADF.
#pragma once

#include "hal/source/v4l2/device_io.hpp"

#include <linux/videodev2.h>

#include <opencv2/core.hpp>

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace roomsense::testing {

namespace fake_v4l2_detail {  // the fake's inner state, defined in fake_v4l2.cpp
struct Node;
struct Device;
struct FdEntry;
struct Mapping;
}  // namespace fake_v4l2_detail

// One pixel format a node offers, with its discrete frame sizes and frame rates (the same rates for
// every size). fourcc: V4L2_PIX_FMT_GREY, V4L2_PIX_FMT_YUYV (even widths) or V4L2_PIX_FMT_MJPEG.
struct FakeFormat {
    std::uint32_t fourcc = V4L2_PIX_FMT_GREY;
    std::vector<cv::Size> sizes{{640, 480}};
    std::vector<double> rates_hz{30.0};
};

// A video node as add_node() takes it.
struct FakeNodeSpec {
    std::string path;
    std::string driver = "fakecam", card = "Fake stereo camera", bus_info = "platform:fake";
    std::uint32_t device_caps = V4L2_CAP_VIDEO_CAPTURE | V4L2_CAP_STREAMING;
    std::vector<FakeFormat> formats;       // in ENUM_FMT order; the first is the default (first size, rate)
    cv::Mat image;                         // CV_8UC1 or CV_8UC3 (BGR): what every frame shows, resized at STREAMON
    std::int64_t timestamp_offset_ns = 0;  // added to this node's buffer timestamps (left/right skew)
    std::int64_t phase_ns = 0;             // frame k comes at streamon + phase_ns + (k + 1) * period
    bool has_exposure_controls = true;     // V4L2_CID_EXPOSURE_AUTO (menu AUTO/MANUAL), V4L2_CID_EXPOSURE_ABSOLUTE
    bool has_gain_controls = true;         // V4L2_CID_AUTOGAIN (bool), V4L2_CID_GAIN (0..255)
    bool has_frame_rate = true;            // V4L2_CAP_TIMEPERFRAME in G_PARM/S_PARM
    int max_buffers = 8;                   // REQBUFS clamps count into [2, max_buffers]
};

class FakeV4l2 final : public roomsense::hal::v4l2::DeviceIo {
public:
    // The fake clock starts at start_ns (CLOCK_MONOTONIC-like: never 0, never goes back).
    explicit FakeV4l2(std::int64_t start_ns = 1'000'000'000);
    ~FakeV4l2() override;
    FakeV4l2(const FakeV4l2&) = delete;
    FakeV4l2& operator=(const FakeV4l2&) = delete;

    // Adds a node before use; throws std::invalid_argument on a spec the fake cannot model (no formats, an
    // unknown or repeated fourcc, no sizes or rates, an odd YUYV width, an image not CV_8UC1/CV_8UC3,
    // max_buffers below 2, a taken path).
    void add_node(FakeNodeSpec spec);

    // Scripted events. Times are on the fake clock; an event time already past takes effect at once.
    // Sequences are the node's V4L2 frame sequence numbers (from 0 at each STREAMON); each scripted
    // sequence fires once, the first time the node produces that number after it was scripted.
    // Unknown paths throw std::invalid_argument.
    //
    // The driver loses these frames: never delivered, their sequence numbers still used (a gap).
    void drop_sequences(const std::string& path, std::uint32_t first, std::uint32_t count);
    // That frame's buffer comes back with V4L2_BUF_FLAG_ERROR and only half its bytes (bytesused partial).
    void flag_error(const std::string& path, std::uint32_t sequence);
    // From at_ns: every call on an fd open on the node fails with ENODEV (close and munmap still work,
    // mapped memory stays valid), poll reports POLLERR|POLLHUP, open() of the path fails with ENOENT.
    void unplug(const std::string& path, std::int64_t at_ns);
    // From at_ns open() works again, on a fresh device state (defaults; old fds stay dead).
    void replug(const std::string& path, std::int64_t at_ns);
    // No frames are produced in [from_ns, until_ns): no buffer filled, no sequence number used.
    void stall(const std::string& path, std::int64_t from_ns, std::int64_t until_ns);
    // Changes the node's timestamp skew from now on (frames already produced keep theirs).
    void set_timestamp_offset(const std::string& path, std::int64_t offset_ns);

    // Introspection for tests. Per-node values are the node's latest device state (after an unplug, the
    // dead one until a fresh open). Unknown paths (and absent controls) throw std::invalid_argument.
    std::int64_t now() const;                                               // the fake clock
    int open_fds() const;                                                   // fds currently open (all nodes)
    int opens(const std::string& path) const;                               // successful open() calls so far
    bool streaming(const std::string& path) const;                          // streaming and not unplugged
    std::uint32_t frames_produced(const std::string& path) const;           // sequence numbers used since STREAMON
    int queued_buffers(const std::string& path) const;                      // held by the driver: queued, not yet done
    std::int32_t control(const std::string& path, std::uint32_t id) const;  // a control's current value
    double frame_rate_hz(const std::string& path) const;                    // the current frame rate
    int mapped_regions() const;                                             // mmaps not yet unmapped (all nodes)

    // DeviceIo.
    int open(const char* path, int flags) override;
    int close(int fd) override;
    int ioctl(int fd, unsigned long request, void* arg) override;
    void* mmap(std::size_t length, int prot, int flags, int fd, off_t offset) override;
    int munmap(void* address, std::size_t length) override;
    int poll(pollfd* fds, nfds_t nfds, int timeout_ms) override;
    std::int64_t now_ns() override;

private:
    using Node = fake_v4l2_detail::Node;
    using Device = fake_v4l2_detail::Device;
    using FdEntry = fake_v4l2_detail::FdEntry;
    using Mapping = fake_v4l2_detail::Mapping;

    Node& node_at(const std::string& path);
    const Node& node_at(const std::string& path) const;
    FdEntry* entry(int fd);
    const FdEntry* entry(int fd) const;

    // The clock and production.
    void advance_to(std::int64_t at_ns);
    void catch_up(Node& node, std::int64_t to_ns);
    std::int64_t next_event_ns() const;
    void produce(Node& node, Device& device, std::int64_t at_ns);

    // poll's readiness.
    short ready_events(const pollfd& p) const;
    int scan(pollfd* fds, nfds_t nfds) const;
    bool can_become_ready(const pollfd* fds, nfds_t nfds) const;

    int dispatch(int fd, unsigned long request, void* arg);  // ioctl without the heap-count pause
    // The ioctls, on an fd whose device is alive.
    int querycap(const Node& node, v4l2_capability& cap) const;
    int enum_fmt(const Node& node, v4l2_fmtdesc& desc) const;
    int enum_framesizes(const Node& node, v4l2_frmsizeenum& size) const;
    int enum_frameintervals(const Node& node, v4l2_frmivalenum& interval) const;
    int g_fmt(const Node& node, const Device& device, v4l2_format& format) const;
    int try_fmt(const Node& node, v4l2_format& format, bool set, Device* device) const;
    int reqbufs(int fd, const Node& node, Device& device, v4l2_requestbuffers& req);
    int querybuf(const Device& device, v4l2_buffer& buffer) const;
    int qbuf(int fd, Device& device, v4l2_buffer& buffer);
    int dqbuf(int fd, const FdEntry& fd_entry, Device& device, v4l2_buffer& buffer);
    int streamon(int fd, const Node& node, Device& device, int type);
    int streamoff(int fd, Device& device, int type);
    int g_parm(const Node& node, const Device& device, v4l2_streamparm& parm) const;
    int s_parm(const Node& node, Device& device, v4l2_streamparm& parm);
    int queryctrl(const Node& node, const Device& device, v4l2_queryctrl& query) const;
    int querymenu(const Node& node, v4l2_querymenu& menu) const;
    int g_ctrl(const Node& node, const Device& device, v4l2_control& ctrl) const;
    int s_ctrl(const Node& node, Device& device, v4l2_control& ctrl);

    std::int64_t now_ns_;
    std::vector<std::unique_ptr<Node>> nodes_;
    std::vector<FdEntry> fds_;  // fd kFirstFd + i; never reused, so a stale fd gives EBADF
    std::vector<Mapping> mappings_;
};

}  // namespace roomsense::testing
