#include "app/config.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>

namespace roomsense::app {
namespace {

struct ConfigValue {
    double number = 0;  // Integer, Real
    bool flag = false;  // Boolean
    std::string text;   // Text, Choice
};

std::string format_number(double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.10g", v);
    return buf;
}

// Collects the schema from the describe() calls over a default Config: each key's path, type, the
// struct's default as YAML text, its range, unit and doc.
class SchemaBuilder {
public:
    explicit SchemaBuilder(std::vector<ConfigKey>& keys) : keys_(keys) {}

    template <class Section>
    void section(const char* name, Section& s) {  // sections may nest: "planes.fit.iterations"
        const std::string outer = prefix_;
        prefix_ = outer + name + ".";
        describe(s, *this);
        prefix_ = outer;
    }
    void operator()(const char* name, int& field, Range r, const char* unit, const char* doc) {
        add(name, KeyType::Integer, std::to_string(field), r, "", unit, doc);
    }
    void operator()(const char* name, double& field, Range r, const char* unit, const char* doc) {
        add(name, KeyType::Real, format_number(field), r, "", unit, doc);
    }
    void operator()(const char* name, bool& field, const char* doc) {
        add(name, KeyType::Boolean, field ? "true" : "false", {}, "", "", doc);
    }
    void operator()(const char* name, std::string& field, Choices choices, const char* doc) {
        add(name, KeyType::Choice, field, {}, choices.names, "", doc);
    }
    void operator()(const char* name, bool& field, Choices choices, const char* doc) {  // false|true by name
        add(name, KeyType::Choice, std::string(algo::choice_name(choices, field ? 1 : 0)), {}, choices.names, "", doc);
    }
    void operator()(const char* name, std::string& field, const char* doc) {
        add(name, KeyType::Text, "\"" + field + "\"", {}, "", "", doc);
    }

private:
    void add(const char* name, KeyType type, std::string default_value, Range r, const char* choices, const char* unit,
             const char* doc) {
        ConfigKey k;
        k.path = prefix_ + name;
        k.type = type;
        k.default_value = std::move(default_value);
        k.min = r.min;
        k.max = r.max;
        k.multiple_of = r.multiple_of;
        k.odd = r.odd;
        k.choices = choices;
        k.unit = unit;
        k.doc = doc;
        keys_.push_back(std::move(k));
    }
    std::vector<ConfigKey>& keys_;
    std::string prefix_;
};

// The schema, in the order of --print-config and config/default.yaml.
const std::vector<ConfigKey>& schema() {
    static const std::vector<ConfigKey> keys = [] {
        std::vector<ConfigKey> k;
        Config defaults;
        SchemaBuilder builder(k);
        describe(defaults, builder);
        return k;
    }();
    return keys;
}

// yaml-cpp quotes the offending character in some messages (a raw newline, a control byte): shown
// escaped, so that an error stays one printable line.
std::string printable(const std::string& text) {
    std::string out;
    for (const unsigned char c : text) {
        if (c >= 0x20 && c != 0x7f) {
            out.push_back(static_cast<char>(c));
        } else {
            char buf[8];
            std::snprintf(buf, sizeof buf, "\\x%02x", c);
            out.append(buf);
        }
    }
    return out;
}

std::size_t edit_distance(std::string_view a, std::string_view b) {
    std::vector<std::size_t> prev(b.size() + 1), cur(b.size() + 1);
    for (std::size_t j = 0; j <= b.size(); ++j) prev[j] = j;
    for (std::size_t i = 1; i <= a.size(); ++i) {
        cur[0] = i;
        for (std::size_t j = 1; j <= b.size(); ++j)
            cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + (a[i - 1] == b[j - 1] ? 0 : 1)});
        std::swap(prev, cur);
    }
    return prev[b.size()];
}

const ConfigKey* find_key(std::string_view path) {
    for (const auto& k : schema())
        if (k.path == path) return &k;
    return nullptr;
}

[[noreturn]] void unknown_key(const std::string& origin, const std::string& path) {
    const ConfigKey* best = nullptr;
    std::size_t best_d = 1000;
    for (const auto& k : schema()) {
        const std::size_t d = edit_distance(path, k.path);
        if (d < best_d) {
            best_d = d;
            best = &k;
        }
    }
    std::string hint = best != nullptr && best_d <= 3 ? " (did you mean '" + std::string(best->path) + "'?)" : "";
    throw ConfigError(origin + ": unknown key '" + printable(path) + "'" + hint);
}

std::string expected_text(const ConfigKey& k) {
    switch (k.type) {
        case KeyType::Integer:
            return std::string(k.odd ? "an odd integer in " : "an integer in ") + format_number(k.min) + ".." +
                   format_number(k.max) + (k.multiple_of > 0 ? ", a multiple of " + std::to_string(k.multiple_of) : "");
        case KeyType::Real: return "a number in " + format_number(k.min) + ".." + format_number(k.max);
        case KeyType::Boolean: return "true or false";
        case KeyType::Text: return "a string";
        case KeyType::Choice: {
            std::string c(k.choices);
            std::replace(c.begin(), c.end(), '|', ',');
            return "one of " + c;
        }
    }
    return "";
}

// Parses the YAML text of a scalar by the key's type; throws with origin, key, value and expectation.
ConfigValue parse_value(const ConfigKey& k, const std::string& text, const std::string& origin) {
    auto bad = [&](const std::string& why) {
        throw ConfigError(origin + ": key '" + std::string(k.path) + "': value '" + printable(text) + "' " + why + " (expected " +
                          expected_text(k) + ")");
    };
    ConfigValue v;
    switch (k.type) {
        case KeyType::Integer:
        case KeyType::Real: {
            errno = 0;
            char* end = nullptr;
            const double d = std::strtod(text.c_str(), &end);
            if (text.empty() || end == text.c_str() || *end != '\0' || errno == ERANGE || !std::isfinite(d))
                bad("is not a number");
            if (k.type == KeyType::Integer && d != std::floor(d)) bad("is not an integer");
            if (d < k.min || d > k.max) bad("is out of range");
            if (k.type == KeyType::Integer && k.multiple_of > 0 && static_cast<long long>(d) % k.multiple_of != 0)
                bad("is not a multiple of " + std::to_string(k.multiple_of));
            if (k.type == KeyType::Integer && k.odd && static_cast<long long>(d) % 2 == 0) bad("is not odd");
            v.number = d;
            break;
        }
        case KeyType::Boolean:
            if (text == "true") v.flag = true;
            else if (text == "false")
                v.flag = false;
            else
                bad("is not a boolean");
            break;
        case KeyType::Text: v.text = text; break;
        case KeyType::Choice: {
            if (algo::choice_index(Choices{k.choices.c_str()}, text) < 0) bad("is not a known choice");
            v.text = text;
            break;
        }
    }
    return v;
}

std::string default_text(const ConfigKey& k) {
    const std::string& d = k.default_value;
    if (k.type == KeyType::Text && d.size() >= 2) return d.substr(1, d.size() - 2);  // shown quoted
    return d;
}

// Sets a Config's fields from the store's texts, through the same describe() calls the schema came from.
class Assigner {
public:
    explicit Assigner(const std::map<std::string, std::string, std::less<>>& text) : text_(text) {}

    template <class Section>
    void section(const char* name, Section& s) {  // sections may nest: "planes.fit.iterations"
        const std::string outer = prefix_;
        prefix_ = outer + name + ".";
        describe(s, *this);
        prefix_ = outer;
    }
    void operator()(const char* name, int& field, Range, const char*, const char*) {
        field = static_cast<int>(value(name).number);
    }
    void operator()(const char* name, double& field, Range, const char*, const char*) { field = value(name).number; }
    void operator()(const char* name, bool& field, const char*) { field = value(name).flag; }
    void operator()(const char* name, std::string& field, Choices, const char*) { field = value(name).text; }
    void operator()(const char* name, bool& field, Choices choices, const char*) {
        field = value(name).text == algo::choice_name(choices, 1);
    }
    void operator()(const char* name, std::string& field, const char*) { field = value(name).text; }

private:
    ConfigValue value(const char* name) const {
        const std::string path = prefix_ + name;
        const ConfigKey* key = find_key(path);
        return parse_value(*key, text_.at(path), "config");
    }
    const std::map<std::string, std::string, std::less<>>& text_;
    std::string prefix_;
};

// Components of the deepest schema key ("texture.soft.contrast_max": 3). flatten goes no deeper: a map
// there is a value, refused by its path, so that an alias that contains itself cannot recurse forever.
std::size_t deepest_key() {
    std::size_t most = 0;
    for (const auto& k : schema())
        most = std::max(most, static_cast<std::size_t>(std::count(k.path.begin(), k.path.end(), '.')) + 1);
    return most;
}

// `depth`: the components of `prefix`.
void flatten(const YAML::Node& node, const std::string& prefix, std::size_t depth, const std::string& file,
             std::vector<std::pair<std::string, YAML::Node>>& out) {
    for (const auto& item : node) {
        std::string key;
        try {
            key = item.first.as<std::string>();
        } catch (const YAML::Exception&) {
            throw ConfigError(file + ": a key at line " + std::to_string(item.first.Mark().line + 1) +
                              " is not a string");
        }
        const std::string path = prefix.empty() ? key : prefix + "." + key;
        if (item.second.IsMap() && depth + 1 < deepest_key()) {
            flatten(item.second, path, depth + 1, file, out);
        } else {
            out.emplace_back(path, item.second);
        }
    }
}

std::string yaml_quote(const std::string& s) {
    std::string out = "\"";
    for (char ch : s) {
        if (ch == '"' || ch == '\\') out += '\\';
        out += ch;
    }
    return out + "\"";
}

}  // namespace

std::span<const ConfigKey> config_schema() { return schema(); }

ConfigStore::ConfigStore() {
    for (const auto& k : schema()) {
        const std::string text = default_text(k);
        parse_value(k, text, "built-in default");  // the schema's own defaults must pass its checks
        text_[std::string(k.path)] = text;
    }
}

void ConfigStore::set_value(const ConfigKey& key, const std::string& text, const std::string& origin) {
    parse_value(key, text, origin);
    text_[std::string(key.path)] = text;
}

void ConfigStore::load_file(const std::string& path) {
    YAML::Node root;
    {
        std::ifstream probe(path);
        if (!probe) throw ConfigError(path + ": cannot open config file");
    }
    try {
        root = YAML::LoadFile(path);
    } catch (const YAML::ParserException& e) {
        throw ConfigError(path + ":" + std::to_string(e.mark.line + 1) + ": YAML syntax error: " + printable(e.msg));
    } catch (const YAML::Exception& e) {
        throw ConfigError(path + ": " + printable(e.what()));
    }
    if (root.IsNull()) return;  // an empty file changes nothing
    if (!root.IsMap()) throw ConfigError(path + ": expected a map of keys at the top level");
    std::vector<std::pair<std::string, YAML::Node>> items;
    flatten(root, "", 0, path, items);
    // YAML forbids a key twice in one map, but yaml-cpp keeps both and the last would win silently;
    // 'sim: {width: 1}' beside 'sim.width: 2' names one key twice too.
    std::map<std::string, int, std::less<>> first_line;
    for (const auto& [key_path, node] : items) {
        const int line = node.Mark().line + 1;
        const auto [it, inserted] = first_line.emplace(key_path, line);
        if (!inserted)
            throw ConfigError(path + ":" + std::to_string(line) + ": key '" + printable(key_path) +
                              "' given twice (first at line " + std::to_string(it->second) + ")");
    }
    for (const auto& [key_path, node] : items) {
        const ConfigKey* key = find_key(key_path);
        const std::string origin = path + ":" + std::to_string(node.Mark().line + 1);
        if (key == nullptr) unknown_key(origin, key_path);
        if (!node.IsScalar() && !node.IsNull())
            throw ConfigError(origin + ": key '" + key_path + "': expected " + expected_text(*key) +
                              ", got a list or map");
        set_value(*key, node.IsNull() ? std::string() : node.Scalar(), origin);
    }
}

void ConfigStore::apply_set(const std::string& assignment) {
    const auto eq = assignment.find('=');
    const std::string origin = "--set " + assignment;
    if (eq == std::string::npos || eq == 0) throw ConfigError(origin + ": expected KEY=VALUE");
    const std::string key_path = assignment.substr(0, eq);
    const ConfigKey* key = find_key(key_path);
    if (key == nullptr) unknown_key(origin, key_path);
    std::string value = assignment.substr(eq + 1);
    if (value.size() >= 2 && value.front() == '"' && value.back() == '"') value = value.substr(1, value.size() - 2);
    set_value(*key, value, origin);
}

Config ConfigStore::typed() const {
    Config c;
    Assigner assigner(text_);
    describe(c, assigner);
    return c;
}

std::string ConfigStore::to_yaml() const {
    std::ostringstream out;
    out << "# roomsense configuration: every key with its unit, range and default.\n"
           "# Written by 'roomsense --print-config'; config/default.yaml is this output with the defaults.\n";
    std::string section;
    for (const auto& k : schema()) {
        const std::string path(k.path);
        const auto dot = path.find('.');
        const std::string sec = dot == std::string::npos ? "" : path.substr(0, dot);
        const std::string name = dot == std::string::npos ? path : path.substr(dot + 1);
        if (sec != section) {
            out << "\n";
            if (!sec.empty()) out << sec << ":\n";
            section = sec;
        } else if (sec.empty()) {
            out << "\n";
        }
        const std::string indent = sec.empty() ? "" : "  ";
        std::string range = expected_text(k);
        out << indent << "# " << k.doc << "\n"
            << indent << "# " << (k.unit.empty() ? "" : "unit: " + std::string(k.unit) + "; ") << range
            << "; default: " << k.default_value << "\n";
        const std::string& value = text_.at(path);
        const bool quoted = k.type == KeyType::Text;
        out << indent << name << ": " << (quoted ? yaml_quote(value) : value) << "\n";
    }
    return out.str();
}

ConfigStore load_config(const std::string& file, const std::vector<std::string>& sets) {
    ConfigStore store;
    if (!file.empty()) store.load_file(file);
    for (const auto& s : sets) store.apply_set(s);
    return store;
}

}  // namespace roomsense::app
