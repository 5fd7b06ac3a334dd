// What `roomsense --version` prints: the app's version and git revision, and the libraries' versions.
#pragma once

#include <string>

namespace roomsense::app {

std::string version_text();

}  // namespace roomsense::app
