// The firmware's configuration: one YAML file, a schema that documents and checks every key, and
// the typed struct the rest of the program reads. Unknown keys and bad values fail at start-up.
#pragma once

#include <cstdint>
#include <map>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace roomsense::app {

class ConfigError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

struct Config {
    double budget_ms = 0;
    std::string source;
    struct Replay {
        std::string path;
        double frame_period_ms = 0;
        double max_skew_ms = 0;
        bool realtime = false;
    } replay;
    struct Sim {
        int seed = 1;
        std::string kind;
        std::string motion;
        int width = 0, height = 0;
        double hfov_deg = 0;
        double baseline_m = 0;
        double frame_period_ms = 0;
        std::string lighting;
        int doors = -1;
        double rectification_error_deg = 0;
    } sim;
    struct Calibration {
        std::string path;
        std::string extrinsics_path;
        double translation_scale_to_m = 1;
        double min_baseline_m = 0;
        double max_baseline_m = 0;
    } calibration;
    struct Rectify {
        double alpha = 0;
        bool use_calibration_rectification = true;
    } rectify;
    struct Stereo {
        std::string algorithm;
        int num_disparities = 0;
        int block_size = 0;
        int uniqueness_ratio = 0;
        int texture_threshold = 0;
        int speckle_window_px = 0;
        int speckle_range_px = 0;
        bool left_right_check = true;
        double left_right_max_diff_px = 0;
        int discontinuity_guard_px = 0;
        double discontinuity_jump_px = 0;
        int discontinuity_reach_px = 0;
        double confident_texture = 0;
    } stereo;
    struct Filter {
        bool enabled = true;
        int core_block_px = 0, macro_block_px = 0;
        double macro_threshold = 0, core_threshold = 0;
        double neighbour_limit_px = 0;
        double min_region_fraction = 0;
        int high_confidence = 0;
        int max_iterations = 0;
        double convergence_fraction = 0;
        bool reconstruct = true;
    } filter;
    struct Reflectance {
        bool bilateral = true;
        double bilateral_sigma_grey = 0;
        double chroma_threshold = 0;
        double shading_max_step = 0;
        bool reflectance_only = true;
    } reflectance;
    struct Segment {
        bool enabled = true;
        double merge_scale = 0;
        double fine_merge_scale = 0;
        double min_width_px = 0;
        double chroma_weight = 0;
        int max_regions = 0;
        double min_region_fraction = 0;
    } segment;
    struct Texture {
        double soft[5] = {};         // homogeneity_min, contrast_max, correlation_min, energy_min, entropy_max
        double soft_weight[5] = {};
        double hard[5] = {};
        double hard_weight[5] = {};
        double score_threshold = 0;
        double min_span_fraction = 0;
        double min_mean_grey = 0;
        int levels = 0;
        bool normalise_exposure = false;
    } texture;
    struct Regions {
        double depth_jump_px = 0;
        int gradient_threshold = 0;
    } regions;
    struct Diffusion {
        bool enabled = true;
        std::string mode;  // estimation | filtering
        double data_weight = 0;
        double abs_err_tol_px = 0;
        int max_iterations = 0;
        int levels = 0;
        int block_px = 0;
        double coarse_tolerance_factor = 0;
        double visit_change_factor = 0;
        int column_visits = 0;
        double min_disparity_px = 0;
        double support_radius_px = 0;
        double support_change_px = 0;
    } diffusion;
    struct Link {
        std::string path;  // "" = no link
        int baud = 0;
        int queue_bytes = 0;
        int status_every_frames = 0;
        int reopen_backoff_ms = 0;
    } link;
    struct Memory {
        int arena_mb = 0;
    } memory;
    struct Telemetry {
        int warmup_frames = 0;
    } telemetry;
};

enum class KeyType { Integer, Real, Boolean, Text, Choice };

struct ConfigValue {
    double number = 0;  // Integer, Real
    bool flag = false;  // Boolean
    std::string text;   // Text, Choice
};

// One documented key of the schema.
struct ConfigKey {
    std::string_view path;           // dotted: "stereo.num_disparities"
    KeyType type;
    std::string_view default_value;  // as it would be written in YAML
    double min = 0, max = 0;         // Integer, Real: inclusive range
    int multiple_of = 0;             // Integer: 0 = any
    std::string_view choices;        // Choice: "a|b|c"
    std::string_view unit;           // "ms", "m", "px", "" for none
    std::string_view doc;            // one sentence: what it does
    void (*apply)(Config&, const ConfigValue&);
    bool odd = false;                // Integer: only odd values (a window with a centre pixel)
};

std::span<const ConfigKey> config_schema();

// The effective configuration: the schema's defaults, then a file, then --set overrides.
class ConfigStore {
public:
    ConfigStore();  // the defaults

    // Reads a YAML file; every key must be in the schema with a valid value. Throws ConfigError.
    void load_file(const std::string& path);
    // Applies one "KEY=VALUE" override, validated like the file. Throws ConfigError.
    void apply_set(const std::string& assignment);

    Config typed() const;
    // The effective configuration as YAML, every key commented with unit, range and default.
    std::string to_yaml() const;

private:
    void set_value(const ConfigKey& key, const std::string& text, const std::string& origin);
    std::map<std::string, std::string, std::less<>> text_;  // path -> YAML text of the value
};

// Loads defaults + optional file + overrides; throws ConfigError.
ConfigStore load_config(const std::string& file, const std::vector<std::string>& sets);

}  // namespace roomsense::app
