#include "app/config.hpp"
#include "tests/support/test_support.hpp"

#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

using roomsense::app::ConfigError;
using roomsense::app::ConfigStore;
using roomsense::testing::ScratchDir;

namespace {

std::string read_text(const std::filesystem::path& p) {
    std::ifstream in(p);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
}

std::string write_text(const ScratchDir& dir, const std::string& name, const std::string& text) {
    const auto p = dir.path() / name;
    std::ofstream(p) << text;
    return p.string();
}

// The message of the ConfigError `f` throws (fails the test when nothing is thrown).
template <typename F>
std::string error_of(F&& f) {
    try {
        f();
    } catch (const ConfigError& e) {
        return e.what();
    }
    ADD_FAILURE() << "no ConfigError thrown";
    return "";
}

}  // namespace

TEST(Config, DefaultsAreTheSchemaDefaults) {
    const auto cfg = ConfigStore().typed();
    EXPECT_EQ(cfg.stereo.num_disparities, 64);
    EXPECT_DOUBLE_EQ(cfg.budget_ms, 100.0);
    EXPECT_EQ(cfg.source, "sim");
    EXPECT_TRUE(cfg.rectify.use_calibration_rectification);
    EXPECT_EQ(cfg.memory.arena_mb, 128);
}

TEST(Config, DefaultYamlIsThePrintedDefaults) {
    // config/default.yaml documents every key; it must be exactly what --print-config prints.
    EXPECT_EQ(read_text(roomsense::testing::source_dir() / "config" / "default.yaml"), ConfigStore().to_yaml())
        << "regenerate with: roomsense --print-config > config/default.yaml";
}

TEST(Config, DefaultYamlLoadsBackUnchanged) {
    ConfigStore store;
    store.load_file((roomsense::testing::source_dir() / "config" / "default.yaml").string());
    EXPECT_EQ(store.to_yaml(), ConfigStore().to_yaml());
}

TEST(Config, EveryKeyIsDocumented) {
    for (const auto& key : roomsense::app::config_schema()) {
        EXPECT_FALSE(key.doc.empty()) << key.path;
        EXPECT_FALSE(key.default_value.empty()) << key.path;
    }
}

TEST(Config, FileOverridesDefaults) {
    ScratchDir dir;
    const auto path = write_text(dir, "c.yaml", "budget_ms: 40\nstereo:\n  num_disparities: 128\n");
    ConfigStore store;
    store.load_file(path);
    const auto cfg = store.typed();
    EXPECT_DOUBLE_EQ(cfg.budget_ms, 40.0);
    EXPECT_EQ(cfg.stereo.num_disparities, 128);
    EXPECT_EQ(cfg.memory.arena_mb, 128);
}

TEST(Config, AKeyOrValueWithAControlCharacterIsEchoedOnOneLine) {
    // A quoted YAML key or value may hold a newline; the message shows it escaped, on one line.
    ScratchDir dir;
    for (const char* text : {"sim:\n  \"rectificati\\non_error_deg\": 1\n", "budget_ms: \"4\\n0\"\n",
                             "budget_ms: 40\n\"budget\\n_ms\": 40\n"}) {
        const auto path = write_text(dir, "c.yaml", text);
        ConfigStore store;
        try {
            store.load_file(path);
            store.typed();
            ADD_FAILURE() << "accepted: " << text;
        } catch (const ConfigError& e) {
            EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos) << e.what();
        }
    }
}

TEST(Config, UnknownKeyNamesFileLineKeyAndSuggestion) {
    ScratchDir dir;
    const auto path = write_text(dir, "c.yaml", "budget_ms: 40\nstereo:\n  num_disparity: 128\n");
    const std::string msg = error_of([&] { ConfigStore().load_file(path); });
    EXPECT_NE(msg.find(path + ":3"), std::string::npos) << msg;
    EXPECT_NE(msg.find("unknown key 'stereo.num_disparity'"), std::string::npos) << msg;
    EXPECT_NE(msg.find("did you mean 'stereo.num_disparities'"), std::string::npos) << msg;
}

TEST(Config, OutOfRangeAndMultipleOf16AreRejected) {
    ScratchDir dir;
    std::string msg =
        error_of([&] { ConfigStore().load_file(write_text(dir, "a.yaml", "stereo:\n  num_disparities: 100\n")); });
    EXPECT_NE(msg.find("'stereo.num_disparities'"), std::string::npos) << msg;
    EXPECT_NE(msg.find("'100'"), std::string::npos) << msg;
    EXPECT_NE(msg.find("multiple of 16"), std::string::npos) << msg;
    msg = error_of([&] { ConfigStore().load_file(write_text(dir, "b.yaml", "budget_ms: 0\n")); });
    EXPECT_NE(msg.find("out of range"), std::string::npos) << msg;
    EXPECT_NE(msg.find("1..10000"), std::string::npos) << msg;
    msg = error_of([&] { ConfigStore().load_file(write_text(dir, "c.yaml", "budget_ms: fast\n")); });
    EXPECT_NE(msg.find("not a number"), std::string::npos) << msg;
    msg = error_of([&] { ConfigStore().load_file(write_text(dir, "d.yaml", "memory:\n  arena_mb: 1.5\n")); });
    EXPECT_NE(msg.find("not an integer"), std::string::npos) << msg;
    msg = error_of([&] { ConfigStore().load_file(write_text(dir, "e.yaml", "source: usb\n")); });
    EXPECT_NE(msg.find("one of sim,replay"), std::string::npos) << msg;
    msg = error_of([&] {
        ConfigStore().load_file(write_text(dir, "f.yaml", "rectify:\n  use_calibration_rectification: maybe\n"));
    });
    EXPECT_NE(msg.find("true or false"), std::string::npos) << msg;
    msg = error_of([&] { ConfigStore().load_file(write_text(dir, "g.yaml", "budget_ms: [1, 2]\n")); });
    EXPECT_NE(msg.find("got a list or map"), std::string::npos) << msg;
}

TEST(Config, SyntaxErrorNamesTheLine) {
    ScratchDir dir;
    const auto path = write_text(dir, "bad.yaml", "budget_ms: 40\nstereo: [\n");
    const std::string msg = error_of([&] { ConfigStore().load_file(path); });
    EXPECT_NE(msg.find(path + ":"), std::string::npos) << msg;
    EXPECT_NE(msg.find("YAML syntax error"), std::string::npos) << msg;
}

// Found by tests/fuzz/fuzz_config: an anchored map that holds its own alias made the key walk recurse
// until the stack ran out. It is an unknown key (the walk stops at the schema's depth), named by path.
TEST(Config, AliasThatContainsItselfIsAnUnknownKey) {
    ScratchDir dir;
    std::string msg =
        error_of([&] { ConfigStore().load_file(write_text(dir, "a.yaml", "stereo: &s\n  again: *s\n")); });
    EXPECT_NE(msg.find("unknown key 'stereo.again.again'"), std::string::npos) << msg;
    msg = error_of([&] { ConfigStore().load_file(write_text(dir, "b.yaml", "texture: &t\n  soft: *t\n")); });
    EXPECT_NE(msg.find("unknown key 'texture.soft.soft'"), std::string::npos) << msg;
}

TEST(Config, MissingFileIsAnError) {
    const std::string msg = error_of([] { ConfigStore().load_file("/nonexistent/roomsense.yaml"); });
    EXPECT_NE(msg.find("cannot open"), std::string::npos) << msg;
}

TEST(Config, SetOverridesAndIsValidatedLikeTheFile) {
    ConfigStore store;
    store.apply_set("stereo.num_disparities=96");
    store.apply_set("replay.path=\"/tmp/some capture\"");
    const auto cfg = store.typed();
    EXPECT_EQ(cfg.stereo.num_disparities, 96);
    EXPECT_EQ(cfg.replay.path, "/tmp/some capture");
    std::string msg = error_of([&] { store.apply_set("stereo.num_disparities=97"); });
    EXPECT_NE(msg.find("--set stereo.num_disparities=97"), std::string::npos) << msg;
    EXPECT_NE(msg.find("multiple of 16"), std::string::npos) << msg;
    msg = error_of([&] { store.apply_set("budget"); });
    EXPECT_NE(msg.find("expected KEY=VALUE"), std::string::npos) << msg;
    msg = error_of([&] { store.apply_set("budgetms=3"); });
    EXPECT_NE(msg.find("did you mean 'budget_ms'"), std::string::npos) << msg;
    // A rejected --set leaves the previous value.
    EXPECT_EQ(store.typed().stereo.num_disparities, 96);
}

TEST(Config, PrintedConfigShowsOverrides) {
    ConfigStore store;
    store.apply_set("budget_ms=33.5");
    EXPECT_NE(store.to_yaml().find("budget_ms: 33.5\n"), std::string::npos);
}
