// Config keys declared once, beside the config they set. A stage's header says
//     template <class V> void describe(DiffusionConfig& c, V& v) {
//         v("abs_err_tol_px", c.abs_err_tol_px, Range{.min = 1e-6, .max = 10}, "px", "Stop when ...");
//     }
// and the app builds its schema from those calls: the YAML keys, their defaults (the struct's own),
// ranges, units and docs, --print-config, and the checks with their messages. algo/ knows no YAML.
#pragma once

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

}  // namespace roomsense::algo
