#include "app/signals.hpp"

#include <csignal>

namespace roomsense::app {
namespace {
volatile std::sig_atomic_t g_stop = 0;
volatile std::sig_atomic_t g_report = 0;
extern "C" void on_stop_signal(int signal_number) { g_stop = signal_number; }
extern "C" void on_report_signal(int) { g_report = 1; }
}  // namespace

void install_stop_handlers() {
    struct sigaction action {};
    action.sa_handler = on_stop_signal;
    sigemptyset(&action.sa_mask);
    action.sa_flags = 0;  // no SA_RESTART: a blocking read returns EINTR and the loop sees the flag
    sigaction(SIGINT, &action, nullptr);
    sigaction(SIGTERM, &action, nullptr);
    struct sigaction report {};
    report.sa_handler = on_report_signal;
    sigemptyset(&report.sa_mask);
    report.sa_flags = SA_RESTART;  // the counters are printed between frames; a wait for a frame goes on
    sigaction(SIGUSR1, &report, nullptr);
    // A link reader that goes away (a FIFO, a pty) must cost an EPIPE from write(), not the process.
    std::signal(SIGPIPE, SIG_IGN);
}

bool stop_requested() { return g_stop != 0; }
bool take_report_request() {
    if (g_report == 0) return false;
    g_report = 0;
    return true;
}
void request_stop() { g_stop = SIGTERM; }
int stop_signal() { return static_cast<int>(g_stop); }

}  // namespace roomsense::app
