// DeviceIo: the thin layer through which the V4L2 backend reaches the kernel: open, close, ioctl,
// mmap, munmap, poll and the clock. SystemDeviceIo makes the real system calls; the tests give an
// in-process driver instead, so every path of the backend (unplug, error-flagged buffers, gaps,
// skew, stalls) can be exercised without a camera. Each call follows the system call's contract:
// -1 (MAP_FAILED for mmap) with errno set on failure.
#pragma once

#include <poll.h>
#include <sys/types.h>

#include <cstddef>
#include <cstdint>

namespace roomsense::hal::v4l2 {

class DeviceIo {
public:
    virtual ~DeviceIo() = default;
    virtual int open(const char* path, int flags) = 0;
    virtual int close(int fd) = 0;
    virtual int ioctl(int fd, unsigned long request, void* arg) = 0;
    virtual void* mmap(std::size_t length, int prot, int flags, int fd, off_t offset) = 0;
    virtual int munmap(void* address, std::size_t length) = 0;
    // poll(2); with nfds 0 it is a sleep of timeout_ms.
    virtual int poll(pollfd* fds, nfds_t nfds, int timeout_ms) = 0;
    // CLOCK_MONOTONIC in ns: the clock V4L2 stamps buffers with (V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC).
    virtual std::int64_t now_ns() = 0;
};

// The kernel's own calls (ioctl retried on EINTR, as libv4l2's xioctl does).
class SystemDeviceIo final : public DeviceIo {
public:
    int open(const char* path, int flags) override;
    int close(int fd) override;
    int ioctl(int fd, unsigned long request, void* arg) override;
    void* mmap(std::size_t length, int prot, int flags, int fd, off_t offset) override;
    int munmap(void* address, std::size_t length) override;
    int poll(pollfd* fds, nfds_t nfds, int timeout_ms) override;
    std::int64_t now_ns() override;
};

// The process's one SystemDeviceIo.
DeviceIo& system_device_io();

}  // namespace roomsense::hal::v4l2
