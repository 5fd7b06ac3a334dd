// JsonLine: builds one JSON object in a fixed buffer, for the per-frame output. No allocation.
#pragma once

#include <array>
#include <cinttypes>
#include <cmath>
#include <cstdarg>
#include <cstddef>
#include <cstdint>
#include <cstdio>

namespace roomsense::app {

class JsonLine {
public:
    void clear() {
        length_ = 0;
        depth_ = 0;
        overflow_ = false;
        first_[0] = true;
    }
    void begin_object() { open('{'); }
    void end_object() { close('}'); }
    void begin_object(const char* key) {
        this->key(key);
        raw("{");
        push();
    }
    void end_line() { raw("\n"); }
    void begin_array(const char* key) {
        this->key(key);
        raw("[");
        push();
    }
    void end_array() { close(']'); }
    // `values` as an array under `key`, each with `decimals` digits; non-finite -> null.
    void numbers(const char* key, const double* values, int n, int decimals) {
        this->key(key);
        raw("[");
        for (int i = 0; i < n; ++i) {
            if (i > 0) raw(", ");
            if (std::isfinite(values[i])) appendf("%.*f", decimals, values[i]);
            else
                raw("null");
        }
        raw("]");
    }

    void field(const char* key, std::int64_t v) {
        this->key(key);
        appendf("%" PRId64, v);
    }
    void field(const char* key, std::uint64_t v) {
        this->key(key);
        appendf("%" PRIu64, v);
    }
    void field(const char* key, bool v) {
        this->key(key);
        raw(v ? "true" : "false");
    }
    // Fixed-point milliseconds or metres: `decimals` digits after the point; non-finite -> null.
    void field(const char* key, double v, int decimals) {
        this->key(key);
        if (std::isfinite(v)) appendf("%.*f", decimals, v);
        else
            raw("null");
    }
    void field(const char* key, const char* text) {
        this->key(key);
        string(text);
    }
    // `part`, an object begun with begin_object() and not ended, as the value of `key`.
    void embed_object(const char* key, const JsonLine& part) {
        this->key(key);
        raw(part.data());
        raw("}");
    }
    void null_field(const char* key) {
        this->key(key);
        raw("null");
    }

    bool overflow() const { return overflow_; }
    const char* data() const { return buffer_.data(); }
    std::size_t size() const { return length_; }

private:
    void open(char c) {
        comma();
        char s[2] = {c, '\0'};
        raw(s);
        push();
    }
    void close(char c) {
        if (depth_ > 0) --depth_;
        char s[2] = {c, '\0'};
        raw(s);
    }
    void push() {
        if (depth_ + 1 < first_.size()) first_[++depth_] = true;
    }
    void comma() {
        if (!first_[depth_]) raw(", ");
        first_[depth_] = false;
    }
    void key(const char* k) {
        comma();
        string(k);
        raw(": ");
    }
    void string(const char* s) {
        raw("\"");
        for (; *s != '\0'; ++s) {
            const auto c = static_cast<unsigned char>(*s);
            if (c == '"') raw("\\\"");
            else if (c == '\\')
                raw("\\\\");
            else if (c == '\n')
                raw("\\n");
            else if (c == '\t')
                raw("\\t");
            else if (c < 0x20)
                appendf("\\u%04x", c);
            else {
                char one[2] = {static_cast<char>(c), '\0'};
                raw(one);
            }
        }
        raw("\"");
    }
    void raw(const char* s) {
        for (; *s != '\0'; ++s) {
            if (length_ + 1 >= buffer_.size()) {
                overflow_ = true;
                return;
            }
            buffer_[length_++] = *s;
        }
        buffer_[length_] = '\0';
    }
    __attribute__((format(printf, 2, 3))) void appendf(const char* format, ...) {
        if (overflow_) return;
        std::va_list args;
        va_start(args, format);
        const int n = std::vsnprintf(buffer_.data() + length_, buffer_.size() - length_, format, args);
        va_end(args);
        if (n < 0 || static_cast<std::size_t>(n) >= buffer_.size() - length_) {
            overflow_ = true;
            buffer_[length_] = '\0';
            return;
        }
        length_ += static_cast<std::size_t>(n);
    }

    std::array<char, 8192> buffer_{};
    std::size_t length_ = 0;
    std::array<bool, 16> first_{{true}};
    std::size_t depth_ = 0;
    bool overflow_ = false;
};

}  // namespace roomsense::app
