// Helpers shared by the tests: where the shared data and the source tree are, scratch directories.
#pragma once

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <string>

namespace roomsense::testing {

// ../shared/data beside the project (tests may read it; the product never needs it).
inline std::filesystem::path data_dir() { return ROOMSENSE_TEST_DATA_DIR; }
inline std::filesystem::path source_dir() { return ROOMSENSE_SOURCE_DIR; }

// A fresh directory for one test, removed when the object goes.
class ScratchDir {
public:
    ScratchDir() {
        std::string templ = (std::filesystem::temp_directory_path() / "roomsense-test-XXXXXX").string();
        if (mkdtemp(templ.data()) == nullptr) throw std::runtime_error("mkdtemp failed");
        path_ = templ;
    }
    ~ScratchDir() {
        std::error_code ec;
        std::filesystem::remove_all(path_, ec);
    }
    ScratchDir(const ScratchDir&) = delete;
    ScratchDir& operator=(const ScratchDir&) = delete;
    const std::filesystem::path& path() const { return path_; }
    std::string str() const { return path_.string(); }

private:
    std::filesystem::path path_;
};

}  // namespace roomsense::testing

// Skips a test that needs ../shared/data when it is not there (a bare clone).
#define REQUIRE_SHARED_DATA()                                                                \
    do {                                                                                     \
        if (!std::filesystem::is_directory(::roomsense::testing::data_dir()))                \
            GTEST_SKIP() << "shared data not found at " << ::roomsense::testing::data_dir(); \
    } while (0)
