#pragma once
// printf-style formatting into a std::string of whatever length the text needs. For start-up
// reports and error messages only (it allocates): file paths have no useful upper bound, and a
// fixed buffer silently cut a report line short when a capture lived under a long path.
#include <cstdarg>
#include <cstdio>
#include <string>

namespace roomsense::hal {

__attribute__((format(printf, 1, 2))) inline std::string format_text(const char* format, ...) {
    va_list args;
    va_start(args, format);
    va_list measure;
    va_copy(measure, args);
    const int length = std::vsnprintf(nullptr, 0, format, measure);
    va_end(measure);
    std::string text;
    if (length > 0) {
        text.resize(static_cast<std::size_t>(length));
        std::vsnprintf(text.data(), text.size() + 1, format, args);
    }
    va_end(args);
    return text;
}

}  // namespace roomsense::hal
