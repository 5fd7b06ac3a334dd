// What the room is for: seed 000's "Room Functionality Hypothesis" ("based on area, number of doorways,
// number and size of open boundaries and topology"), as a small ordered rule table over the room's
// evidence (RoomEvidence: its extent along each Manhattan axis, measured or a lower bound, its doors and
// open boundaries). The first rule that holds gives the type and a confidence; none, or a confidence
// under type_conf_min, is "unknown". Also the seed's "label assignment to areas beyond doorways": a
// guess for the space seen through each open doorway or boundary. Pure computation, no allocation.
#pragma once

#include "algo/core/keys.hpp"
#include "algo/room/doors.hpp"
#include "algo/room/room_model.hpp"

#include <cstdint>

namespace roomsense::algo {

struct FunctionConfig {
    double corridor_width_min_m = 0.8;
    double corridor_width_max_m = 2.0;
    double corridor_length_ratio_min = 2.0;
    double hall_area_min_m2 = 20;
    double hall_doors_area_min_m2 = 12;
    double dining_boundary_min_m = 1.8;
    double bathroom_area_max_m2 = 7;
    double bathroom_depth_max_m = 2.6;
    double beyond_depth_min_m = 1.0;
    double reach_quantile = 0.98;
    double type_conf_min = 0.3;
    bool rule_corridor = true, rule_hall = true, rule_boundary = true, rule_single_door = true, rule_small_room = true;
};

template <class V>
void describe(FunctionConfig& c, V& v) {
    v("corridor_width_max_m", c.corridor_width_max_m, Range{.min = 0, .max = 10}, "m",
      "Corridor rule (seed 000: parallel walls a short distance apart): both walls of an axis seen at most this far "
      "apart.");
    v("corridor_width_min_m", c.corridor_width_min_m, Range{.min = 0, .max = 10}, "m",
      "Corridor rule: and at least this far apart (a passage a robot drives through; narrower walls are clutter "
      "taken for walls).");
    v("corridor_length_ratio_min", c.corridor_length_ratio_min, Range{.min = 1, .max = 20}, "",
      "Corridor rule: the other axis reaches at least this many times the corridor's width (seen, or a lower bound).");
    v("hall_area_min_m2", c.hall_area_min_m2, Range{.min = 0, .max = 1000}, "m2",
      "Hall rule (seed 000: large areas): a floor area (or its lower bound) of at least this is a hall or living area.");
    v("hall_doors_area_min_m2", c.hall_doors_area_min_m2, Range{.min = 0, .max = 1000}, "m2",
      "Hall rule (seed 000: large areas with more than one door): with two or more doorways, this area is enough.");
    v("dining_boundary_min_m", c.dining_boundary_min_m, Range{.min = 0, .max = 20}, "m",
      "Boundary rule (seed 000: kitchen or dining by the size of the open boundary to the hall): an open boundary "
      "at least this wide is a dining area's, a narrower one a kitchen's.");
    v("bathroom_area_max_m2", c.bathroom_area_max_m2, Range{.min = 0, .max = 1000}, "m2",
      "Single-door rule (seed 000: bedroom or bath by area and depth): a room of at most this area is a bathroom.");
    v("bathroom_depth_max_m", c.bathroom_depth_max_m, Range{.min = 0, .max = 100}, "m",
      "Single-door rule: a room whose shorter axis is at most this is a bathroom; also the space seen through a "
      "doorway that ends within this is a bathroom, a deeper one a bedroom.");
    v("beyond_depth_min_m", c.beyond_depth_min_m, Range{.min = 0, .max = 100}, "m",
      "The space seen through a doorway is guessed only where the view reaches at least this far behind the wall "
      "(less: the view is cut by the leaf or the reveal, too thin to say).");
    v("reach_quantile", c.reach_quantile, Range{.min = 0.5, .max = 1}, "",
      "Where no wall is seen in a direction, the room reaches at least this quantile of its measured points' "
      "distances that way (a lower bound; the top is left to stray depth).");
    v("type_conf_min", c.type_conf_min, Range{.min = 0, .max = 1}, "",
      "Evidence too thin: a type whose rule's confidence is under this is reported as unknown.");
    v("rule_corridor", c.rule_corridor, "The corridor rule is asked (off: to measure what it contributes).");
    v("rule_hall", c.rule_hall, "The hall rules are asked.");
    v("rule_boundary", c.rule_boundary, "The open-boundary rule (kitchen or dining) is asked.");
    v("rule_single_door", c.rule_single_door, "The single-doorway rule (bedroom or bathroom) is asked.");
    v("rule_small_room", c.rule_small_room,
      "A room closed on both axes and no larger than a bathroom is one, without a door seen.");
}

enum class RoomType : std::uint8_t { unknown, hall, corridor, kitchen, dining, bedroom, bathroom };
const char* room_type_name(RoomType type);  // CONTRACT's vocabulary

enum class FunctionRule : std::uint8_t { none, corridor, hall_area, hall_doors, boundary, single_door, small_room };
const char* function_rule_name(FunctionRule rule);

// What the rules read. Axis a is the room's Manhattan directions a and a + 2.
struct RoomEvidence {
    double reach_m[4] = {};   // the camera to the room's side along -directions[k]: the wall's distance, or a lower bound
    bool wall_seen[4] = {};   // reach_m[k] is a wall's distance
    double extent_m[2] = {};  // reach along both directions of the axis
    bool extent_closed[2] = {};
    double area_m2 = 0;       // extent_m[0] x extent_m[1]; a lower bound unless both axes are closed
    double height_m = -1;     // floor to ceiling, < 0: not both seen
    int open_doors = 0, closed_doors = 0, boundaries = 0;
    double boundary_width_max_m = 0;
    bool floor_seen = false;
    int walls_seen = 0;
};

struct RoomFunction {
    RoomType type = RoomType::unknown;   // unknown when the confidence is under type_conf_min
    double confidence = 0;               // 0..1
    FunctionRule rule = FunctionRule::none;
    RoomType guess = RoomType::unknown;  // the rule's type, however thin its evidence
};

// The room's evidence from its model and doors, with `reach_lower_m[k]` the lower bound of each direction
// where no wall is seen (from the measured points: FunctionGatherer below).
RoomEvidence room_evidence(const RoomModel& room, const DoorList& doors, const double reach_lower_m[4]);

RoomFunction classify_room(const RoomEvidence& e, const FunctionConfig& cfg);

// The space seen through an opening: the room here, the opening, and how deep behind the wall's plane the
// space it shows reaches (m, < 0: nothing measured through it).
RoomFunction guess_beyond(RoomType here, const Door& opening, double beyond_depth_m, const FunctionConfig& cfg);

// The measured points' reach along the room's directions, and each opening's depth behind its wall.
// Fixed histograms (2 cm bins to 20 m); no allocation after construction.
class FunctionGatherer {
public:
    // Per direction k where no wall is seen: the reach_quantile of -directions[k].X over the pixels of the
    // room (labels wall, floor, ceiling, closed door, clutter) with a measured depth.
    void reach(const RoomModel& room, const RectifiedGeometry& g, const cv::Mat& depth_mm, const cv::Mat& labels,
               double quantile, double out_m[4]);
    // The reach_quantile of the distance behind the wall's plane of the pixels seen through `opening`
    // (label 4 inside its box), or -1 when fewer than a few were measured.
    double beyond_depth(const RoomModel& room, const Door& opening, const RectifiedGeometry& g, const cv::Mat& depth_mm,
                        const cv::Mat& labels, double quantile);

private:
    static constexpr int kBins = 1000;
    static constexpr double kBinM = 0.02;
    int histogram_[4][kBins] = {};
    double quantile_of(const int* histogram, int total, double q) const;
};

}  // namespace roomsense::algo
