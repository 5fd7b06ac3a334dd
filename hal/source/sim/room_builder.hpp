// The builder of a procedural room (room_generator.hpp), shared by its two halves: the room itself
// (room_generator.cpp: kind and size, shell, openings and the spaces seen through them, trims, lights) and
// what stands in it (room_furniture.cpp: objects and their boxes, places against the walls, the furniture
// of each kind of room).
#pragma once

#include "hal/source/sim/room_generator.hpp"
#include "hal/source/sim/scene.hpp"

#include <cstdint>
#include <map>
#include <optional>
#include <random>
#include <string>
#include <utility>
#include <vector>

namespace roomsense::hal::sim::room_detail {

class Rng {
public:
    explicit Rng(std::uint32_t seed) : engine_(seed * 2654435761u + 12345u) {}
    double uniform(double a, double b) { return std::uniform_real_distribution<double>(a, b)(engine_); }
    int integer(int a, int b) { return std::uniform_int_distribution<int>(a, b)(engine_); }
    bool chance(double p) { return uniform(0, 1) < p; }
    std::uint32_t seed() { return static_cast<std::uint32_t>(engine_()); }
    template <typename T, std::size_t N>
    const T& pick(const T (&items)[N]) {
        return items[static_cast<std::size_t>(integer(0, static_cast<int>(N) - 1))];
    }

private:
    std::mt19937 engine_;
};

inline Surface make_surface(Material m, std::uint8_t label, std::uint16_t inst, const V3& a, Rng& r) {
    Surface s;
    s.material = m;
    s.label = label;
    s.instance = inst;
    s.albedo = a;
    s.albedo2 = a * 0.8;
    s.seed = r.seed();
    return s;
}

struct Footprint {
    double x0, y0, x1, y1;
};

class Builder {
public:
    Builder(const SceneRequest& req) : rng_(req.seed), req_(req) {}

    Scene build();

private:
    void choose_kind_and_size();
    void make_shell();
    void place_openings();
    void add_opening(OpeningKind kind, int wall, double width, double height, double bottom);
    void make_adjoining_space(Opening& op);
    void add_trims();
    void add_door_details(const Opening& op);
    void furnish();
    void add_lights();

    // Furniture helpers.
    int begin_object(const std::string& type, std::uint8_t label, int wall, bool hard_negative = false);
    void add_box(int object, const V3& center, const V3& half, double yaw, const Surface& s, int space = 0);
    void end_object(int object, const V3& center, const V3& size, double yaw);
    bool place_against_wall(double width, double depth, int& wall, double& u, Footprint& fp, double gap = 0.02,
                            int preferred_wall = -1);
    bool free_area(const Footprint& f) const;
    // A free place of width x depth against some wall, and the object for the item standing there.
    struct WallSlot {
        int wall = 0;
        double u = 0, yaw = 0;
        int object = -1;
    };
    std::optional<WallSlot> wall_item(const std::string& type, double width, double depth, bool hard_negative = false);
    // Room position of a point `u` along wall `w`, `off` into the room, at height z.
    V3 on_wall(int w, double u, double off, double z) const;
    double wall_yaw(int w) const;  // yaw that turns an item's local +y (its front) into the room

    void add_bed(), add_wardrobe(bool tall), add_bookshelf(), add_sofa(), add_table(bool dining, int chairs),
        add_simple(const std::string&type, double w, double d, double h, Material m, const V3&colour, double z0 = 0,
                   bool hard_negative = false),
        add_rug(bool dark), add_picture(), add_kitchen(), add_bathroom(), add_plant(),
        add_chair(const V3&at, double yaw), add_table_lamp();

    Rng rng_;
    SceneRequest req_;
    Scene s_;
    std::vector<Footprint> used_;
    std::vector<std::pair<double, double>> wall_busy_[4];  // u intervals taken by openings
    std::map<std::string, int> type_count_;
    bool exterior_[4] = {false, false, false, false};
};

}  // namespace roomsense::hal::sim::room_detail
