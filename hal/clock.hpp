// The one clock of the firmware: CLOCK_MONOTONIC in integer nanoseconds.
#pragma once

#include <cstdint>
#include <ctime>

namespace roomsense::hal {

inline std::int64_t monotonic_ns() {
    timespec ts{};
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

}  // namespace roomsense::hal
