// Shared by the libFuzzer targets of the file readers, which take paths: a scratch directory per
// process under the temporary directory (reused for every input, removed at exit), writing an input's
// bytes there, and splitting one input into the several files a two-file reader takes.
#pragma once

#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>
#include <vector>

namespace roomsense::fuzz {

// Between the files of one input ("left.yaml", separator, "right.yaml"); the seeds are made with it.
inline constexpr std::string_view kFileSeparator = "\n#--next-file--\n";

namespace detail {
inline std::filesystem::path& scratch_path() {
    static std::filesystem::path path;
    return path;
}
inline void remove_scratch() {
    std::error_code ec;
    if (!scratch_path().empty()) std::filesystem::remove_all(scratch_path(), ec);
}
}  // namespace detail

// The process's own directory: the same one for every input.
inline const std::filesystem::path& scratch_dir() {
    std::filesystem::path& path = detail::scratch_path();
    if (path.empty()) {
        path = std::filesystem::temp_directory_path() / ("roomsense-fuzz-" + std::to_string(::getpid()));
        std::filesystem::remove_all(path);
        std::filesystem::create_directories(path);
        std::atexit(detail::remove_scratch);
    }
    return path;
}

// Empties a directory inside the scratch directory (creating it), for a reader that scans one.
inline std::filesystem::path fresh_dir(const std::string& name) {
    const std::filesystem::path dir = scratch_dir() / name;
    std::filesystem::remove_all(dir);
    std::filesystem::create_directories(dir);
    return dir;
}

inline void write_file(const std::filesystem::path& path, std::string_view bytes) {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    if (!out) std::abort();  // the scratch directory itself is broken: not a finding in the reader
}

// The input as `count` files: split at the first count-1 separators; missing files are empty.
inline std::vector<std::string> split_files(const std::uint8_t* data, std::size_t size, std::size_t count) {
    std::string_view rest(reinterpret_cast<const char*>(data), size);
    std::vector<std::string> files;
    while (files.size() + 1 < count) {
        const std::size_t at = rest.find(kFileSeparator);
        if (at == std::string_view::npos) break;
        files.emplace_back(rest.substr(0, at));
        rest.remove_prefix(at + kFileSeparator.size());
    }
    files.emplace_back(rest);
    files.resize(count);
    return files;
}

}  // namespace roomsense::fuzz
