#include "hal/source/v4l2/device_io.hpp"

#include "hal/clock.hpp"

#include <fcntl.h>
#include <sys/ioctl.h>
#include <sys/mman.h>
#include <unistd.h>

#include <cerrno>

namespace roomsense::hal::v4l2 {

int SystemDeviceIo::open(const char* path, int flags) { return ::open(path, flags); }
int SystemDeviceIo::close(int fd) { return ::close(fd); }
int SystemDeviceIo::ioctl(int fd, unsigned long request, void* arg) {
    int r = 0;
    do {
        r = ::ioctl(fd, request, arg);
    } while (r == -1 && errno == EINTR);
    return r;
}
void* SystemDeviceIo::mmap(std::size_t length, int prot, int flags, int fd, off_t offset) {
    return ::mmap(nullptr, length, prot, flags, fd, offset);
}
int SystemDeviceIo::munmap(void* address, std::size_t length) { return ::munmap(address, length); }
int SystemDeviceIo::poll(pollfd* fds, nfds_t nfds, int timeout_ms) { return ::poll(fds, nfds, timeout_ms); }
std::int64_t SystemDeviceIo::now_ns() { return monotonic_ns(); }

DeviceIo& system_device_io() {
    static SystemDeviceIo io;
    return io;
}

}  // namespace roomsense::hal::v4l2
