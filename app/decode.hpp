// roomsense decode: the host side of the descriptor link. Reads a link stream (a file, or stdin),
// prints one JSON line per message in stream order and one per damaged frame (with why), and can
// write each payload out for any protobuf tool (--payloads DIR).
#pragma once

#include <string>

namespace roomsense::app {

// Returns the exit status: 0 when the stream was read (damaged frames are reported, not fatal), 2
// when the input or the payload directory cannot be opened.
int run_decode(const std::string& input, const std::string& payload_dir);

}  // namespace roomsense::app
