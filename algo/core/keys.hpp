// Config keys declared once, beside the config they set. A stage's header says
//     template <class V> void describe(DiffusionConfig& c, V& v) {
//         v("abs_err_tol_px", c.abs_err_tol_px, Range{.min = 1e-6, .max = 10}, "px", "Stop when ...");
//     }
// and the app builds its schema from those calls: the YAML keys, their defaults (the struct's own),
// ranges, units and docs, --print-config, and the checks with their messages. algo/ knows no YAML.
#pragma once

#include <stdexcept>
#include <string>
#include <string_view>

namespace roomsense::algo {

// A number's bounds (inclusive), and for whole numbers a step or oddness.
struct Range {
    double min = 0, max = 0;
    int multiple_of = 0;  // 0 = any
    bool odd = false;     // a window with a centre pixel
};

// The names a text (or a two-way switch: false|true) may take, "a|b|c".
struct Choices {
    const char* names = "";
};

// The i-th name of "a|b|c" ("" past the last), and the index of a name (-1: not one of them).
inline std::string_view choice_name(const Choices& choices, int i) {
    std::string_view rest = choices.names;
    for (; i > 0; --i) {
        const auto bar = rest.find('|');
        if (bar == std::string_view::npos) return {};
        rest = rest.substr(bar + 1);
    }
    return rest.substr(0, rest.find('|'));
}
inline int choice_index(const Choices& choices, std::string_view name) {
    std::string_view rest = choices.names;
    for (int i = 0;; ++i) {
        const auto bar = rest.find('|');
        if (rest.substr(0, bar) == name) return i;
        if (bar == std::string_view::npos) return -1;
        rest = rest.substr(bar + 1);
    }
}

namespace detail {
// Walks a config's describe() and throws on the first value outside its declaration.
class KeyChecker {
public:
    explicit KeyChecker(const char* section) : section_(section) {}
    template <class Section>
    void section(const char* name, Section& s) const {  // a nested section: "planes.fit"
        const std::string path = std::string(section_) + "." + name;
        const KeyChecker inner(path.c_str());
        describe(s, inner);
    }
    void operator()(const char* name, const int& v, Range r, const char*, const char*) const {
        check_number(name, v, r);
        if (r.multiple_of > 0 && v % r.multiple_of != 0)
            fail(name, std::to_string(v), "a multiple of " + std::to_string(r.multiple_of));
        if (r.odd && v % 2 == 0) fail(name, std::to_string(v), "odd");
    }
    void operator()(const char* name, const double& v, Range r, const char*, const char*) const {
        check_number(name, v, r);
    }
    void operator()(const char*, const bool&, const char*) const {}
    void operator()(const char*, const bool&, Choices, const char*) const {}
    void operator()(const char*, const std::string&, const char*) const {}
    void operator()(const char* name, const std::string& v, Choices choices, const char*) const {
        if (choice_index(choices, v) < 0) fail(name, "'" + v + "'", std::string("one of ") + choices.names);
    }

private:
    void check_number(const char* name, double v, Range r) const {
        if (!(v >= r.min && v <= r.max))
            fail(name, std::to_string(v), "in " + std::to_string(r.min) + ".." + std::to_string(r.max));
    }
    [[noreturn]] void fail(const char* name, const std::string& value, const std::string& expected) const {
        throw std::invalid_argument(std::string(section_) + "." + name + " is " + value + ", expected " + expected);
    }
    const char* section_;
};
}  // namespace detail

// Checks every key of a stage's config against what its describe() declares (the same declarations the
// app's schema checks a config file with), so a stage built without the app (a test, a tool) is
// checked too. Throws std::invalid_argument naming "section.key", the value and the expectation.
template <class C>
void check_keys(const C& cfg, const char* section) {
    C copy = cfg;  // describe() takes the fields by reference
    detail::KeyChecker checker(section);
    describe(copy, checker);
}

}  // namespace roomsense::algo
