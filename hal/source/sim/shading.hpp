// Procedural materials of the simulated rooms: albedo (and emission) at a surface point, from the
// surface's own coordinates in metres. The hard cases of seed 000 are here on purpose: matte paint
// with almost no texture, glossy floors, dark rugs, door-like wardrobe panels.
#pragma once

#include "hal/source/sim/scene.hpp"

namespace roomsense::hal::sim {

// Linear-RGB albedo of `s` at (u, v).
V3 albedo(const Surface& s, double u, double v);

// Light a surface sends by itself (lamp shades, the outdoor backdrop through glass); 0 for others.
V3 emission(const Surface& s, double u, double v, bool daylight);

}  // namespace roomsense::hal::sim
