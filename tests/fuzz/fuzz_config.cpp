// libFuzzer target: a config file (written as config.yaml; after a file separator, one --set override a
// line) fed to load_config as start-up reads it, then typed() and to_yaml() on what it accepts. Any
// exception but ConfigError, a crash, a sanitizer report or a hang is a finding.
#include "app/config.hpp"
#include "tests/fuzz/fuzz_files.hpp"

#include <cstddef>
#include <cstdint>
#include <sstream>
#include <string>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    namespace fuzz = roomsense::fuzz;
    const std::vector<std::string> files = fuzz::split_files(data, size, 2);
    const std::string path = (fuzz::scratch_dir() / "config.yaml").string();
    fuzz::write_file(path, files[0]);
    std::vector<std::string> sets;
    std::istringstream lines(files[1]);
    for (std::string line; std::getline(lines, line) && sets.size() < 16;) sets.push_back(line);
    try {
        const roomsense::app::ConfigStore store = roomsense::app::load_config(path, sets);
        const roomsense::app::Config config = store.typed();
        volatile std::size_t printed = store.to_yaml().size() + config.source.size();
        (void)printed;
    } catch (const roomsense::app::ConfigError&) {
        // The documented answer to a bad file or override: one line naming it.
    }
    return 0;
}
