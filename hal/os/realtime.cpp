#include "hal/os/realtime.hpp"

#include "hal/format.hpp"

#include <sched.h>
#include <sys/mman.h>

#include <cerrno>
#include <cstring>

namespace roomsense::hal {

std::string apply_realtime(const RealtimeRequest& request) {
    std::string done, warnings;
    if (request.lock_memory) {
        // MCL_ONFAULT: what is mapped but never touched (the arena beyond what the stages took) stays
        // out of memory; what is touched stays in.
        if (mlockall(MCL_CURRENT | MCL_FUTURE | MCL_ONFAULT) == 0) done += "memory locked";
        else
            warnings += format_text(
                "roomsense: realtime: warning: memory not locked (mlockall: %s; raise "
                "RLIMIT_MEMLOCK or give CAP_IPC_LOCK, or set realtime.lock_memory=false)\n",
                std::strerror(errno));
    }
    if (request.cpu >= 0) {
        cpu_set_t set;
        CPU_ZERO(&set);
        CPU_SET(request.cpu, &set);
        if (request.cpu < CPU_SETSIZE && sched_setaffinity(0, sizeof set, &set) == 0)
            done += format_text("%son CPU %d", done.empty() ? "" : ", ", request.cpu);
        else
            warnings += format_text("roomsense: realtime: warning: not pinned to CPU %d (sched_setaffinity: %s)\n",
                                    request.cpu, std::strerror(errno));
    }
    if (request.fifo_priority > 0) {
        sched_param param{};
        param.sched_priority = request.fifo_priority;
        if (sched_setscheduler(0, SCHED_FIFO, &param) == 0)
            done += format_text("%sSCHED_FIFO priority %d", done.empty() ? "" : ", ", request.fifo_priority);
        else
            warnings += format_text(
                "roomsense: realtime: warning: SCHED_FIFO priority %d not permitted (%s): "
                "running under the normal scheduler (give CAP_SYS_NICE, or set "
                "realtime.priority=0)\n",
                request.fifo_priority, std::strerror(errno));
    }
    return (done.empty() ? std::string() : "roomsense: realtime: " + done + "\n") + warnings;
}

}  // namespace roomsense::hal
