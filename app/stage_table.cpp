#include "app/stage_table.hpp"

#include "algo/dense/diffuse_stage.hpp"
#include "algo/depth/depth_stage.hpp"
#include "algo/depth/filter_stage.hpp"
#include "algo/depth/rectify_stage.hpp"
#include "algo/depth/stereo_stage.hpp"
#include "algo/geometry/edges_stage.hpp"
#include "algo/geometry/planes_stage.hpp"
#include "algo/image/reflectance_stage.hpp"
#include "algo/image/segment_stage.hpp"
#include "algo/image/texture_stage.hpp"
#include "algo/room/doors_stage.hpp"
#include "algo/room/function_stage.hpp"
#include "algo/room/fuse_stage.hpp"
#include "algo/room/room_stage.hpp"

namespace roomsense::app {
namespace {

using algo::Arena;
using algo::StageSetup;

// A stage built from its config section(s), the setup and the arena.
template <class S, auto... Sections>
std::unique_ptr<algo::Stage> make([[maybe_unused]] const Config& c, StageSetup& setup, Arena& arena) {
    return std::make_unique<S>(c.*Sections..., setup, arena);
}

bool filter_stage(const Config& c) { return c.filter.enabled; }
bool colour_stages(const Config& c) { return c.segment.enabled; }  // reflectance, segment and texture together
bool diffuse_stage(const Config& c) { return c.diffusion.enabled; }
bool fuse_stage(const Config& c) { return c.fuse.enabled; }
bool without_filter(const algo::Degradation& d) { return d.without_filter; }
bool without_segmentation(const algo::Degradation& d) { return d.without_segmentation; }

// clang-format off
const StageEntry kStages[] = {
    // budget_us: about 1.5x the stage's p50 on EuRoC's 752x480 frames (docs/results.md), so that together
    // they are about the default budget_ms of 100 ms.
    // name          wire value in Status                  budget_us  runs when      shed when              built by
    {"acquire",      roomsense_v1_Stage_STAGE_ACQUIRE,     0,         nullptr,       nullptr,               nullptr},
    {"rectify",      roomsense_v1_Stage_STAGE_RECTIFY,     3500,      nullptr,       nullptr,               make<algo::RectifyStage, &Config::rectify>},
    {"stereo",       roomsense_v1_Stage_STAGE_STEREO,      33000,     nullptr,       nullptr,               make<algo::StereoStage, &Config::stereo>},
    {"filter",       roomsense_v1_Stage_STAGE_FILTER,      21000,     filter_stage,  without_filter,        make<algo::FilterStage, &Config::filter>},
    {"depth",        roomsense_v1_Stage_STAGE_UNSPECIFIED, 1000,      nullptr,       nullptr,               make<algo::DepthStage>},
    {"reflectance",  roomsense_v1_Stage_STAGE_REFLECTANCE, 4500,      colour_stages, without_segmentation,  make<algo::ReflectanceStage, &Config::reflectance>},
    {"segment",      roomsense_v1_Stage_STAGE_SEGMENT,     12000,     colour_stages, without_segmentation,  make<algo::SegmentStage, &Config::segment>},
    {"texture",      roomsense_v1_Stage_STAGE_TEXTURE,     2000,      colour_stages, without_segmentation,  make<algo::TextureStage, &Config::texture>},
    {"diffuse",      roomsense_v1_Stage_STAGE_DIFFUSE,     21000,     diffuse_stage, nullptr,               make<algo::DiffuseStage, &Config::regions, &Config::diffusion>},
    {"edges",        roomsense_v1_Stage_STAGE_EDGES,       3000,      nullptr,       nullptr,               make<algo::EdgesStage, &Config::edges>},
    {"planes",       roomsense_v1_Stage_STAGE_PLANES,      3000,      nullptr,       nullptr,               make<algo::PlanesStage, &Config::planes>},
    {"room",         roomsense_v1_Stage_STAGE_ROOM,        3000,      nullptr,       nullptr,               make<algo::RoomStage, &Config::room>},
    {"doors",        roomsense_v1_Stage_STAGE_DOORS,       3000,      nullptr,       nullptr,               make<algo::DoorsStage, &Config::room, &Config::doors>},
    {"fuse",         roomsense_v1_Stage_STAGE_FUSE,        1000,      fuse_stage,    nullptr,               make<algo::FuseStage, &Config::fuse, &Config::function>},
    {"function",     roomsense_v1_Stage_STAGE_FUNCTION,    1000,      nullptr,       nullptr,               make<algo::FunctionStage, &Config::function>},
    {"emit",         roomsense_v1_Stage_STAGE_EMIT,        1000,      nullptr,       nullptr,               nullptr},
    {"total",        roomsense_v1_Stage_STAGE_TOTAL,       0,         nullptr,       nullptr,               nullptr},
};
// clang-format on
static_assert(std::size(kStages) <= kMaxStages);

}  // namespace

std::span<const StageEntry> stage_table() { return kStages; }

std::size_t stage_index(std::string_view name) {
    for (std::size_t i = 0; i < std::size(kStages); ++i)
        if (name == kStages[i].name) return i;
    return std::size(kStages);
}

}  // namespace roomsense::app
