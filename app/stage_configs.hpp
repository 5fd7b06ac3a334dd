// The algo/ stages' configurations from the app config (one place, shared by the pipeline, the
// bench and the evaluation tools).
#pragma once

#include "algo/diffusion.hpp"
#include "algo/edge_regions.hpp"
#include "algo/hysteresis_filter.hpp"
#include "algo/reflectance.hpp"
#include "algo/segmenter.hpp"
#include "algo/texture.hpp"
#include "algo/stereo_matcher.hpp"
#include "app/config.hpp"

namespace roomsense::app {

algo::StereoMatcherConfig matcher_config(const Config& cfg);
algo::HysteresisConfig filter_config(const Config& cfg);
algo::EdgeRegionsConfig edge_regions_config(const Config& cfg);
algo::DiffusionConfig diffusion_config(const Config& cfg);
algo::ReflectanceConfig reflectance_config(const Config& cfg);
algo::SegmenterConfig segmenter_config(const Config& cfg);
algo::TextureConfig texture_config(const Config& cfg);

}  // namespace roomsense::app
