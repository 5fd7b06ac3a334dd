// Ray casting against a Scene: the room shell with its openings, adjoining spaces and boxes.
// Everything is analytic (planes and slabs), so depth and labels are exact.
#pragma once

#include "hal/source/sim/scene.hpp"

#include <limits>

namespace roomsense::hal::sim {

struct Hit {
    double t = std::numeric_limits<double>::infinity();  // along the (unnormalised) direction
    V3 point, normal;                                    // normal faces the ray's origin
    double u = 0, v = 0;                                 // texture coordinates on the surface, metres
    const Surface* surface = nullptr;
    int space = 0;     // whose lights shine here
    int opening = -1;  // the opening the ray went through to get here, or -1
    int box = -1;      // the box hit, or -1 for the shell
};

class RayCaster {
public:
    explicit RayCaster(const Scene& scene);

    // Nearest surface along origin + t * dir, t > 0. The origin must be inside the room.
    Hit cast(const V3& origin, const V3& dir) const;
    // True when a box (not a lamp shade) lies strictly between `from` and `to`.
    bool occluded(const V3& from, const V3& to) const;

private:
    bool hit_box(const Box& b, const V3& o, const V3& d, double t_max, Hit& h) const;
    void hit_shell(const V3& o, const V3& d, Hit& h) const;
    void hit_space_from_inside(int space, const V3& o, const V3& d, int opening, Hit& h) const;

    const Scene& scene_;
    std::vector<int> space_opening_;              // the opening each space is seen through
    std::vector<std::vector<int>> object_boxes_;  // boxes of each object, culled by its bounds
    std::vector<int> loose_boxes_;                // boxes of no object
};

}  // namespace roomsense::hal::sim
