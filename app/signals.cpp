#include "app/signals.hpp"

#include <csignal>

namespace roomsense::app {
namespace {
volatile std::sig_atomic_t g_stop = 0;
extern "C" void on_stop_signal(int signal_number) { g_stop = signal_number; }
}  // namespace

void install_stop_handlers() {
    struct sigaction action {};
    action.sa_handler = on_stop_signal;
    sigemptyset(&action.sa_mask);
    action.sa_flags = 0;  // no SA_RESTART: a blocking read returns EINTR and the loop sees the flag
    sigaction(SIGINT, &action, nullptr);
    sigaction(SIGTERM, &action, nullptr);
    // A link reader that goes away (a FIFO, a pty) must cost an EPIPE from write(), not the process.
    std::signal(SIGPIPE, SIG_IGN);
}

bool stop_requested() { return g_stop != 0; }
void request_stop() { g_stop = SIGTERM; }
int stop_signal() { return static_cast<int>(g_stop); }

}  // namespace roomsense::app
