// SIGINT / SIGTERM ask the frame loop to stop after the frame in hand; SIGUSR1 asks it to print its
// counters and go on. The loop polls the flags.
#pragma once

namespace roomsense::app {

void install_stop_handlers();
bool stop_requested();
void request_stop();
int stop_signal();  // the signal that asked to stop (SIGINT, SIGTERM), 0 = none
bool take_report_request();  // a SIGUSR1 came since the last call

}  // namespace roomsense::app
