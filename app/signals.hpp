// SIGINT / SIGTERM ask the frame loop to stop after the frame in hand; the loop polls the flag.
#pragma once

namespace roomsense::app {

void install_stop_handlers();
bool stop_requested();
void request_stop();
int stop_signal();  // the signal that asked to stop (SIGINT, SIGTERM), 0 = none

}  // namespace roomsense::app
