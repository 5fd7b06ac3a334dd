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

// The schema. Order is the order of --print-config and config/default.yaml.
// Defaults that come from a seed say so in their doc line.
const ConfigKey kSchema[] = {
    {"budget_ms", KeyType::Real, "100", 1, 10000, 0, "", "ms",
     "Frame budget: a frame whose work (total less the wait for the frame, acquire) exceeds it is a deadline miss.",
     [](Config& c, const ConfigValue& v) { c.budget_ms = v.number; }},
    {"source", KeyType::Choice, "sim", 0, 0, 0, "sim|replay", "",
     "Where 'roomsense run' takes stereo pairs from: sim = the simulated camera (sim.*), replay = a recorded "
     "capture (replay.path).",
     [](Config& c, const ConfigValue& v) { c.source = v.text; }},

    {"sim.seed", KeyType::Integer, "1", 0, 2147483647, 0, "", "",
     "Seed of the simulated room: the same seed gives the same room, pose and noise.",
     [](Config& c, const ConfigValue& v) { c.sim.seed = static_cast<int>(v.number); }},
    {"sim.kind", KeyType::Choice, "auto", 0, 0, 0, "auto|hall|corridor|kitchen|dining|bedroom|bathroom", "",
     "Room function of the simulated room; auto = drawn from the seed.",
     [](Config& c, const ConfigValue& v) { c.sim.kind = v.text; }},
    {"sim.motion", KeyType::Choice, "trajectory", 0, 0, 0, "trajectory|static", "",
     "trajectory = a robot-like drive (3 cm and 1 degree per frame, turning at obstacles); static = one pose.",
     [](Config& c, const ConfigValue& v) { c.sim.motion = v.text; }},
    {"sim.width", KeyType::Integer, "640", 64, 4096, 0, "", "px", "Width of the simulated images.",
     [](Config& c, const ConfigValue& v) { c.sim.width = static_cast<int>(v.number); }},
    {"sim.height", KeyType::Integer, "480", 48, 4096, 0, "", "px", "Height of the simulated images.",
     [](Config& c, const ConfigValue& v) { c.sim.height = static_cast<int>(v.number); }},
    {"sim.hfov_deg", KeyType::Real, "75", 30, 120, 0, "", "deg",
     "Horizontal field of view of the simulated cameras (sets fx = fy).",
     [](Config& c, const ConfigValue& v) { c.sim.hfov_deg = v.number; }},
    {"sim.baseline_m", KeyType::Real, "0.06", 0.01, 0.5, 0, "", "m",
     "Stereo baseline of the simulated head (a small robot head: 5-12 cm).",
     [](Config& c, const ConfigValue& v) { c.sim.baseline_m = v.number; }},
    {"sim.frame_period_ms", KeyType::Real, "100", 1, 10000, 0, "", "ms",
     "Time between simulated frames (their timestamps; rendering runs as fast as it can).",
     [](Config& c, const ConfigValue& v) { c.sim.frame_period_ms = v.number; }},
    {"sim.lighting", KeyType::Choice, "auto", 0, 0, 0, "auto|normal|dim", "",
     "Lighting of the simulated room; auto = dim in about 1 of 5 rooms.",
     [](Config& c, const ConfigValue& v) { c.sim.lighting = v.text; }},
    {"sim.doors", KeyType::Integer, "-1", -1, 3, 0, "", "",
     "Doors in the simulated room; -1 = as its kind usually has.",
     [](Config& c, const ConfigValue& v) { c.sim.doors = static_cast<int>(v.number); }},
    {"sim.rectification_error_deg", KeyType::Real, "0", 0, 2, 0, "", "deg",
     "Turns the right simulated camera by this much, unknown to its calibration (a small rectification error).",
     [](Config& c, const ConfigValue& v) { c.sim.rectification_error_deg = v.number; }},

    {"replay.path", KeyType::Text, "\"\"", 0, 0, 0, "", "",
     "Capture directory replayed by 'run' with source replay ('roomsense replay CAPTURE' overrides it).",
     [](Config& c, const ConfigValue& v) { c.replay.path = v.text; }},
    {"replay.frame_period_ms", KeyType::Real, "50", 0.001, 100000, 0, "", "ms",
     "A frame sequence without timestamps.csv (and a single frame directory): frame k is stamped k times this period.",
     [](Config& c, const ConfigValue& v) { c.replay.frame_period_ms = v.number; }},
    {"replay.max_skew_ms", KeyType::Real, "2", 0, 1000, 0, "", "ms",
     "ASL captures: a right image further than this in time from the left one makes no pair.",
     [](Config& c, const ConfigValue& v) { c.replay.max_skew_ms = v.number; }},
    {"replay.realtime", KeyType::Boolean, "false", 0, 0, 0, "", "",
     "Deliver frames at the pace of their timestamps, as the camera did; false = as fast as the loop runs.",
     [](Config& c, const ConfigValue& v) { c.replay.realtime = v.flag; }},

    {"calibration.path", KeyType::Text, "\"\"", 0, 0, 0, "", "",
     "Calibration file used instead of the capture's own (calib.yaml, intrinsics.yml, sensor.yaml, ...); "
     "empty = the capture's.",
     [](Config& c, const ConfigValue& v) { c.calibration.path = v.text; }},
    {"calibration.extrinsics_path", KeyType::Text, "\"\"", 0, 0, 0, "", "",
     "Second calibration file where the format has two (extrinsics.yml, cam1 sensor.yaml, right camera_info).",
     [](Config& c, const ConfigValue& v) { c.calibration.extrinsics_path = v.text; }},
    {"calibration.translation_scale_to_m", KeyType::Real, "1", 1e-6, 1000, 0, "", "",
     "Factor that turns the file's T into metres (0.001 for a T in millimetres).",
     [](Config& c, const ConfigValue& v) { c.calibration.translation_scale_to_m = v.number; }},
    {"calibration.min_baseline_m", KeyType::Real, "0.005", 0.0001, 10, 0, "", "m",
     "Smallest plausible stereo baseline; a smaller one is reported as a unit error.",
     [](Config& c, const ConfigValue& v) { c.calibration.min_baseline_m = v.number; }},
    {"calibration.max_baseline_m", KeyType::Real, "1", 0.001, 100, 0, "", "m",
     "Largest plausible stereo baseline; a larger one is reported as a unit error.",
     [](Config& c, const ConfigValue& v) { c.calibration.max_baseline_m = v.number; }},

    {"rectify.alpha", KeyType::Real, "0", -1, 1, 0, "", "",
     "cv::stereoRectify free scaling: 0 = only valid pixels, 1 = all source pixels, -1 = OpenCV's default.",
     [](Config& c, const ConfigValue& v) { c.rectify.alpha = v.number; }},
    {"rectify.use_calibration_rectification", KeyType::Boolean, "true", 0, 0, 0, "", "",
     "Use R1 R2 P1 P2 from the calibration when it has them; false = always compute them from R and T.",
     [](Config& c, const ConfigValue& v) { c.rectify.use_calibration_rectification = v.flag; }},

    {"stereo.algorithm", KeyType::Choice, "bm", 0, 0, 0, "bm|sgbm", "",
     "Matcher: bm = OpenCV StereoBM with a left-right check (the default, faster), sgbm = StereoSGBM 3-way.",
     [](Config& c, const ConfigValue& v) { c.stereo.algorithm = v.text; }},
    {"stereo.num_disparities", KeyType::Integer, "64", 16, 256, 16, "", "px",
     "Disparity search range of the stereo matcher, a multiple of 16.",
     [](Config& c, const ConfigValue& v) { c.stereo.num_disparities = static_cast<int>(v.number); }},
    {"stereo.block_size", KeyType::Integer, "9", 3, 21, 0, "", "px", "Matching window side (odd).",
     [](Config& c, const ConfigValue& v) { c.stereo.block_size = static_cast<int>(v.number); }, true},
    {"stereo.uniqueness_ratio", KeyType::Integer, "15", 0, 100, 0, "", "%",
     "Best match must beat the second best by this margin.",
     [](Config& c, const ConfigValue& v) { c.stereo.uniqueness_ratio = static_cast<int>(v.number); }},
    {"stereo.texture_threshold", KeyType::Integer, "10", 0, 1000, 0, "", "",
     "StereoBM: windows with less texture than this give no match.",
     [](Config& c, const ConfigValue& v) { c.stereo.texture_threshold = static_cast<int>(v.number); }},
    {"stereo.speckle_window_px", KeyType::Integer, "100", 0, 10000, 0, "", "px",
     "Disparity blobs smaller than this are removed as speckles (0 = off).",
     [](Config& c, const ConfigValue& v) { c.stereo.speckle_window_px = static_cast<int>(v.number); }},
    {"stereo.speckle_range_px", KeyType::Integer, "2", 0, 16, 0, "", "px",
     "Largest disparity step inside one speckle blob.",
     [](Config& c, const ConfigValue& v) { c.stereo.speckle_range_px = static_cast<int>(v.number); }},
    {"stereo.left_right_check", KeyType::Boolean, "true", 0, 0, 0, "", "",
     "Keep a match only when the right view's disparity agrees (the right view is matched too).",
     [](Config& c, const ConfigValue& v) { c.stereo.left_right_check = v.flag; }},
    {"stereo.left_right_max_diff_px", KeyType::Real, "1", 0, 16, 0, "", "px",
     "Largest left-right disagreement a kept match may have.",
     [](Config& c, const ConfigValue& v) { c.stereo.left_right_max_diff_px = v.number; }},
    {"stereo.discontinuity_guard_px", KeyType::Integer, "5", 0, 32, 0, "", "px",
     "Pixels dropped on the near side of a depth jump, where block matching fattens surfaces (0 = off).",
     [](Config& c, const ConfigValue& v) { c.stereo.discontinuity_guard_px = static_cast<int>(v.number); }},
    {"stereo.discontinuity_jump_px", KeyType::Real, "1", 0.25, 16, 0, "", "px",
     "A disparity difference larger than this between nearby valid pixels is a depth jump.",
     [](Config& c, const ConfigValue& v) { c.stereo.discontinuity_jump_px = v.number; }},
    {"stereo.discontinuity_reach_px", KeyType::Integer, "4", 1, 16, 0, "", "px",
     "How far apart (along a row or column) two valid pixels may be to see a jump between them.",
     [](Config& c, const ConfigValue& v) { c.stereo.discontinuity_reach_px = static_cast<int>(v.number); }},
    {"stereo.confident_texture", KeyType::Real, "12", 0.1, 255, 0, "", "grey levels",
     "Mean horizontal gradient at which a match's confidence is full (255).",
     [](Config& c, const ConfigValue& v) { c.stereo.confident_texture = v.number; }},

    {"filter.enabled", KeyType::Boolean, "true", 0, 0, 0, "", "",
     "Run the iterative hysteresis filter (seed 000) on the matcher's disparity.",
     [](Config& c, const ConfigValue& v) { c.filter.enabled = v.flag; }},
    {"filter.core_block_px", KeyType::Integer, "0", 0, 256, 0, "", "px",
     "Core block side; 0 = round(sqrt(image width / 10)) (seed 000, typical 7).",
     [](Config& c, const ConfigValue& v) { c.filter.core_block_px = static_cast<int>(v.number); }},
    {"filter.macro_block_px", KeyType::Integer, "0", 0, 1024, 0, "", "px",
     "Macro block side; 0 = round(image width / 10) (seed 000, typical 50).",
     [](Config& c, const ConfigValue& v) { c.filter.macro_block_px = static_cast<int>(v.number); }},
    {"filter.macro_threshold", KeyType::Real, "0.25", 0.001, 100, 0, "", "",
     "Macro-block threshold in sigmas is this over the pixel density P (seed 000: 0.25/P, 1.0 at 25 %).",
     [](Config& c, const ConfigValue& v) { c.filter.macro_threshold = v.number; }},
    {"filter.core_threshold", KeyType::Real, "0.175", 0.001, 100, 0, "", "",
     "Core-block threshold in sigmas is this over the pixel density P (seed 000: 0.175/P, 0.7 at 25 %).",
     [](Config& c, const ConfigValue& v) { c.filter.core_threshold = v.number; }},
    {"filter.neighbour_limit_px", KeyType::Real, "1", 0.0625, 64, 0, "", "px",
     "Neighbours belong to one region when their disparities differ by at most this (seed 000: a depth "
     "limit of 300 in 16-bit depth; here in disparity).",
     [](Config& c, const ConfigValue& v) { c.filter.neighbour_limit_px = v.number; }},
    {"filter.min_region_fraction", KeyType::Real, "0.02", 0, 1, 0, "", "",
     "A hysteresis pixel's region is significant from this share of a macro block on.",
     [](Config& c, const ConfigValue& v) { c.filter.min_region_fraction = v.number; }},
    {"filter.high_confidence", KeyType::Integer, "128", 0, 255, 0, "", "",
     "Confidence from which a pixel counts in the block statistics (sigma).",
     [](Config& c, const ConfigValue& v) { c.filter.high_confidence = static_cast<int>(v.number); }},
    {"filter.max_iterations", KeyType::Integer, "2", 1, 100, 0, "", "",
     "Most passes of the filter (seed 000 iterates until few pixels change; on Middlebury a third pass changes "
     "no figure and costs ~3 ms at 640x480).",
     [](Config& c, const ConfigValue& v) { c.filter.max_iterations = static_cast<int>(v.number); }},
    {"filter.convergence_fraction", KeyType::Real, "0.001", 0, 1, 0, "", "",
     "The passes stop when fewer than this share of the pixels become noise in one (seed 000, step 7).",
     [](Config& c, const ConfigValue& v) { c.filter.convergence_fraction = v.number; }},
    {"filter.reconstruct", KeyType::Boolean, "true", 0, 0, 0, "", "",
     "Morphological reconstruction of the filtered map under the matcher's map (seed 000, step 8).",
     [](Config& c, const ConfigValue& v) { c.filter.reconstruct = v.flag; }},

    {"reflectance.bilateral", KeyType::Boolean, "true", 0, 0, 0, "", "",
     "3x3 bilateral filter on the left image before the gradients (seed 000's colour pre-processing).",
     [](Config& c, const ConfigValue& v) { c.reflectance.bilateral = v.flag; }},
    {"reflectance.bilateral_sigma_grey", KeyType::Real, "12", 0.1, 255, 0, "", "grey levels",
     "Range sigma of the bilateral filter (mean channel difference).",
     [](Config& c, const ConfigValue& v) { c.reflectance.bilateral_sigma_grey = v.number; }},
    {"reflectance.chroma_threshold", KeyType::Real, "0.02", 0.0001, 2, 0, "", "",
     "A gradient across which the chromaticity (r, g) changes by at least this (|dr| + |dg|) is a reflectance "
     "change; below it the intensity change is shading (extended Weiss-Tappen rule).",
     [](Config& c, const ConfigValue& v) { c.reflectance.chroma_threshold = v.number; }},
    {"reflectance.shading_max_step", KeyType::Real, "0.25", 0.001, 10, 0, "", "log intensity",
     "A gradient of |d log I| at least this is a reflectance change even at constant chromaticity: lighting "
     "varies smoothly, a grey table against a white wall does not.",
     [](Config& c, const ConfigValue& v) { c.reflectance.shading_max_step = v.number; }},
    {"reflectance.reflectance_only", KeyType::Boolean, "true", 0, 0, 0, "", "",
     "Segment on reflectance-only gradients (seed 000's figure F); false keeps every gradient (figure E).",
     [](Config& c, const ConfigValue& v) { c.reflectance.reflectance_only = v.flag; }},

    {"segment.enabled", KeyType::Boolean, "true", 0, 0, 0, "", "",
     "Run the colour-image stages (reflectance, segment, texture): the region map and the wall-like mask.",
     [](Config& c, const ConfigValue& v) { c.segment.enabled = v.flag; }},
    {"segment.merge_scale", KeyType::Real, "100", 0, 100000, 0, "", "log intensity x px",
     "Two regions merge across a boundary whose reflectance step is at most the strongest one inside either plus "
     "this over its size in pixels (larger: fewer, larger regions).",
     [](Config& c, const ConfigValue& v) { c.segment.merge_scale = v.number; }},
    {"segment.fine_merge_scale", KeyType::Real, "20", 0, 100000, 0, "", "log intensity x px",
     "The same for the fine map, which the diffusion keeps to: smaller, so that its regions keep the borders of "
     "objects that the map at merge_scale (the texture step's) lets go.",
     [](Config& c, const ConfigValue& v) { c.segment.fine_merge_scale = v.number; }},
    {"segment.max_regions", KeyType::Integer, "256", 1, 65535, 0, "", "",
     "Most regions in the region map (while there are more, the smallest join their neighbours).",
     [](Config& c, const ConfigValue& v) { c.segment.max_regions = static_cast<int>(v.number); }},
    {"segment.min_region_fraction", KeyType::Real, "0.0005", 0, 1, 0, "", "",
     "Smallest region, as a share of the image; smaller ones join the neighbour across their weakest boundary.",
     [](Config& c, const ConfigValue& v) { c.segment.min_region_fraction = v.number; }},
    {"segment.min_width_px", KeyType::Real, "6", 0, 1000, 0, "", "px",
     "Regions narrower than this (from their area and perimeter) join the neighbour across their weakest boundary: the "
     "strips an antialiased or blurred boundary leaves between its two sides.",
     [](Config& c, const ConfigValue& v) { c.segment.min_width_px = v.number; }},
    {"segment.chroma_weight", KeyType::Real, "1", 0, 100, 0, "", "log intensity",
     "A boundary's change of mean chromaticity |dr| + |dg| (r, g = R, G over R + G + B) counts this much "
     "log-intensity step: a change of colour at equal brightness is a boundary too.",
     [](Config& c, const ConfigValue& v) { c.segment.chroma_weight = v.number; }},
    {"texture.soft.homogeneity_min", KeyType::Real, "0.99", 0, 1, 0, "", "",
     "Soft threshold: a region's co-occurrence homogeneity (H) above this (seed 000).",
     [](Config& c, const ConfigValue& v) { c.texture.soft[0] = v.number; }},
    {"texture.soft_weight.homogeneity", KeyType::Real, "1", 0, 10, 0, "", "",
     "Score when the soft homogeneity threshold is met (seed 000).",
     [](Config& c, const ConfigValue& v) { c.texture.soft_weight[0] = v.number; }},
    {"texture.hard.homogeneity_min", KeyType::Real, "0.96", 0, 1, 0, "", "",
     "Hard threshold: homogeneity (H) above this scores the hard weight when the soft one is missed (seed 000).",
     [](Config& c, const ConfigValue& v) { c.texture.hard[0] = v.number; }},
    {"texture.hard_weight.homogeneity", KeyType::Real, "0.8", 0, 10, 0, "", "",
     "Score when only the hard homogeneity threshold is met (seed 000).",
     [](Config& c, const ConfigValue& v) { c.texture.hard_weight[0] = v.number; }},
    {"texture.soft.contrast_max", KeyType::Real, "0.0275", 0, 100, 0, "", "",
     "Soft threshold: a region's co-occurrence contrast (C) below this (seed 000).",
     [](Config& c, const ConfigValue& v) { c.texture.soft[1] = v.number; }},
    {"texture.soft_weight.contrast", KeyType::Real, "1", 0, 10, 0, "", "",
     "Score when the soft contrast threshold is met (seed 000).",
     [](Config& c, const ConfigValue& v) { c.texture.soft_weight[1] = v.number; }},
    {"texture.hard.contrast_max", KeyType::Real, "0.0475", 0, 100, 0, "", "",
     "Hard threshold: contrast (C) below this scores the hard weight when the soft one is missed (seed 000).",
     [](Config& c, const ConfigValue& v) { c.texture.hard[1] = v.number; }},
    {"texture.hard_weight.contrast", KeyType::Real, "0.7", 0, 10, 0, "", "",
     "Score when only the hard contrast threshold is met (seed 000).",
     [](Config& c, const ConfigValue& v) { c.texture.hard_weight[1] = v.number; }},
    {"texture.soft.correlation_min", KeyType::Real, "0.9", -1, 1, 0, "", "",
     "Soft threshold: a region's co-occurrence correlation (R) above this (seed 000).",
     [](Config& c, const ConfigValue& v) { c.texture.soft[2] = v.number; }},
    {"texture.soft_weight.correlation", KeyType::Real, "0.9", 0, 10, 0, "", "",
     "Score when the soft correlation threshold is met (seed 000).",
     [](Config& c, const ConfigValue& v) { c.texture.soft_weight[2] = v.number; }},
    {"texture.hard.correlation_min", KeyType::Real, "0.85", -1, 1, 0, "", "",
     "Hard threshold: correlation (R) above this scores the hard weight when the soft one is missed (seed 000).",
     [](Config& c, const ConfigValue& v) { c.texture.hard[2] = v.number; }},
    {"texture.hard_weight.correlation", KeyType::Real, "0.6", 0, 10, 0, "", "",
     "Score when only the hard correlation threshold is met (seed 000).",
     [](Config& c, const ConfigValue& v) { c.texture.hard_weight[2] = v.number; }},
    {"texture.soft.energy_min", KeyType::Real, "0.6", 0, 1, 0, "", "",
     "Soft threshold: a region's co-occurrence energy (U) above this (seed 000).",
     [](Config& c, const ConfigValue& v) { c.texture.soft[3] = v.number; }},
    {"texture.soft_weight.energy", KeyType::Real, "0.3", 0, 10, 0, "", "",
     "Score when the soft energy threshold is met (seed 000).",
     [](Config& c, const ConfigValue& v) { c.texture.soft_weight[3] = v.number; }},
    {"texture.hard.energy_min", KeyType::Real, "0.3", 0, 1, 0, "", "",
     "Hard threshold: energy (U) above this scores the hard weight when the soft one is missed (seed 000).",
     [](Config& c, const ConfigValue& v) { c.texture.hard[3] = v.number; }},
    {"texture.hard_weight.energy", KeyType::Real, "0.1", 0, 10, 0, "", "",
     "Score when only the hard energy threshold is met (seed 000).",
     [](Config& c, const ConfigValue& v) { c.texture.hard_weight[3] = v.number; }},
    {"texture.soft.entropy_max", KeyType::Real, "5.5", 0, 20, 0, "", "",
     "Soft threshold: a region's co-occurrence entropy (E) below this (seed 000).",
     [](Config& c, const ConfigValue& v) { c.texture.soft[4] = v.number; }},
    {"texture.soft_weight.entropy", KeyType::Real, "0.8", 0, 10, 0, "", "",
     "Score when the soft entropy threshold is met (seed 000).",
     [](Config& c, const ConfigValue& v) { c.texture.soft_weight[4] = v.number; }},
    {"texture.hard.entropy_max", KeyType::Real, "7", 0, 20, 0, "", "",
     "Hard threshold: entropy (E) below this scores the hard weight when the soft one is missed (seed 000).",
     [](Config& c, const ConfigValue& v) { c.texture.hard[4] = v.number; }},
    {"texture.hard_weight.entropy", KeyType::Real, "0.5", 0, 10, 0, "", "",
     "Score when only the hard entropy threshold is met (seed 000).",
     [](Config& c, const ConfigValue& v) { c.texture.hard_weight[4] = v.number; }},
    {"texture.score_threshold", KeyType::Real, "3", 0, 10, 0, "", "",
     "A region is wall-like when its texture score exceeds this (seed 000: 3.0 of 4.0).",
     [](Config& c, const ConfigValue& v) { c.texture.score_threshold = v.number; }},
    {"texture.min_span_fraction", KeyType::Real, "0.06666666667", 0, 1, 0, "", "",
     "A wall-like region spans more than this share of the image (seed 000: Iw * Ih / 15).",
     [](Config& c, const ConfigValue& v) { c.texture.min_span_fraction = v.number; }},
    {"texture.min_mean_grey", KeyType::Real, "100", 0, 255, 0, "", "grey levels",
     "A wall-like region's mean grey level is above this (seed 000: 100 / 255).",
     [](Config& c, const ConfigValue& v) { c.texture.min_mean_grey = v.number; }},
    {"texture.normalise_exposure", KeyType::Boolean, "true", 0, 0, 0, "", "",
     "Judge the grey-level test as if the image's median grey were 128, as an auto-exposed camera (the seed's) "
     "delivers it: a dimly lit room's walls are not all below 100; false = the absolute 100 / 255.",
     [](Config& c, const ConfigValue& v) { c.texture.normalise_exposure = v.flag; }},
    {"texture.levels", KeyType::Integer, "8", 2, 64, 0, "", "",
     "Grey levels of the co-occurrence matrix (8, as MATLAB's graycomatrix, which the seed's thresholds fit).",
     [](Config& c, const ConfigValue& v) { c.texture.levels = static_cast<int>(v.number); }},

    {"regions.depth_jump_px", KeyType::Real, "1", 0.0625, 64, 0, "", "px",
     "Region map for the diffusion (until the 2D segmentation): a disparity step larger than this between "
     "valid neighbours is a region border.",
     [](Config& c, const ConfigValue& v) { c.regions.depth_jump_px = v.number; }},
    {"regions.gradient_threshold", KeyType::Integer, "100", 1, 2041, 0, "", "grey levels",
     "Region map for the diffusion: pixels whose 3x3 Sobel |Gx| + |Gy| (0..2040) reaches this are region "
     "borders (2041 = depth edges only).",
     [](Config& c, const ConfigValue& v) { c.regions.gradient_threshold = static_cast<int>(v.number); }},

    {"diffusion.enabled", KeyType::Boolean, "true", 0, 0, 0, "", "",
     "Run the piecewise isotropic diffusion (seed 000): the filtered disparity made dense inside regions.",
     [](Config& c, const ConfigValue& v) { c.diffusion.enabled = v.flag; }},
    {"diffusion.mode", KeyType::Choice, "estimation", 0, 0, 0, "estimation|filtering", "",
     "estimation: known disparities stay as they are, holes are filled; filtering: known ones are smoothed too "
     "(seed 000's two modes).",
     [](Config& c, const ConfigValue& v) { c.diffusion.mode = v.text; }},
    {"diffusion.data_weight", KeyType::Real, "1", 0.001, 1000, 0, "", "",
     "Filtering mode: weight of a known disparity against its 4 neighbours (each weight 1).",
     [](Config& c, const ConfigValue& v) { c.diffusion.data_weight = v.number; }},
    {"diffusion.abs_err_tol_px", KeyType::Real, "0.01", 1e-6, 10, 0, "", "px",
     "Converged when the largest residual |A u - B| / diag is below this (seed 000: AbsErrTol; its solver "
     "comparison converges to 0.01).",
     [](Config& c, const ConfigValue& v) { c.diffusion.abs_err_tol_px = v.number; }},
    {"diffusion.max_iterations", KeyType::Integer, "500", 1, 100000, 0, "", "",
     "Most passes over the blocks per multigrid level (seed 000: MaxItr); a frame that hits it reports "
     "converged: false.",
     [](Config& c, const ConfigValue& v) { c.diffusion.max_iterations = static_cast<int>(v.number); }},
    {"diffusion.levels", KeyType::Integer, "4", 1, 8, 0, "", "",
     "Multigrid levels (1 = none); each halves the size, the coarsest is at least two blocks wide.",
     [](Config& c, const ConfigValue& v) { c.diffusion.levels = static_cast<int>(v.number); }},
    {"diffusion.block_px", KeyType::Integer, "16", 4, 256, 0, "", "px",
     "Side of the blocks the image is solved in (the working set of one block visit).",
     [](Config& c, const ConfigValue& v) { c.diffusion.block_px = static_cast<int>(v.number); }},
    {"diffusion.coarse_tolerance_factor", KeyType::Real, "2", 1, 100, 0, "", "",
     "Multigrid level k (0 = finest) is solved to abs_err_tol_px times this to the k (a coarse level only "
     "starts the next).",
     [](Config& c, const ConfigValue& v) { c.diffusion.coarse_tolerance_factor = v.number; }},
    {"diffusion.visit_change_factor", KeyType::Real, "3", 0.1, 100, 0, "", "",
     "A block is visited again while a visit moves it, or a neighbour's border, by more than this times "
     "the level's tolerance; convergence is still decided by the exact residual (this only orders the work).",
     [](Config& c, const ConfigValue& v) { c.diffusion.visit_change_factor = v.number; }},
    {"diffusion.column_visits", KeyType::Integer, "2", 0, 16, 0, "", "",
     "After each full visit of a block (its rows, then its columns) this many visits solve its columns only "
     "(half the work; 0 = every visit full).",
     [](Config& c, const ConfigValue& v) { c.diffusion.column_visits = static_cast<int>(v.number); }},
    {"diffusion.min_disparity_px", KeyType::Real, "1", 0, 64, 0, "", "px",
     "Filtered disparities under this are no sample (the matcher's search floor: disparity 0 never wins, so "
     "under 1 px its sub-pixel fit leans on a value it cannot confirm; such depths lie beyond fx * baseline / 1 px). "
     "Every dense value is a mean of samples, so none is under it either.",
     [](Config& c, const ConfigValue& v) { c.diffusion.min_disparity_px = v.number; }},
    {"diffusion.support_radius_px", KeyType::Real, "32", 1, 1000, 0, "", "px",
     "Dense confidence (depth_confidence.png): a diffused pixel farther than this from the nearest sample of its "
     "region (along the region) is guessed, confidence 0; nearer ones fall from 254 next to a sample to 1 at this "
     "distance (255 = a sample).",
     [](Config& c, const ConfigValue& v) { c.diffusion.support_radius_px = v.number; }},
    {"diffusion.support_change_px", KeyType::Real, "1", 0.0625, 64, 0, "", "px",
     "Dense confidence: a diffused pixel whose disparity differs from that nearest sample's by more than this "
     "is guessed too (the solve carried it across a step the region map would call a depth edge, as "
     "regions.depth_jump_px); smaller differences lower the confidence in proportion.",
     [](Config& c, const ConfigValue& v) { c.diffusion.support_change_px = v.number; }},

    {"link.path", KeyType::Text, "\"\"", 0, 0, 0, "", "",
     "Where the descriptor link goes: a tty (serial port), a pty, a FIFO or a regular file; empty = no link "
     "(--link PATH overrides).",
     [](Config& c, const ConfigValue& v) { c.link.path = v.text; }},
    {"link.baud", KeyType::Integer, "115200", 9600, 3000000, 0, "", "baud",
     "Serial ports: the line rate (8N1, raw); one of the standard rates.",
     [](Config& c, const ConfigValue& v) { c.link.baud = static_cast<int>(v.number); }},
    {"link.queue_bytes", KeyType::Integer, "8192", 2048, 1048576, 0, "", "bytes",
     "Frames waiting for a slow reader; a frame that does not fit is dropped and counted (writes never block).",
     [](Config& c, const ConfigValue& v) { c.link.queue_bytes = static_cast<int>(v.number); }},
    {"link.status_every_frames", KeyType::Integer, "10", 0, 100000, 0, "", "frames",
     "A Status message after every this many frames (0 = only at the end of a run).",
     [](Config& c, const ConfigValue& v) { c.link.status_every_frames = static_cast<int>(v.number); }},
    {"link.reopen_backoff_ms", KeyType::Integer, "200", 1, 60000, 0, "", "ms",
     "After EIO, EPIPE or a hang-up (or a FIFO without a reader) the link is reopened after this, doubling "
     "up to 5 s.",
     [](Config& c, const ConfigValue& v) { c.link.reopen_backoff_ms = static_cast<int>(v.number); }},

    {"memory.arena_mb", KeyType::Integer, "128", 1, 4096, 0, "", "MiB",
     "Memory the pipeline's stages take their buffers from at start-up; too little fails start-up.",
     [](Config& c, const ConfigValue& v) { c.memory.arena_mb = static_cast<int>(v.number); }},

    {"telemetry.warmup_frames", KeyType::Integer, "3", 0, 1000, 0, "", "frames",
     "Frames at the start excluded from the steady-state heap-allocation figure.",
     [](Config& c, const ConfigValue& v) { c.telemetry.warmup_frames = static_cast<int>(v.number); }},
};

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

std::string format_number(double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.10g", v);
    return buf;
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
    for (const auto& k : kSchema)
        if (k.path == path) return &k;
    return nullptr;
}

[[noreturn]] void unknown_key(const std::string& origin, const std::string& path) {
    const ConfigKey* best = nullptr;
    std::size_t best_d = 1000;
    for (const auto& k : kSchema) {
        const std::size_t d = edit_distance(path, k.path);
        if (d < best_d) {
            best_d = d;
            best = &k;
        }
    }
    std::string hint = best != nullptr && best_d <= 3 ? " (did you mean '" + std::string(best->path) + "'?)" : "";
    throw ConfigError(origin + ": unknown key '" + path + "'" + hint);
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
        throw ConfigError(origin + ": key '" + std::string(k.path) + "': value '" + text + "' " + why + " (expected " +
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
            if (k.type == KeyType::Integer && k.multiple_of > 0 &&
                static_cast<long long>(d) % k.multiple_of != 0)
                bad("is not a multiple of " + std::to_string(k.multiple_of));
            if (k.type == KeyType::Integer && k.odd && static_cast<long long>(d) % 2 == 0) bad("is not odd");
            v.number = d;
            break;
        }
        case KeyType::Boolean:
            if (text == "true") v.flag = true;
            else if (text == "false") v.flag = false;
            else bad("is not a boolean");
            break;
        case KeyType::Text: v.text = text; break;
        case KeyType::Choice: {
            bool found = false;
            std::string_view rest = k.choices;
            while (!rest.empty()) {
                const auto bar = rest.find('|');
                if (rest.substr(0, bar) == text) found = true;
                rest = bar == std::string_view::npos ? std::string_view{} : rest.substr(bar + 1);
            }
            if (!found) bad("is not a known choice");
            v.text = text;
            break;
        }
    }
    return v;
}

std::string default_text(const ConfigKey& k) {
    std::string d(k.default_value);
    if (d == "\"\"") return "";
    return d;
}

// Components of the deepest schema key ("texture.soft.contrast_max": 3). flatten goes no deeper: a map
// there is a value, refused by its path, so that an alias that contains itself cannot recurse forever.
std::size_t deepest_key() {
    std::size_t most = 0;
    for (const auto& k : kSchema)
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

std::span<const ConfigKey> config_schema() { return kSchema; }

ConfigStore::ConfigStore() {
    for (const auto& k : kSchema) {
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
            throw ConfigError(path + ":" + std::to_string(line) + ": key '" + key_path + "' given twice (first at line " +
                              std::to_string(it->second) + ")");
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
    for (const auto& k : kSchema) k.apply(c, parse_value(k, text_.at(std::string(k.path)), "config"));
    return c;
}

std::string ConfigStore::to_yaml() const {
    std::ostringstream out;
    out << "# roomsense configuration: every key with its unit, range and default.\n"
           "# Written by 'roomsense --print-config'; config/default.yaml is this output with the defaults.\n";
    std::string section;
    for (const auto& k : kSchema) {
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
