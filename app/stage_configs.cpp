#include "app/stage_configs.hpp"

namespace roomsense::app {

algo::StereoMatcherConfig matcher_config(const Config& cfg) {
    algo::StereoMatcherConfig m;
    m.algorithm = cfg.stereo.algorithm;
    m.num_disparities = cfg.stereo.num_disparities;
    m.block_size = cfg.stereo.block_size;
    m.uniqueness_ratio = cfg.stereo.uniqueness_ratio;
    m.texture_threshold = cfg.stereo.texture_threshold;
    m.speckle_window = cfg.stereo.speckle_window_px;
    m.speckle_range = cfg.stereo.speckle_range_px;
    m.left_right_check = cfg.stereo.left_right_check;
    m.left_right_max_diff_px = cfg.stereo.left_right_max_diff_px;
    m.discontinuity_guard_px = cfg.stereo.discontinuity_guard_px;
    m.discontinuity_jump_px = cfg.stereo.discontinuity_jump_px;
    m.discontinuity_reach_px = cfg.stereo.discontinuity_reach_px;
    m.confident_texture = cfg.stereo.confident_texture;
    return m;
}

algo::HysteresisConfig filter_config(const Config& cfg) {
    algo::HysteresisConfig h;
    h.core_block_px = cfg.filter.core_block_px;
    h.macro_block_px = cfg.filter.macro_block_px;
    h.macro_threshold = cfg.filter.macro_threshold;
    h.core_threshold = cfg.filter.core_threshold;
    h.neighbour_limit_px = cfg.filter.neighbour_limit_px;
    h.min_region_fraction = cfg.filter.min_region_fraction;
    h.high_confidence = cfg.filter.high_confidence;
    h.max_iterations = cfg.filter.max_iterations;
    h.convergence_fraction = cfg.filter.convergence_fraction;
    h.reconstruct = cfg.filter.reconstruct;
    return h;
}

algo::EdgeRegionsConfig edge_regions_config(const Config& cfg) {
    algo::EdgeRegionsConfig r;
    r.depth_jump_px = cfg.regions.depth_jump_px;
    r.gradient_threshold = cfg.regions.gradient_threshold;
    return r;
}

algo::DiffusionConfig diffusion_config(const Config& cfg) {
    algo::DiffusionConfig d;
    d.filtering = cfg.diffusion.mode == "filtering";
    d.data_weight = cfg.diffusion.data_weight;
    d.abs_err_tol_px = cfg.diffusion.abs_err_tol_px;
    d.max_iterations = cfg.diffusion.max_iterations;
    d.levels = cfg.diffusion.levels;
    d.block_px = cfg.diffusion.block_px;
    d.coarse_tolerance_factor = cfg.diffusion.coarse_tolerance_factor;
    d.visit_change_factor = cfg.diffusion.visit_change_factor;
    d.column_visits = cfg.diffusion.column_visits;
    d.min_disparity_px = cfg.diffusion.min_disparity_px;
    d.support_radius_px = cfg.diffusion.support_radius_px;
    d.support_change_px = cfg.diffusion.support_change_px;
    return d;
}

algo::ReflectanceConfig reflectance_config(const Config& cfg) {
    algo::ReflectanceConfig r;
    r.bilateral = cfg.reflectance.bilateral;
    r.bilateral_sigma_grey = cfg.reflectance.bilateral_sigma_grey;
    r.chroma_threshold = cfg.reflectance.chroma_threshold;
    r.shading_max_step = cfg.reflectance.shading_max_step;
    r.reflectance_only = cfg.reflectance.reflectance_only;
    return r;
}

algo::SegmenterConfig segmenter_config(const Config& cfg) {
    algo::SegmenterConfig s;
    s.merge_scale = cfg.segment.merge_scale;
    s.fine_merge_scale = cfg.segment.fine_merge_scale;
    s.min_width_px = cfg.segment.min_width_px;
    s.chroma_weight = cfg.segment.chroma_weight;
    s.max_regions = cfg.segment.max_regions;
    s.min_region_fraction = cfg.segment.min_region_fraction;
    return s;
}

algo::TextureConfig texture_config(const Config& cfg) {
    const auto& t = cfg.texture;
    algo::TextureConfig c;
    c.soft = {t.soft[0], t.soft[1], t.soft[2], t.soft[3], t.soft[4]};
    c.soft_weight = {t.soft_weight[0], t.soft_weight[1], t.soft_weight[2], t.soft_weight[3], t.soft_weight[4]};
    c.hard = {t.hard[0], t.hard[1], t.hard[2], t.hard[3], t.hard[4]};
    c.hard_weight = {t.hard_weight[0], t.hard_weight[1], t.hard_weight[2], t.hard_weight[3], t.hard_weight[4]};
    c.score_threshold = t.score_threshold;
    c.min_span_fraction = t.min_span_fraction;
    c.min_mean_grey = t.min_mean_grey;
    c.levels = t.levels;
    c.normalise_exposure = t.normalise_exposure;
    return c;
}

}  // namespace roomsense::app
