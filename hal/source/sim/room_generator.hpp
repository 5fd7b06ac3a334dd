// Procedural rooms for the simulated camera: kind, size, openings, furniture, materials and lights,
// all drawn from one seed, with the ranges of the product spec (hall 4x5 to 7x9 m, corridor 1.0-1.8 m
// wide, doors 0.7-1.0 m, open boundaries >= 1.4 m, heights 2.4-3.0 m, ...).
#pragma once

#include "hal/source/sim/scene.hpp"

#include <cstdint>
#include <string>

namespace roomsense::hal::sim {

struct SceneRequest {
    std::uint32_t seed = 1;
    std::string kind = "auto";      // auto, hall, corridor, kitchen, dining, bedroom, bathroom
    int doors = -1;                 // -1 = as the kind usually has, else 0..3
    std::string lighting = "auto";  // auto (1 in 5 dim), normal, dim
    bool hard_negative = false;     // force a door-like wardrobe or floor-to-ceiling shelf
};

// Throws std::invalid_argument for an unknown kind or lighting.
Scene generate_scene(const SceneRequest& request);

const char* const* room_kinds();  // nullptr-terminated list
bool is_room_kind(const std::string& kind);

}  // namespace roomsense::hal::sim
