#include "hal/source/v4l2/v4l2_source.hpp"

#include "hal/format.hpp"

#include <linux/videodev2.h>

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>

namespace roomsense::hal::v4l2 {
namespace {

CameraRequest right_request(const V4l2Options& o) {
    CameraRequest r = o.left;
    r.path = o.right.path;
    return r;
}

int ms_ceil(std::int64_t ns) { return static_cast<int>(std::max<std::int64_t>(1, (ns + 999'999) / 1'000'000)); }

}  // namespace

V4l2Source::V4l2Source(DeviceIo& io, const V4l2Options& options, StereoCalibration calibration)
    : io_(io),
      side_by_side_(options.side_by_side),
      colour_left_(options.colour_left),
      max_skew_ns_(options.max_skew_ns),
      stall_periods_(std::max(1, options.stall_periods)),
      backoff_start_ns_(std::max<std::int64_t>(1'000'000, options.reopen_backoff_ns)),
      backoff_max_ns_(std::max(options.reopen_backoff_ns, options.reopen_backoff_max_ns)),
      left_camera_(io, options.left),
      right_camera_(io, right_request(options)),
      calibration_(std::move(calibration)) {
    if (side_by_side_ && options.left.width % 4 != 0)
        throw DeviceError(
            format_text("%s: a side-by-side frame %d pixels wide does not split into two views of an "
                        "even width (YUYV needs pairs of pixels)",
                        options.left.path.c_str(), options.left.width));
    left_camera_.start_or_throw();
    if (!side_by_side_) right_camera_.start_or_throw();
    const Negotiated& n = left_camera_.negotiated();
    image_width_ = side_by_side_ ? n.width / 2 : n.width;
    image_height_ = n.height;
    const double rate_hz = n.frame_rate_hz > 0 ? n.frame_rate_hz : options.left.frame_rate_hz;
    period_ns_ = static_cast<std::int64_t>(1e9 / rate_hz);

    const bool colour = colour_left_ && n.fourcc != V4L2_PIX_FMT_GREY;
    left_.create(image_height_, image_width_, colour ? CV_8UC3 : CV_8UC1);
    right_.create(image_height_, image_width_, CV_8UC1);
    if (side_by_side_ && n.fourcc == V4L2_PIX_FMT_MJPEG) decoded_[0].create(n.height, n.width, left_.type());

    const std::string nodes =
        side_by_side_ ? options.left.path + " (side by side)" : options.left.path + " + " + options.right.path;
    description_ = format_text(
        "V4L2 %s, %s %dx%d per view, %s, %d buffers, left %s", nodes.c_str(), fourcc_text(n.fourcc).text, image_width_,
        image_height_, n.frame_rate_hz > 0 ? format_text("%.2f Hz", n.frame_rate_hz).c_str() : "the camera's own rate",
        n.buffers, colour ? "in colour" : "grey");
    const std::string notes = left_camera_.notes() + (side_by_side_ ? "" : right_camera_.notes());
    if (!notes.empty()) description_ += " (" + notes.substr(0, notes.size() - 2) + ")";
    check_image_size(calibration_, frame_size(), description_);

    backoff_ns_ = backoff_start_ns_;
    running_ = true;
    last_frame_ns_ = io_.now_ns();
}

std::string V4l2Source::summary() const {
    const Counters& c = counters_;
    return format_text(
        "roomsense: v4l2: %llu pairs; %llu frames dropped unpaired (skew over the limit), %llu superseded by a newer "
        "one, %llu error buffers, %llu stall reports, %llu unplugs, %llu of %llu reopen attempts worked\n",
        static_cast<unsigned long long>(c.pairs), static_cast<unsigned long long>(c.skew_drops),
        static_cast<unsigned long long>(c.stale_drops), static_cast<unsigned long long>(c.error_buffers),
        static_cast<unsigned long long>(c.stalls), static_cast<unsigned long long>(c.unplugs),
        static_cast<unsigned long long>(c.reopens), static_cast<unsigned long long>(c.reopen_attempts));
}

bool V4l2Source::drain(int i) {
    for (;;) {
        DequeuedBuffer b;
        const Dequeue r = camera(i).dequeue(b);
        if (r == Dequeue::Empty) return true;
        if (r != Dequeue::Buffer) return false;
        if (held_[i].full) {
            ++counters_.stale_drops;
            if (!camera(i).requeue(held_[i].buffer.index)) {
                held_[i].full = false;
                return false;
            }
        }
        held_[i] = {true, b};
    }
}

void V4l2Source::release(int i) {
    if (!held_[i].full) return;
    held_[i].full = false;
    camera(i).requeue(held_[i].buffer.index);  // a failure shows at the next dequeue
}

bool V4l2Source::to_image(int i, int x0, cv::Mat& out, char* reason, std::size_t reason_size) {
    const Negotiated& n = camera(i).negotiated();
    const DequeuedBuffer& b = held_[i].buffer;
    const char* path = camera(i).request().path.c_str();
    if (n.fourcc == V4L2_PIX_FMT_MJPEG) {
        if (!jpeg_.decode(b.data, b.bytes_used, out)) {
            std::snprintf(reason, reason_size, "%s (sequence %u): %s", path, b.sequence, jpeg_.error());
            return false;
        }
        return true;
    }
    const std::size_t needed = static_cast<std::size_t>(n.bytes_per_line) * static_cast<std::size_t>(n.height);
    if (b.bytes_used < needed) {
        std::snprintf(reason, reason_size, "%s (sequence %u): short buffer, %u of %zu bytes", path, b.sequence,
                      b.bytes_used, needed);
        return false;
    }
    const bool yuyv = n.fourcc == V4L2_PIX_FMT_YUYV;
    const cv::Mat whole(n.height, n.width, yuyv ? CV_8UC2 : CV_8UC1, const_cast<std::uint8_t*>(b.data),
                        static_cast<std::size_t>(n.bytes_per_line));
    const cv::Mat view = whole.colRange(x0, x0 + out.cols);
    if (yuyv) cv::cvtColor(view, out, out.channels() == 1 ? cv::COLOR_YUV2GRAY_YUYV : cv::COLOR_YUV2BGR_YUYV);
    else
        view.copyTo(out);
    return true;
}

bool V4l2Source::convert(StereoFrame& frame) {
    char reason[sizeof frame.reason] = {};
    for (int i = 0; i < camera_count(); ++i) {
        if (held_[i].buffer.error) {
            ++counters_.error_buffers;
            frame.invalidate(
                "%s (sequence %u): the driver flagged the buffer (V4L2_BUF_FLAG_ERROR): the image may be "
                "corrupt",
                camera(i).request().path.c_str(), held_[i].buffer.sequence);
            return false;
        }
    }
    bool ok = true;
    if (!side_by_side_) {
        ok = to_image(0, 0, left_, reason, sizeof reason) && to_image(1, 0, right_, reason, sizeof reason);
    } else if (left_camera_.negotiated().fourcc == V4L2_PIX_FMT_MJPEG) {
        ok = to_image(0, 0, decoded_[0], reason, sizeof reason);
        if (ok) {
            decoded_[0].colRange(0, image_width_).copyTo(left_);
            const cv::Mat right_view = decoded_[0].colRange(image_width_, 2 * image_width_);
            if (right_view.channels() == 1) right_view.copyTo(right_);
            else
                cv::cvtColor(right_view, right_, cv::COLOR_BGR2GRAY);
        }
    } else {
        ok = to_image(0, 0, left_, reason, sizeof reason) && to_image(0, image_width_, right_, reason, sizeof reason);
    }
    if (!ok) {
        ++counters_.error_buffers;
        frame.invalidate("%s", reason);
        return false;
    }
    frame.valid = true;
    return true;
}

void V4l2Source::stamp_invalid(StereoFrame& frame) {
    frame.t_ns = io_.now_ns();
    frame.skew_ns = 0;
    frame.sequence = last_sequence_;  // no new frame of the camera's: no gap, no step
    frame.left = left_;
    frame.right = right_;
}

NextResult V4l2Source::lost(StereoFrame& frame, const char* what) {
    const bool gone = left_camera_.gone() || right_camera_.gone();
    std::snprintf(gone_reason_, sizeof gone_reason_, "%s", what);
    held_[0].full = held_[1].full = false;
    left_camera_.stop();
    right_camera_.stop();
    running_ = false;
    if (gone) ++counters_.unplugs;
    backoff_ns_ = backoff_start_ns_;
    reopen_at_ns_ = io_.now_ns() + backoff_ns_;
    frame.invalidate("%s%s; reopening in %lld ms", gone_reason_, gone ? " (unplugged)" : "",
                     static_cast<long long>(backoff_ns_ / 1'000'000));
    stamp_invalid(frame);
    return NextResult::Frame;
}

// While the camera is away the loop still gets a frame each period, invalid, with the reason.
NextResult V4l2Source::outage(StereoFrame& frame) {
    std::int64_t now = io_.now_ns();
    if (now < reopen_at_ns_) {
        io_.poll(nullptr, 0, ms_ceil(std::min(period_ns_, reopen_at_ns_ - now)));
        now = io_.now_ns();
    }
    if (now < reopen_at_ns_) {
        frame.invalidate("%s; reopening in %lld ms", gone_reason_,
                         static_cast<long long>((reopen_at_ns_ - now + 999'999) / 1'000'000));
        stamp_invalid(frame);
        return NextResult::Frame;
    }
    ++counters_.reopen_attempts;
    const bool ok = left_camera_.start() && (side_by_side_ || right_camera_.start());
    if (ok) {
        ++counters_.reopens;
        running_ = true;
        backoff_ns_ = backoff_start_ns_;
        sequence_base_ = last_sequence_ + (delivered_any_ ? 1 : 0);
        last_frame_ns_ = io_.now_ns();
        return next(frame);
    }
    const char* why = left_camera_.running() ? right_camera_.error() : left_camera_.error();
    char attempt_error[320];
    std::snprintf(attempt_error, sizeof attempt_error, "%s", why);
    left_camera_.stop();
    right_camera_.stop();
    backoff_ns_ = std::min(2 * backoff_ns_, backoff_max_ns_);
    reopen_at_ns_ = io_.now_ns() + backoff_ns_;
    frame.invalidate("%s; reopen attempt %llu failed (%s); next in %lld ms", gone_reason_,
                     static_cast<unsigned long long>(counters_.reopen_attempts), attempt_error,
                     static_cast<long long>(backoff_ns_ / 1'000'000));
    stamp_invalid(frame);
    return NextResult::Frame;
}

NextResult V4l2Source::next(StereoFrame& frame) {
    frame.valid = false;
    frame.stalled = false;
    frame.reason[0] = '\0';
    frame.odometry = {};
    if (!running_) return outage(frame);
    const int count = camera_count();
    for (;;) {
        for (int i = 0; i < count; ++i)
            if (!drain(i)) return lost(frame, camera(i).error());
        const bool ready = held_[0].full && (count == 1 || held_[1].full);
        if (ready && count == 2) {
            const std::int64_t skew_ns = held_[1].buffer.t_ns - held_[0].buffer.t_ns;
            if (skew_ns > max_skew_ns_ || skew_ns < -max_skew_ns_) {
                // The older one has no partner: the other camera's frame for its time is lost.
                ++counters_.skew_drops;
                ++skew_drops_since_pair_;
                last_skew_ns_ = skew_ns;
                release(skew_ns > 0 ? 0 : 1);
                continue;
            }
        }
        if (ready) {
            const DequeuedBuffer& l = held_[0].buffer;
            frame.t_ns = l.t_ns;
            frame.skew_ns = count == 2 ? held_[1].buffer.t_ns - l.t_ns : 0;
            frame.sequence = sequence_base_ + l.sequence;
            last_sequence_ = frame.sequence;
            delivered_any_ = true;
            skew_drops_since_pair_ = 0;
            if (convert(frame)) ++counters_.pairs;
            frame.left = left_;
            frame.right = right_;
            for (int i = 0; i < count; ++i) release(i);
            last_frame_ns_ = io_.now_ns();
            return NextResult::Frame;
        }
        const std::int64_t now = io_.now_ns();
        const std::int64_t stall_ns = stall_periods_ * period_ns_;
        if (now - last_frame_ns_ >= stall_ns) {
            ++counters_.stalls;
            const long long waited_ms = (now - last_frame_ns_) / 1'000'000;
            if (skew_drops_since_pair_ > 0) {
                // Both cameras deliver, but never together: a trigger or clock problem, not a stall.
                frame.invalidate(
                    "no pair for %lld ms (%d frame periods): %llu frames unpaired, the last right one "
                    "%+.1f ms from its left one (v4l2.max_skew_ms %.1f)",
                    waited_ms, stall_periods_, static_cast<unsigned long long>(skew_drops_since_pair_),
                    static_cast<double>(last_skew_ns_) / 1e6, static_cast<double>(max_skew_ns_) / 1e6);
            } else {
                const char* waiting =
                    !held_[0].full ? left_camera_.request().path.c_str() : right_camera_.request().path.c_str();
                frame.invalidate("no frame from %s for %lld ms (%d frame periods): the camera stalled", waiting,
                                 waited_ms, stall_periods_);
            }
            frame.stalled = skew_drops_since_pair_ == 0;
            skew_drops_since_pair_ = 0;
            stamp_invalid(frame);
            last_frame_ns_ = now;  // the next report after as many periods again
            return NextResult::Frame;
        }
        pollfd fds[2] = {};
        for (int i = 0; i < count; ++i) fds[i] = {camera(i).fd(), POLLIN, 0};
        const int r = io_.poll(fds, static_cast<nfds_t>(count), ms_ceil(last_frame_ns_ + stall_ns - now));
        if (r < 0) {
            if (errno == EINTR) {
                frame.invalidate("interrupted by a signal while waiting for a frame");
                stamp_invalid(frame);
                return NextResult::Frame;
            }
            char what[96];
            std::snprintf(what, sizeof what, "poll: %s", std::strerror(errno));
            return lost(frame, what);
        }
        for (int i = 0; i < count; ++i) {
            if ((fds[i].revents & (POLLERR | POLLHUP | POLLNVAL)) == 0) continue;
            // DQBUF says why (ENODEV for an unplugged camera); a node that only says POLLERR is lost too.
            if (!drain(i)) return lost(frame, camera(i).error());
            if (!held_[i].full) {
                char what[160];
                std::snprintf(what, sizeof what, "%s: poll reported an error (revents 0x%x)",
                              camera(i).request().path.c_str(), static_cast<unsigned>(fds[i].revents));
                return lost(frame, what);
            }
        }
    }
}

}  // namespace roomsense::hal::v4l2
