#include "hal/source/v4l2/v4l2_camera.hpp"

#include "hal/format.hpp"

#include <fcntl.h>
#include <linux/videodev2.h>
#include <sys/mman.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>

namespace roomsense::hal::v4l2 {
namespace {

const char* format_name(PixelFormat f) {
    switch (f) {
        case PixelFormat::Grey: return "GREY";
        case PixelFormat::Yuyv: return "YUYV";
        case PixelFormat::Mjpeg: return "MJPG";
        case PixelFormat::Auto: break;
    }
    return "auto (GREY, YUYV or MJPG)";
}

std::uint32_t fourcc_of(PixelFormat f) {
    switch (f) {
        case PixelFormat::Grey: return V4L2_PIX_FMT_GREY;
        case PixelFormat::Yuyv: return V4L2_PIX_FMT_YUYV;
        case PixelFormat::Mjpeg: return V4L2_PIX_FMT_MJPEG;
        case PixelFormat::Auto: break;
    }
    return 0;
}

bool is_gone(int errno_value) { return errno_value == ENODEV || errno_value == ENOENT || errno_value == ENXIO; }

}  // namespace

FourccText fourcc_text(std::uint32_t fourcc) {
    FourccText t{};
    for (int i = 0; i < 4; ++i) {
        const char c = static_cast<char>((fourcc >> (8 * i)) & 0xff);
        t.text[i] = (c >= 0x20 && c < 0x7f) ? c : '?';
    }
    t.text[4] = '\0';
    return t;
}

V4l2Camera::V4l2Camera(DeviceIo& io, CameraRequest request) : io_(io), request_(std::move(request)) {}

V4l2Camera::~V4l2Camera() { stop(); }

bool V4l2Camera::fail(int errno_value, const char* what) {
    gone_ = is_gone(errno_value);
    std::snprintf(error_, sizeof error_, "%s: %s: %s", request_.path.c_str(), what, std::strerror(errno_value));
    return false;
}

bool V4l2Camera::negotiate_format() {
    const PixelFormat order[] = {PixelFormat::Grey, PixelFormat::Yuyv, PixelFormat::Mjpeg};
    for (const PixelFormat candidate : order) {
        if (request_.format != PixelFormat::Auto && request_.format != candidate) continue;
        v4l2_format f{};
        f.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
        f.fmt.pix.width = static_cast<std::uint32_t>(request_.width);
        f.fmt.pix.height = static_cast<std::uint32_t>(request_.height);
        f.fmt.pix.pixelformat = fourcc_of(candidate);
        f.fmt.pix.field = V4L2_FIELD_NONE;
        if (io_.ioctl(fd_, VIDIOC_S_FMT, &f) != 0) {
            if (errno == EINVAL) continue;  // some drivers refuse rather than adjust
            return fail(errno, "VIDIOC_S_FMT");
        }
        // Drivers adjust what they cannot do (the specification's S_FMT): take only an exact answer.
        if (f.fmt.pix.pixelformat != fourcc_of(candidate) ||
            f.fmt.pix.width != static_cast<std::uint32_t>(request_.width) ||
            f.fmt.pix.height != static_cast<std::uint32_t>(request_.height))
            continue;
        const int bytes_per_pixel = candidate == PixelFormat::Yuyv ? 2 : 1;
        if (candidate != PixelFormat::Mjpeg &&
            f.fmt.pix.bytesperline < static_cast<std::uint32_t>(request_.width * bytes_per_pixel)) {
            std::snprintf(error_, sizeof error_, "%s: the driver gives %u bytes per line for %d pixels of %s",
                          request_.path.c_str(), f.fmt.pix.bytesperline, request_.width, format_name(candidate));
            return false;
        }
        negotiated_.fourcc = f.fmt.pix.pixelformat;
        negotiated_.width = static_cast<int>(f.fmt.pix.width);
        negotiated_.height = static_cast<int>(f.fmt.pix.height);
        negotiated_.bytes_per_line = static_cast<int>(f.fmt.pix.bytesperline);
        negotiated_.size_image = f.fmt.pix.sizeimage;
        return true;
    }
    format_mismatch_ = true;
    std::snprintf(error_, sizeof error_, "%s: the camera does not offer %dx%d in %s", request_.path.c_str(),
                  request_.width, request_.height, format_name(request_.format));
    return false;
}

void V4l2Camera::set_frame_rate() {
    v4l2_streamparm p{};
    p.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    if (io_.ioctl(fd_, VIDIOC_G_PARM, &p) != 0) {
        negotiated_.frame_rate_hz = 0;
        if (first_start_)
            notes_ += format_text("%s: no VIDIOC_G_PARM (%s): runs at the camera's own rate; ", request_.path.c_str(),
                                  std::strerror(errno));
        return;
    }
    if ((p.parm.capture.capability & V4L2_CAP_TIMEPERFRAME) != 0) {
        p.parm.capture.timeperframe.numerator = 1000;
        p.parm.capture.timeperframe.denominator =
            static_cast<std::uint32_t>(std::lround(request_.frame_rate_hz * 1000));
        if (io_.ioctl(fd_, VIDIOC_S_PARM, &p) != 0 && first_start_)
            notes_ += format_text("%s: VIDIOC_S_PARM: %s; ", request_.path.c_str(), std::strerror(errno));
    } else if (first_start_) {
        notes_ += format_text("%s: no frame-rate control; ", request_.path.c_str());
    }
    const auto& tpf = p.parm.capture.timeperframe;
    negotiated_.frame_rate_hz = tpf.numerator != 0 ? static_cast<double>(tpf.denominator) / tpf.numerator : 0;
    if (first_start_ && negotiated_.frame_rate_hz > 0 &&
        std::fabs(negotiated_.frame_rate_hz - request_.frame_rate_hz) > 0.01)
        notes_ += format_text("%s: %.2f Hz asked, the camera runs at %.2f Hz; ", request_.path.c_str(),
                              request_.frame_rate_hz, negotiated_.frame_rate_hz);
}

// A control the camera lacks (EINVAL) is a note when the config leaves it automatic, an error when
// it asks for a fixed value: a robot tuned for fixed exposure must not silently run on auto.
bool V4l2Camera::set_control(std::uint32_t id, std::int32_t value, const char* name) {
    v4l2_control c{};
    c.id = id;
    c.value = value;
    if (io_.ioctl(fd_, VIDIOC_S_CTRL, &c) == 0) return true;
    const int e = errno;
    if (e == ERANGE) {
        v4l2_queryctrl q{};
        q.id = id;
        if (io_.ioctl(fd_, VIDIOC_QUERYCTRL, &q) == 0) {
            std::snprintf(error_, sizeof error_, "%s: %s = %d is out of the camera's range %d..%d",
                          request_.path.c_str(), name, value, q.minimum, q.maximum);
            return false;
        }
    }
    return fail(e, name);
}

bool V4l2Camera::set_controls() {
    const auto note_missing = [&](const char* what) {
        if (first_start_) notes_ += format_text("%s: %s; ", request_.path.c_str(), what);
    };
    if (request_.exposure_mode == ControlMode::Fixed) {
        if (!set_control(V4L2_CID_EXPOSURE_AUTO, V4L2_EXPOSURE_MANUAL, "exposure auto (V4L2_CID_EXPOSURE_AUTO)") ||
            !set_control(V4L2_CID_EXPOSURE_ABSOLUTE, request_.exposure_100us, "exposure (V4L2_CID_EXPOSURE_ABSOLUTE)"))
            return false;
    } else if (request_.exposure_mode == ControlMode::Auto) {
        // UVC cameras often offer only aperture priority as their automatic mode.
        if (!set_control(V4L2_CID_EXPOSURE_AUTO, V4L2_EXPOSURE_AUTO, "exposure auto") &&
            !set_control(V4L2_CID_EXPOSURE_AUTO, V4L2_EXPOSURE_APERTURE_PRIORITY, "exposure auto")) {
            if (gone_) return false;
            note_missing("no automatic exposure control");
        }
    }
    if (request_.gain_mode == ControlMode::Fixed) {
        if (!set_control(V4L2_CID_AUTOGAIN, 0, "auto gain (V4L2_CID_AUTOGAIN)") && gone_) return false;
        if (!set_control(V4L2_CID_GAIN, request_.gain_value, "gain (V4L2_CID_GAIN)")) return false;
    } else if (request_.gain_mode == ControlMode::Auto) {
        if (!set_control(V4L2_CID_AUTOGAIN, 1, "auto gain")) {
            if (gone_) return false;
            note_missing("no automatic gain control");
        }
    }
    error_[0] = '\0';
    return true;
}

bool V4l2Camera::start() {
    stop();
    gone_ = false;
    format_mismatch_ = false;
    error_[0] = '\0';
    fd_ = io_.open(request_.path.c_str(), O_RDWR | O_NONBLOCK);
    if (fd_ < 0) return fail(errno, "open");

    v4l2_capability cap{};
    if (io_.ioctl(fd_, VIDIOC_QUERYCAP, &cap) != 0) {
        fail(errno, "VIDIOC_QUERYCAP (not a V4L2 device?)");
        stop();
        return false;
    }
    const std::uint32_t caps = (cap.capabilities & V4L2_CAP_DEVICE_CAPS) != 0 ? cap.device_caps : cap.capabilities;
    if ((caps & V4L2_CAP_VIDEO_CAPTURE) == 0 || (caps & V4L2_CAP_STREAMING) == 0) {
        std::snprintf(error_, sizeof error_,
                      "%s (%s, %s): not a video capture node with streaming I/O (device caps 0x%08x)",
                      request_.path.c_str(), reinterpret_cast<const char*>(cap.driver),
                      reinterpret_cast<const char*>(cap.card), caps);
        stop();
        return false;
    }
    const bool ok = negotiate_format() && (set_frame_rate(), true) && set_controls();
    if (!ok) {
        stop();
        return false;
    }

    v4l2_requestbuffers rb{};
    rb.count = static_cast<std::uint32_t>(request_.buffers);
    rb.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    rb.memory = V4L2_MEMORY_MMAP;
    if (io_.ioctl(fd_, VIDIOC_REQBUFS, &rb) != 0) {
        fail(errno, errno == EINVAL ? "VIDIOC_REQBUFS (no memory-mapped streaming)" : "VIDIOC_REQBUFS");
        stop();
        return false;
    }
    requested_ = true;
    if (rb.count < 2 || rb.count > static_cast<std::uint32_t>(kMaxBuffers)) {
        std::snprintf(error_, sizeof error_, "%s: the driver gave %u buffers (%d asked; 2..%d usable)",
                      request_.path.c_str(), rb.count, request_.buffers, kMaxBuffers);
        stop();
        return false;
    }
    negotiated_.buffers = static_cast<int>(rb.count);
    for (std::uint32_t i = 0; i < rb.count; ++i) {
        v4l2_buffer b{};
        b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
        b.memory = V4L2_MEMORY_MMAP;
        b.index = i;
        if (io_.ioctl(fd_, VIDIOC_QUERYBUF, &b) != 0) {
            fail(errno, "VIDIOC_QUERYBUF");
            stop();
            return false;
        }
        void* address = io_.mmap(b.length, PROT_READ | PROT_WRITE, MAP_SHARED, fd_, static_cast<off_t>(b.m.offset));
        if (address == MAP_FAILED) {
            fail(errno, "mmap of a buffer");
            stop();
            return false;
        }
        mappings_[mapped_++] = {address, b.length};
        if (io_.ioctl(fd_, VIDIOC_QBUF, &b) != 0) {
            fail(errno, "VIDIOC_QBUF");
            stop();
            return false;
        }
    }
    int type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    if (io_.ioctl(fd_, VIDIOC_STREAMON, &type) != 0) {
        fail(errno, "VIDIOC_STREAMON");
        stop();
        return false;
    }
    first_start_ = false;
    return true;
}

void V4l2Camera::start_or_throw() {
    if (start()) return;
    std::string message = error_;
    if (format_mismatch_) {
        NodeInfo info;
        std::string ignored;
        if (describe_node(io_, request_.path, info, ignored))
            message += "; it offers: " + formats_text(info) + " (set v4l2.width, v4l2.height, v4l2.pixel_format)";
    }
    throw DeviceError(message);
}

void V4l2Camera::stop() {
    if (fd_ < 0) return;
    // A dead node refuses all of these with ENODEV; its mappings are still ours to unmap.
    int type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    io_.ioctl(fd_, VIDIOC_STREAMOFF, &type);
    for (int i = 0; i < mapped_; ++i) io_.munmap(mappings_[i].address, mappings_[i].length);
    mapped_ = 0;
    if (requested_) {
        v4l2_requestbuffers rb{};
        rb.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
        rb.memory = V4L2_MEMORY_MMAP;
        io_.ioctl(fd_, VIDIOC_REQBUFS, &rb);
        requested_ = false;
    }
    io_.close(fd_);
    fd_ = -1;
}

Dequeue V4l2Camera::dequeue(DequeuedBuffer& out) {
    v4l2_buffer b{};
    b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    b.memory = V4L2_MEMORY_MMAP;
    if (io_.ioctl(fd_, VIDIOC_DQBUF, &b) != 0) {
        const int e = errno;
        if (e == EAGAIN) return Dequeue::Empty;
        fail(e, "VIDIOC_DQBUF");
        return gone_ ? Dequeue::Gone : Dequeue::Failed;
    }
    if (b.index >= static_cast<std::uint32_t>(mapped_)) {
        std::snprintf(error_, sizeof error_, "%s: VIDIOC_DQBUF gave buffer %u of %d", request_.path.c_str(), b.index,
                      mapped_);
        return Dequeue::Failed;
    }
    out.index = static_cast<int>(b.index);
    out.data = static_cast<const std::uint8_t*>(mappings_[b.index].address);
    out.bytes_used = b.bytesused;
    out.sequence = b.sequence;
    out.t_ns = static_cast<std::int64_t>(b.timestamp.tv_sec) * 1'000'000'000 +
               static_cast<std::int64_t>(b.timestamp.tv_usec) * 1000;
    out.error = (b.flags & V4L2_BUF_FLAG_ERROR) != 0;
    return Dequeue::Buffer;
}

bool V4l2Camera::requeue(int index) {
    v4l2_buffer b{};
    b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    b.memory = V4L2_MEMORY_MMAP;
    b.index = static_cast<std::uint32_t>(index);
    if (io_.ioctl(fd_, VIDIOC_QBUF, &b) != 0) return fail(errno, "VIDIOC_QBUF");
    return true;
}

bool describe_node(DeviceIo& io, const std::string& path, NodeInfo& info, std::string& error) {
    info = NodeInfo{};
    info.path = path;
    const int fd = io.open(path.c_str(), O_RDWR | O_NONBLOCK);
    if (fd < 0) {
        error = path + ": open: " + std::strerror(errno);
        return false;
    }
    v4l2_capability cap{};
    if (io.ioctl(fd, VIDIOC_QUERYCAP, &cap) != 0) {
        error = path + ": VIDIOC_QUERYCAP: " + std::strerror(errno) + " (not a V4L2 device?)";
        io.close(fd);
        return false;
    }
    info.driver = reinterpret_cast<const char*>(cap.driver);
    info.card = reinterpret_cast<const char*>(cap.card);
    info.bus_info = reinterpret_cast<const char*>(cap.bus_info);
    info.device_caps = (cap.capabilities & V4L2_CAP_DEVICE_CAPS) != 0 ? cap.device_caps : cap.capabilities;
    info.capture = (info.device_caps & V4L2_CAP_VIDEO_CAPTURE) != 0 && (info.device_caps & V4L2_CAP_STREAMING) != 0;
    for (std::uint32_t fi = 0; info.capture && fi < 64; ++fi) {
        v4l2_fmtdesc d{};
        d.index = fi;
        d.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
        if (io.ioctl(fd, VIDIOC_ENUM_FMT, &d) != 0) break;
        NodeFormat nf;
        nf.fourcc = d.pixelformat;
        nf.description = reinterpret_cast<const char*>(d.description);
        for (std::uint32_t si = 0; si < 256; ++si) {
            v4l2_frmsizeenum s{};
            s.index = si;
            s.pixel_format = d.pixelformat;
            if (io.ioctl(fd, VIDIOC_ENUM_FRAMESIZES, &s) != 0) break;
            NodeFormat::Size size;
            if (s.type == V4L2_FRMSIZE_TYPE_DISCRETE) {
                size.width = static_cast<int>(s.discrete.width);
                size.height = static_cast<int>(s.discrete.height);
            } else {  // stepwise or continuous: its largest size stands for the range
                size.width = static_cast<int>(s.stepwise.max_width);
                size.height = static_cast<int>(s.stepwise.max_height);
            }
            for (std::uint32_t ii = 0; ii < 64; ++ii) {
                v4l2_frmivalenum iv{};
                iv.index = ii;
                iv.pixel_format = d.pixelformat;
                iv.width = static_cast<std::uint32_t>(size.width);
                iv.height = static_cast<std::uint32_t>(size.height);
                if (io.ioctl(fd, VIDIOC_ENUM_FRAMEINTERVALS, &iv) != 0) break;
                const v4l2_fract& t = iv.type == V4L2_FRMIVAL_TYPE_DISCRETE ? iv.discrete : iv.stepwise.min;
                if (t.numerator != 0) size.rates_hz.push_back(static_cast<double>(t.denominator) / t.numerator);
                if (iv.type != V4L2_FRMIVAL_TYPE_DISCRETE) break;
            }
            nf.sizes.push_back(std::move(size));
            if (s.type != V4L2_FRMSIZE_TYPE_DISCRETE) break;
        }
        info.formats.push_back(std::move(nf));
    }
    for (const std::uint32_t id :
         {V4L2_CID_EXPOSURE_AUTO, V4L2_CID_EXPOSURE_ABSOLUTE, V4L2_CID_AUTOGAIN, V4L2_CID_GAIN}) {
        v4l2_queryctrl q{};
        q.id = id;
        if (!info.capture || io.ioctl(fd, VIDIOC_QUERYCTRL, &q) != 0 || (q.flags & V4L2_CTRL_FLAG_DISABLED) != 0)
            continue;
        info.controls.push_back({reinterpret_cast<const char*>(q.name), id, q.minimum, q.maximum, q.default_value});
    }
    io.close(fd);
    return true;
}

std::string formats_text(const NodeInfo& info) {
    std::string text;
    for (const auto& f : info.formats) {
        if (!text.empty()) text += "; ";
        text += fourcc_text(f.fourcc).text;
        for (std::size_t i = 0; i < f.sizes.size(); ++i) {
            const auto& s = f.sizes[i];
            text += format_text("%s %dx%d", i == 0 ? "" : ",", s.width, s.height);
            if (!s.rates_hz.empty()) {
                text += " (";
                for (std::size_t r = 0; r < s.rates_hz.size(); ++r)
                    text += format_text("%s%g", r == 0 ? "" : " ", s.rates_hz[r]);
                text += " Hz)";
            }
        }
    }
    return text.empty() ? "no capture formats" : text;
}

}  // namespace roomsense::hal::v4l2
