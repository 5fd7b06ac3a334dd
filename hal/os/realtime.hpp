// Real-time set-up of the loop's process, as ArduPilot's Linux HAL does it: memory locked (no page
// fault or swap-in mid-frame), SCHED_FIFO at a set priority, pinned to one CPU. Each step that the
// system does not permit (no CAP_SYS_NICE, RLIMIT_MEMLOCK too small, a CPU that is not there) is
// one line of warning and the loop runs without it.
#pragma once

#include <string>

namespace roomsense::hal {

struct RealtimeRequest {
    bool lock_memory = true;  // mlockall(MCL_CURRENT | MCL_FUTURE | MCL_ONFAULT): touched pages stay resident
    int fifo_priority = 0;    // 1..99: SCHED_FIFO at it; 0: the scheduler as it is
    int cpu = -1;             // >= 0: only this CPU; -1: as it is
};

// Applies `request` to the calling process. Returns the start-up report's lines: what was done, and a
// `roomsense: realtime: warning: ...` line for each step that was not permitted.
std::string apply_realtime(const RealtimeRequest& request);

}  // namespace roomsense::hal
