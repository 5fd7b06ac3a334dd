#include "hal/io/byte_link.hpp"

#include "hal/clock.hpp"

#include <fcntl.h>
#include <poll.h>
#include <sys/stat.h>
#include <termios.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <csignal>
#include <cstring>
#include <memory>
#include <stdexcept>

namespace roomsense::hal {
namespace {

speed_t baud_constant(int baud) {
    switch (baud) {
        case 9600: return B9600;
        case 19200: return B19200;
        case 38400: return B38400;
        case 57600: return B57600;
        case 115200: return B115200;
        case 230400: return B230400;
        case 460800: return B460800;
        case 921600: return B921600;
        case 1000000: return B1000000;
        case 2000000: return B2000000;
        case 3000000: return B3000000;
        default: return 0;
    }
}

// A device node by convention: created by the kernel or udev, never by us.
bool names_a_device(const std::string& path) {
    const auto slash = path.find_last_of('/');
    const std::string base = slash == std::string::npos ? path : path.substr(slash + 1);
    return path.rfind("/dev/", 0) == 0 || base.rfind("tty", 0) == 0 || base.rfind("rfcomm", 0) == 0;
}

}  // namespace

ByteLink::ByteLink(const ByteLinkOptions& options) : options_(options), device_path_(names_a_device(options.path)) {
    if (options.path.empty()) throw std::runtime_error("link: no path given");
    if (baud_constant(options.baud) == 0)
        throw std::runtime_error("link.baud: " + std::to_string(options.baud) +
                                 " is not a supported rate (9600 .. 3000000, the standard steps)");
    if (options.queue_bytes < 2048) throw std::runtime_error("link.queue_bytes must be at least 2048");
    struct stat st {};
    const bool exists = ::stat(options.path.c_str(), &st) == 0;
    if (exists && S_ISDIR(st.st_mode))
        throw std::runtime_error("link " + options.path + ": is a directory (expected a tty, a pty, a FIFO or a file)");
    if (exists && device_path_ && S_ISREG(st.st_mode))
        throw std::runtime_error("link " + options.path +
                                 ": is a regular file where a device is expected (left by an "
                                 "earlier run?): remove it, the serial device appears there when plugged in");
    // A reader that leaves must cost an EPIPE from write(), not the process: wherever a link is made.
    std::signal(SIGPIPE, SIG_IGN);
    queue_ = std::make_unique<std::uint8_t[]>(options.queue_bytes);
    ends_ = std::make_unique<std::uint64_t[]>(kMaxQueuedFrames);
    try_open(monotonic_ns());
    // No reader on a FIFO yet, or an unplugged serial adapter: retried, not fatal.
    const bool retried = open_errno_ == ENXIO || (device_path_ && (open_errno_ == ENOENT || open_errno_ == ENODEV));
    if (fd_ < 0 && !retried)
        throw std::runtime_error("link " + options.path + ": cannot open: " + std::strerror(open_errno_) +
                                 (open_errno_ == EACCES && device_path_ ? " (is the user in the dialout group?)" : ""));
}

ByteLink::~ByteLink() {
    if (fd_ >= 0) ::close(fd_);
}

std::string ByteLink::describe() const {
    switch (kind_) {
        case Kind::device_absent: return options_.path + " (device absent: retried until it appears)";
        case Kind::fifo: return options_.path + (fd_ >= 0 ? " (FIFO)" : " (FIFO, no reader yet)");
        case Kind::character:
            return options_.path +
                   (serial_ ? " (serial, " + std::to_string(options_.baud) + " 8N1 raw)" : " (character device)");
        case Kind::file: return options_.path + (fd_ >= 0 ? " (file)" : " (not open)");
    }
    return options_.path;
}

void ByteLink::schedule_retry(std::int64_t now_ns) {
    backoff_ms_ = backoff_ms_ == 0 ? options_.reopen_backoff_ms : std::min(5000, 2 * backoff_ms_);
    retry_at_ns_ = now_ns + static_cast<std::int64_t>(backoff_ms_) * 1000000;
}

void ByteLink::try_open(std::int64_t now_ns) {
    struct stat st {};
    const bool exists = ::stat(options_.path.c_str(), &st) == 0;
    const bool fifo = exists && S_ISFIFO(st.st_mode);
    const bool character = exists && S_ISCHR(st.st_mode);
    if (!exists && device_path_) {  // unplugged: never created, tried again later
        kind_ = Kind::device_absent;
        open_errno_ = ENOENT;
        ++stats_.failed_opens;
        schedule_retry(now_ns);
        return;
    }
    if (exists && device_path_ && !fifo && !character) {  // a file appeared where the device belongs
        kind_ = Kind::device_absent;
        open_errno_ = ENODEV;
        ++stats_.failed_opens;
        schedule_retry(now_ns);
        return;
    }
    kind_ = fifo ? Kind::fifo : character ? Kind::character : Kind::file;
    int flags = O_WRONLY | O_NONBLOCK | O_NOCTTY | O_CLOEXEC;
    // A regular file starts empty; reopened after an error it is appended to, not cut.
    if (!fifo && !character) flags |= O_CREAT | (opened_once_ ? O_APPEND : O_TRUNC);
    if (character) flags = O_RDWR | O_NONBLOCK | O_NOCTTY | O_CLOEXEC;
    fd_ = ::open(options_.path.c_str(), flags, 0644);
    open_errno_ = fd_ < 0 ? errno : 0;
    if (fd_ < 0) {  // e.g. ENXIO: a FIFO nobody reads yet
        ++stats_.failed_opens;
        schedule_retry(now_ns);
        return;
    }
    if (closed_once_ || stats_.failed_opens > 0) ++stats_.reopens;
    opened_once_ = true;
    serial_ = character && ::isatty(fd_);
    if (serial_) {
        termios t{};
        if (::tcgetattr(fd_, &t) == 0) {
            ::cfmakeraw(&t);  // raw: no echo, no line editing, no translation
            t.c_cflag &= ~static_cast<tcflag_t>(CSTOPB | PARENB | CSIZE);
            t.c_cflag |= CS8 | CLOCAL | CREAD;  // 8N1
            ::cfsetispeed(&t, baud_constant(options_.baud));
            ::cfsetospeed(&t, baud_constant(options_.baud));
            ::tcsetattr(fd_, TCSANOW, &t);
        }
    }
    backoff_ms_ = 0;
}

void ByteLink::close_port(std::int64_t now_ns) {
    if (fd_ >= 0) ::close(fd_);
    fd_ = -1;
    closed_once_ = true;
    // The reader is gone: what was queued for it is lost, each frame not yet written whole dropped.
    stats_.frames_dropped += ends_count_;
    ends_count_ = 0;
    left_bytes_total_ = queued_bytes_total_;
    size_ = 0;
    schedule_retry(now_ns);
}

void ByteLink::flush(std::int64_t now_ns) {
    while (fd_ >= 0 && size_ > 0) {
        const std::size_t chunk = std::min(size_, options_.queue_bytes - head_);
        const ssize_t n = ::write(fd_, queue_.get() + head_, chunk);
        if (n > 0) {
            head_ = (head_ + static_cast<std::size_t>(n)) % options_.queue_bytes;
            size_ -= static_cast<std::size_t>(n);
            stats_.bytes_written += static_cast<std::uint64_t>(n);
            left_bytes_total_ += static_cast<std::uint64_t>(n);
            while (ends_count_ > 0 && ends_[ends_head_] <= left_bytes_total_) {  // written whole
                ends_head_ = (ends_head_ + 1) % kMaxQueuedFrames;
                --ends_count_;
                ++stats_.frames_sent;
            }
            continue;
        }
        if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR)) return;  // the reader is slow
        ++stats_.write_errors;  // EIO, EPIPE, ENOSPC, hang-up: reopen later
        close_port(now_ns);
        return;
    }
}

bool ByteLink::send(const std::uint8_t* frame, std::size_t n, std::int64_t now_ns) {
    poll(now_ns);
    if (fd_ < 0 || n > options_.queue_bytes - size_ || ends_count_ == kMaxQueuedFrames) {
        ++stats_.frames_dropped;
        return false;
    }
    std::size_t tail = (head_ + size_) % options_.queue_bytes;
    for (std::size_t i = 0; i < n; ++i) {
        queue_[tail] = frame[i];
        tail = tail + 1 == options_.queue_bytes ? 0 : tail + 1;
    }
    size_ += n;
    queued_bytes_total_ += n;
    ends_[(ends_head_ + ends_count_) % kMaxQueuedFrames] = queued_bytes_total_;
    ++ends_count_;
    flush(now_ns);
    return true;
}

void ByteLink::poll(std::int64_t now_ns) {
    if (fd_ < 0 && now_ns >= retry_at_ns_) try_open(now_ns);
    flush(now_ns);
}

void ByteLink::drain(int timeout_ms) {
    const std::int64_t end = monotonic_ns() + static_cast<std::int64_t>(timeout_ms) * 1000000;
    while (fd_ >= 0 && size_ > 0 && monotonic_ns() < end) {
        pollfd p{fd_, POLLOUT, 0};
        if (::poll(&p, 1, 10) < 0 && errno != EINTR) break;
        flush(monotonic_ns());
    }
}

}  // namespace roomsense::hal
