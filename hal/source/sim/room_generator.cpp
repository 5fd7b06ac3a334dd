#include "hal/source/sim/room_generator.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <optional>
#include <random>
#include <stdexcept>

namespace roomsense::hal::sim {

std::uint16_t Scene::add_instance(const std::string& type, const std::string& id, const std::string& wall_id) {
    const auto inst = static_cast<std::uint16_t>(instances.size());
    instances.push_back({inst, type, id, wall_id});
    return inst;
}

V3 wall_inward_normal(int wall) {
    switch (wall) {
        case 0: return {0, 1, 0};
        case 1: return {-1, 0, 0};
        case 2: return {0, -1, 0};
        default: return {1, 0, 0};
    }
}

double wall_length(const Scene& s, int wall) { return (wall == 0 || wall == 2) ? s.width_m : s.depth_m; }

void wall_frame(const Scene& s, int wall, V3& origin, V3& axis) {
    // u runs along +x (walls 0, 2) or +y (walls 1, 3) from the room's corner.
    switch (wall) {
        case 0: origin = {0, 0, 0}, axis = {1, 0, 0}; break;
        case 1: origin = {s.width_m, 0, 0}, axis = {0, 1, 0}; break;
        case 2: origin = {0, s.depth_m, 0}, axis = {1, 0, 0}; break;
        default: origin = {0, 0, 0}, axis = {0, 1, 0}; break;
    }
}

namespace {

const char* const kKinds[] = {"hall", "corridor", "kitchen", "dining", "bedroom", "bathroom", nullptr};

class Rng {
public:
    explicit Rng(std::uint32_t seed) : engine_(seed * 2654435761u + 12345u) {}
    double uniform(double a, double b) { return std::uniform_real_distribution<double>(a, b)(engine_); }
    int integer(int a, int b) { return std::uniform_int_distribution<int>(a, b)(engine_); }
    bool chance(double p) { return uniform(0, 1) < p; }
    std::uint32_t seed() { return static_cast<std::uint32_t>(engine_()); }
    template <typename T, std::size_t N>
    const T& pick(const T (&items)[N]) { return items[static_cast<std::size_t>(integer(0, static_cast<int>(N) - 1))]; }

private:
    std::mt19937 engine_;
};

V3 paint_colour(Rng& r) {
    // Pale, slightly tinted wall paints.
    const double base = r.uniform(0.55, 0.85);
    return {base * r.uniform(0.92, 1.05), base * r.uniform(0.92, 1.03), base * r.uniform(0.85, 1.0)};
}

Surface make_surface(Material m, std::uint8_t label, std::uint16_t inst, const V3& a, Rng& r) {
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
        add_simple(const std::string& type, double w, double d, double h, Material m, const V3& colour, double z0 = 0,
                   bool hard_negative = false),
        add_rug(bool dark), add_picture(), add_kitchen(), add_bathroom(), add_plant(), add_chair(const V3& at, double yaw),
        add_table_lamp();

    Rng rng_;
    SceneRequest req_;
    Scene s_;
    std::vector<Footprint> used_;
    std::vector<std::pair<double, double>> wall_busy_[4];  // u intervals taken by openings
    std::map<std::string, int> type_count_;
    bool exterior_[4] = {false, false, false, false};
};

void Builder::choose_kind_and_size() {
    std::string kind = req_.kind;
    if (kind == "auto") kind = kKinds[rng_.integer(0, 5)];
    s_.kind = kind;
    double w0 = 3, w1 = 4.5, d0 = 3, d1 = 5;
    if (kind == "hall") w0 = 4, w1 = 7, d0 = 5, d1 = 9;
    else if (kind == "corridor") w0 = 1.0, w1 = 1.8, d0 = 4, d1 = 10;
    else if (kind == "kitchen") w0 = 2.5, w1 = 4, d0 = 3, d1 = 5;
    else if (kind == "dining") w0 = 3, w1 = 4.5, d0 = 3.2, d1 = 5;
    else if (kind == "bathroom") w0 = 1.8, w1 = 3, d0 = 2, d1 = 3.5;
    s_.width_m = rng_.uniform(w0, w1);
    s_.depth_m = rng_.uniform(std::max(d0, kind == "corridor" ? d0 : s_.width_m * 0.8), d1);
    s_.height_m = rng_.uniform(2.4, 3.0);
    // One or two exterior walls carry the windows and are thicker.
    const int first = rng_.integer(0, 3);
    exterior_[first] = true;
    if (kind != "corridor" && kind != "bathroom" && rng_.chance(0.35)) exterior_[(first + 1) % 4] = true;
    for (int w = 0; w < 4; ++w) s_.wall_thickness_m[w] = exterior_[w] ? rng_.uniform(0.25, 0.35) : rng_.uniform(0.10, 0.16);
}

void Builder::make_shell() {
    s_.add_instance("void", "void");
    Space room;
    room.lo = {0, 0, 0};
    room.hi = {s_.width_m, s_.depth_m, s_.height_m};
    room.type = s_.kind;
    room.id = "room";
    const double style = rng_.uniform(0, 1);
    const V3 paint = paint_colour(rng_);
    const V3 paper2 = paint * rng_.uniform(0.7, 0.9);
    const int paper_variant = rng_.integer(0, 3);
    for (int w = 0; w < 4; ++w) {
        const auto inst = s_.add_instance("wall", "wall_" + std::to_string(w), "wall_" + std::to_string(w));
        Surface sf;
        if (s_.kind == "bathroom") {
            sf = make_surface(Material::WallTile, kWall, inst, V3(0.75, 0.78, 0.8) * rng_.uniform(0.85, 1.1), rng_);
            sf.scale = rng_.pick({0.1, 0.15, 0.2, 0.3});
            sf.tile_height = rng_.chance(0.5) ? 0.0 : rng_.uniform(1.1, 1.5);
            sf.albedo2 = paint;
        } else if (style < 0.25) {
            sf = make_surface(Material::Wallpaper, kWall, inst, paint, rng_);
            sf.albedo2 = paper2;
            sf.variant = paper_variant;
            sf.scale = rng_.uniform(0.05, 0.15);
        } else {
            sf = make_surface(Material::Paint, kWall, inst, paint, rng_);
        }
        room.wall[w] = sf;
    }
    const auto floor_inst = s_.add_instance("floor", "floor");
    const auto ceiling_inst = s_.add_instance("ceiling", "ceiling");
    if (s_.kind == "bathroom" || s_.kind == "kitchen" || (s_.kind == "corridor" && rng_.chance(0.3))) {
        s_.floor_kind = "tile";
        room.floor = make_surface(Material::TileFloor, kFloor, floor_inst, V3(0.55, 0.5, 0.45) * rng_.uniform(0.6, 1.3), rng_);
        room.floor.albedo2 = room.floor.albedo * 0.6;
        room.floor.scale = rng_.uniform(0.3, 0.6);
        room.floor.gloss = rng_.chance(0.5) ? 0.25 : 0.05;
    } else if (s_.kind == "bedroom" && rng_.chance(0.35)) {
        s_.floor_kind = "carpet";
        room.floor = make_surface(Material::Carpet, kFloor, floor_inst, V3(0.4, 0.35, 0.3) * rng_.uniform(0.6, 1.4), rng_);
    } else {
        s_.floor_kind = "wood";
        const V3 wood = V3(0.45, 0.3, 0.18) * rng_.uniform(0.6, 1.4);
        room.floor = make_surface(Material::WoodFloor, kFloor, floor_inst, wood, rng_);
        room.floor.albedo2 = wood * 0.7;
        room.floor.scale = rng_.uniform(0.12, 0.2);
        room.floor.gloss = rng_.chance(0.3) ? 0.3 : 0.04;
    }
    room.ceiling = make_surface(Material::CeilingPaint, kCeiling, ceiling_inst, V3(0.86, 0.86, 0.84), rng_);
    s_.spaces.push_back(room);
}

bool interval_free(const std::vector<std::pair<double, double>>& busy, double a, double b) {
    for (const auto& [x0, x1] : busy)
        if (a < x1 && b > x0) return false;
    return true;
}

void Builder::add_opening(OpeningKind kind, int wall, double width, double height, double bottom) {
    const double len = wall_length(s_, wall);
    const double margin = 0.25;  // corner clearance beyond the architrave
    if (width > len - 2 * margin) return;
    for (int attempt = 0; attempt < 20; ++attempt) {
        const double u0 = rng_.uniform(margin, len - margin - width);
        if (!interval_free(wall_busy_[wall], u0 - 0.2, u0 + width + 0.2)) continue;
        wall_busy_[wall].push_back({u0 - 0.12, u0 + width + 0.12});
        Opening op;
        op.kind = kind;
        op.wall = wall;
        op.u0 = u0;
        op.u1 = u0 + width;
        op.z0 = bottom;
        op.z1 = std::min(bottom + height, s_.height_m);
        const auto count = [&](const char* t) { return std::to_string(type_count_[t]++); };
        const std::string wall_id = "wall_" + std::to_string(wall);
        if (kind == OpeningKind::Window) {
            op.id = "window_" + count("window");
            op.instance = s_.add_instance("window", op.id, wall_id);
            op.recess_m = s_.wall_thickness_m[wall] * 0.5;
            op.lining = s_.spaces[0].wall[wall];  // reveals are wall, with an instance of their own
            op.lining.material = Material::Paint;
            op.lining.instance = s_.add_instance("reveal", "reveal_" + op.id, wall_id);
            s_.trim_instances[wall].push_back(op.lining.instance);
            op.end = make_surface(Material::Glass, kWindow, op.instance, V3(0.1, 0.1, 0.1), rng_);
        } else if (kind == OpeningKind::DoorClosed) {
            op.id = "door_" + count("door");
            op.instance = s_.add_instance("door", op.id, wall_id);
            op.recess_m = rng_.uniform(0.01, 0.04);
            const V3 leaf = rng_.chance(0.6) ? V3(0.82, 0.82, 0.8) * rng_.uniform(0.8, 1.05)
                                             : V3(0.4, 0.26, 0.15) * rng_.uniform(0.7, 1.3);
            op.lining = make_surface(Material::Paint, kClosedDoor, op.instance, leaf, rng_);
            op.end = make_surface(Material::Panel, kClosedDoor, op.instance, leaf, rng_);
            const int style = rng_.integer(0, 3);
            static const char* kStyles[] = {"flat", "2-panel", "4-panel", "grooved"};
            op.leaf_style = kStyles[style];
            op.end.variant = style;
            op.end.scale = style == 3 ? 0.12 : width / (style == 2 ? 2.0 : 1.0);
            op.has_frame = true;
        } else {
            op.id = kind == OpeningKind::Boundary ? "boundary_" + count("boundary") : "door_" + count("door");
            op.instance = s_.add_instance(kind == OpeningKind::Boundary ? "boundary" : "door", op.id, wall_id);
            op.has_frame = kind == OpeningKind::DoorOpen && rng_.chance(0.7);
            make_adjoining_space(op);
        }
        s_.openings.push_back(op);
        if (kind == OpeningKind::DoorClosed || op.has_frame) add_door_details(s_.openings.back());
        return;
    }
}

void Builder::make_adjoining_space(Opening& op) {
    static const char* kDoorSpaces[] = {"corridor", "bedroom", "office", "hall", "bathroom", "hall", "dining"};
    const bool boundary = op.kind == OpeningKind::Boundary;
    const std::string type = boundary ? "hall" : (s_.kind == "corridor" ? rng_.pick({"bedroom", "bathroom", "office", "hall"})
                                                                       : rng_.pick(kDoorSpaces));
    Space sp;
    sp.type = type;
    sp.id = "adj_" + std::to_string(s_.spaces.size());
    const auto inst = s_.add_instance("adjoining", sp.id);
    const double t = s_.wall_thickness_m[op.wall];
    const double along = std::max(op.u1 - op.u0 + rng_.uniform(0.6, 2.5), type == "corridor" ? 1.2 : 2.2);
    const double mid = 0.5 * (op.u0 + op.u1) + rng_.uniform(-0.3, 0.3) * (along - (op.u1 - op.u0));
    double a0 = std::min(mid - along / 2, op.u0 - 0.05), a1 = std::max(mid + along / 2, op.u1 + 0.05);
    const double away = type == "corridor" ? rng_.uniform(1.1, 1.8) : rng_.uniform(2.5, 5.0);
    const double h = std::max(op.z1 + 0.05, rng_.uniform(2.4, 3.0));
    const double W = s_.width_m, D = s_.depth_m;
    switch (op.wall) {
        case 0: sp.lo = {a0, -t - away, 0}, sp.hi = {a1, -t, h}; break;
        case 1: sp.lo = {W + t, a0, 0}, sp.hi = {W + t + away, a1, h}; break;
        case 2: sp.lo = {a0, D + t, 0}, sp.hi = {a1, D + t + away, h}; break;
        default: sp.lo = {-t - away, a0, 0}, sp.hi = {-t, a1, h}; break;
    }
    const V3 paint = paint_colour(rng_);
    for (int w = 0; w < 4; ++w) {
        sp.wall[w] = make_surface(Material::Paint, kSeenThrough, inst, paint * rng_.uniform(0.9, 1.05), rng_);
    }
    sp.floor = make_surface(rng_.chance(0.5) ? Material::WoodFloor : Material::TileFloor, kSeenThrough, inst,
                            V3(0.45, 0.32, 0.2) * rng_.uniform(0.7, 1.3), rng_);
    sp.floor.albedo2 = sp.floor.albedo * 0.7;
    sp.floor.scale = 0.16;
    sp.ceiling = make_surface(Material::CeilingPaint, kSeenThrough, inst, V3(0.85, 0.85, 0.83), rng_);
    const int space_index = static_cast<int>(s_.spaces.size());
    op.space = space_index;
    op.lining = make_surface(Material::Paint, kSeenThrough, inst, s_.spaces[0].wall[op.wall].albedo, rng_);
    op.end = op.lining;
    s_.spaces.push_back(sp);
    // Its own lamp, and a piece or two of furniture in view.
    const V3 c = (sp.lo + sp.hi) * 0.5;
    s_.lights.push_back({V3(c.x, c.y, sp.hi.z - 0.3), V3(1, 0.95, 0.85) * rng_.uniform(1.5, 3.0), space_index});
    const int items = rng_.integer(1, 2);
    for (int i = 0; i < items; ++i) {
        const std::string ftype = rng_.pick({"cabinet", "table", "sofa", "bookshelf"});
        const int obj = begin_object(ftype, kSeenThrough, -1);
        s_.objects[static_cast<std::size_t>(obj)].space = space_index;
        const V3 size{rng_.uniform(0.6, 1.6), rng_.uniform(0.4, 0.9), rng_.uniform(0.5, 1.9)};
        const V3 at{rng_.uniform(sp.lo.x + size.x / 2 + 0.05, std::max(sp.lo.x + size.x / 2 + 0.06, sp.hi.x - size.x / 2 - 0.05)),
                    rng_.uniform(sp.lo.y + size.y / 2 + 0.05, std::max(sp.lo.y + size.y / 2 + 0.06, sp.hi.y - size.y / 2 - 0.05)),
                    size.z / 2};
        add_box(obj, at, size * 0.5, 0, make_surface(Material::Wood, kSeenThrough, inst, V3(0.35, 0.25, 0.15) * rng_.uniform(0.6, 1.6), rng_),
                space_index);
        end_object(obj, at, size, 0);
    }
    // An open leaf swung 65-100 degrees into the space, or none.
    if (op.kind == OpeningKind::DoorOpen && rng_.chance(0.7)) {
        const double angle = rng_.uniform(65, 100);
        op.open_leaf_angle_deg = angle;
        op.leaf_style = "flat";
        const double width = op.u1 - op.u0, thick = 0.04;
        V3 origin, axis;
        wall_frame(s_, op.wall, origin, axis);
        const V3 out = -wall_inward_normal(op.wall);
        const V3 hinge = origin + axis * op.u0 + out * (t + 0.02);
        // The leaf turns about the hinge from lying along the wall axis towards the outward normal.
        const double a = deg(angle);
        const V3 dir = axis * std::cos(a) + out * std::sin(a);
        const V3 centre = hinge + dir * (width / 2) + V3(0, 0, (op.z1 - op.z0) / 2 - 0.005);
        const int obj = begin_object("door_leaf", kSeenThrough, op.wall);
        s_.objects[static_cast<std::size_t>(obj)].space = space_index;
        const double yaw = std::atan2(dir.y, dir.x);
        add_box(obj, centre, V3(width / 2 - 0.005, thick / 2, (op.z1 - op.z0) / 2 - 0.01), yaw,
                make_surface(Material::Panel, kSeenThrough, inst, V3(0.8, 0.8, 0.78), rng_), space_index);
        end_object(obj, centre, V3(width, thick, op.z1 - op.z0), yaw * 180 / kPi);
    }
}

void Builder::add_door_details(const Opening& op) {
    // Architrave proud of the wall (label 5 round a closed door, wall round an open doorway), and the
    // handle of a closed leaf.
    const bool closed = op.kind == OpeningKind::DoorClosed;
    const std::uint8_t label = closed ? kClosedDoor : kWall;
    std::uint16_t inst = op.instance;
    if (!closed) {  // the architrave of an open doorway is wall trim, with its own instance
        inst = s_.add_instance("trim", "frame_" + op.id, "wall_" + std::to_string(op.wall));
        s_.trim_instances[op.wall].push_back(inst);
    }
    const double proud = rng_.uniform(0.012, 0.022), band = rng_.uniform(0.05, 0.08);
    Surface trim = make_surface(Material::Paint, label, inst, closed ? op.end.albedo : V3(0.85, 0.85, 0.83), rng_);
    const int obj = begin_object(closed ? "door_frame" : "architrave", label, op.wall);
    const double yaw = wall_yaw(op.wall);
    const double h = op.z1 - op.z0;
    auto piece = [&](double u_mid, double z_mid, double half_u, double half_z) {
        add_box(obj, on_wall(op.wall, u_mid, proud / 2, z_mid), V3(half_u, proud / 2, half_z), yaw, trim);
    };
    piece(op.u0 - band / 2, h / 2 + op.z0, band / 2, h / 2 + band / 2);
    piece(op.u1 + band / 2, h / 2 + op.z0, band / 2, h / 2 + band / 2);
    if (op.z1 + band < s_.height_m) piece((op.u0 + op.u1) / 2, op.z1 + band / 2, (op.u1 - op.u0) / 2, band / 2);
    if (closed) {
        // Lever handle and rose near the latch side, 1.0 m up, standing out of the recessed leaf.
        Surface metal = make_surface(Material::Metal, kClosedDoor, op.instance, V3(0.6, 0.6, 0.62), rng_);
        metal.gloss = 0.6;
        const double latch = rng_.chance(0.5) ? op.u1 - 0.07 : op.u0 + 0.07;
        const double lever_dir = latch > (op.u0 + op.u1) / 2 ? -1.0 : 1.0;
        add_box(obj, on_wall(op.wall, latch, -op.recess_m + 0.01, 1.0), V3(0.03, 0.01, 0.03), yaw, metal);
        add_box(obj, on_wall(op.wall, latch + lever_dir * 0.055, -op.recess_m + 0.055, 1.0), V3(0.065, 0.01, 0.01), yaw,
                metal);
    }
    end_object(obj, on_wall(op.wall, (op.u0 + op.u1) / 2, proud / 2, (op.z0 + op.z1) / 2),
               V3(op.u1 - op.u0 + 2 * band, proud, h + band), yaw * 180 / kPi);
}

void Builder::place_openings() {
    const std::string& k = s_.kind;
    // Open boundary: dining always opens onto a hall; some kitchens do too (the American kitchen).
    if (k == "dining" || (k == "kitchen" && rng_.chance(0.3)) || (k == "hall" && rng_.chance(0.15))) {
        const int wall = rng_.integer(0, 3);
        const double len = wall_length(s_, wall);
        const double width = std::min(rng_.uniform(1.4, 3.2), len - 0.5);
        const double top = rng_.chance(0.5) ? s_.height_m : std::min(s_.height_m - 0.05, rng_.uniform(2.1, 2.4));
        if (width >= 1.4) add_opening(OpeningKind::Boundary, wall, width, top, 0);
    }
    int doors = req_.doors;
    if (doors < 0) {
        if (k == "corridor") doors = rng_.integer(2, 3);
        else if (k == "hall") doors = rng_.integer(1, 3);
        else if (k == "bathroom") doors = 1;
        else if (k == "dining") doors = rng_.integer(0, 1);
        else doors = rng_.integer(1, 2);
    }
    for (int i = 0; i < doors; ++i) {
        int wall = rng_.integer(0, 3);
        if (k == "corridor") wall = rng_.chance(0.5) ? 1 : 3;  // doors on the long walls
        for (int tries = 0; tries < 4 && exterior_[wall]; ++tries) wall = (wall + 1) % 4;
        const double width = rng_.chance(0.1) ? 1.2 : rng_.uniform(0.7, 1.0);
        add_opening(rng_.chance(0.5) ? OpeningKind::DoorOpen : OpeningKind::DoorClosed, wall, width,
                    rng_.uniform(2.0, 2.2), 0);
    }
    for (int w = 0; w < 4; ++w) {
        if (!exterior_[w]) continue;
        const int n = wall_length(s_, w) > 3.5 ? rng_.integer(1, 2) : 1;
        for (int i = 0; i < n; ++i) {
            const double sill = rng_.uniform(0.8, 1.0);
            add_opening(OpeningKind::Window, w, rng_.uniform(0.8, 1.6), std::min(rng_.uniform(1.1, 1.4), s_.height_m - sill - 0.2),
                        sill);
        }
    }
}

void Builder::add_trims() {
    // Skirting boards along every wall, broken at doorways and boundaries.
    for (int w = 0; w < 4; ++w) {
        const auto inst = s_.add_instance("trim", "skirting_" + std::to_string(w), "wall_" + std::to_string(w));
        s_.trim_instances[w].push_back(inst);
        Surface sk = make_surface(Material::Paint, kWall, inst, V3(0.85, 0.85, 0.83) * rng_.uniform(0.85, 1.0), rng_);
        const double h = rng_.uniform(0.06, 0.1), t = rng_.uniform(0.012, 0.018);
        std::vector<std::pair<double, double>> gaps;
        for (const auto& op : s_.openings)
            if (op.wall == w && op.z0 < 0.01) gaps.push_back({op.u0 - 0.08, op.u1 + 0.08});
        std::sort(gaps.begin(), gaps.end());
        double start = t;
        const double len = wall_length(s_, w);
        const int obj = begin_object("skirting", kWall, w);
        auto run = [&](double a, double b) {
            if (b - a < 0.05) return;
            add_box(obj, on_wall(w, (a + b) / 2, t / 2, h / 2), V3((b - a) / 2, t / 2, h / 2), wall_yaw(w), sk);
        };
        for (const auto& [g0, g1] : gaps) {
            run(start, g0);
            start = g1;
        }
        run(start, len - t);
        end_object(obj, on_wall(w, len / 2, t / 2, h / 2), V3(len, t, h), wall_yaw(w) * 180 / kPi);
    }
}

V3 Builder::on_wall(int w, double u, double off, double z) const {
    V3 origin, axis;
    wall_frame(s_, w, origin, axis);
    return origin + axis * u + wall_inward_normal(w) * off + V3(0, 0, z);
}

double Builder::wall_yaw(int w) const {
    // Items are built with their front towards local +y... here: local y = inward normal.
    const V3 n = wall_inward_normal(w);
    return std::atan2(-n.x, n.y);
}

int Builder::begin_object(const std::string& type, std::uint8_t label, int wall, bool hard_negative) {
    Object o;
    o.type = type;
    o.id = type + "_" + std::to_string(type_count_[type]++);
    o.label = label;
    o.wall = wall;
    o.hard_negative = hard_negative;
    const bool listed = type != "skirting" && type != "architrave" && type != "door_frame";
    o.instance = listed ? s_.add_instance(label == kSeenThrough ? "adj_furniture" : "furniture", o.id) : std::uint16_t{0};
    o.lo = {1e9, 1e9, 1e9};
    o.hi = {-1e9, -1e9, -1e9};
    s_.objects.push_back(o);
    return static_cast<int>(s_.objects.size() - 1);
}

void Builder::add_box(int object, const V3& center, const V3& half, double yaw, const Surface& surface, int space) {
    Box b;
    b.center = center;
    b.half = half;
    b.cos_yaw = std::cos(yaw);
    b.sin_yaw = std::sin(yaw);
    b.surface = surface;
    b.object = object;
    b.space = space;
    Object& o = s_.objects[static_cast<std::size_t>(object)];
    if (o.instance != 0 && surface.instance == 0) b.surface.instance = o.instance;
    if (o.instance != 0 && surface.label == o.label) b.surface.instance = o.instance;
    // Bounds of the rotated box.
    const double ex = std::abs(b.cos_yaw) * half.x + std::abs(b.sin_yaw) * half.y;
    const double ey = std::abs(b.sin_yaw) * half.x + std::abs(b.cos_yaw) * half.y;
    o.lo = {std::min(o.lo.x, center.x - ex), std::min(o.lo.y, center.y - ey), std::min(o.lo.z, center.z - half.z)};
    o.hi = {std::max(o.hi.x, center.x + ex), std::max(o.hi.y, center.y + ey), std::max(o.hi.z, center.z + half.z)};
    s_.boxes.push_back(b);
}

void Builder::end_object(int object, const V3& center, const V3& size, double yaw_deg) {
    Object& o = s_.objects[static_cast<std::size_t>(object)];
    o.center = center;
    o.size = size;
    o.yaw_deg = yaw_deg;
    o.lo = o.lo - V3(1e-3, 1e-3, 1e-3);
    o.hi = o.hi + V3(1e-3, 1e-3, 1e-3);
}

bool Builder::free_area(const Footprint& f) const {
    if (f.x0 < 0 || f.y0 < 0 || f.x1 > s_.width_m || f.y1 > s_.depth_m) return false;
    for (const auto& u : used_)
        if (f.x0 < u.x1 && f.x1 > u.x0 && f.y0 < u.y1 && f.y1 > u.y0) return false;
    return true;
}

bool Builder::place_against_wall(double width, double depth, int& wall, double& u, Footprint& fp, double gap,
                                 int preferred_wall) {
    for (int attempt = 0; attempt < 40; ++attempt) {
        const int w = preferred_wall >= 0 && attempt < 20 ? preferred_wall : rng_.integer(0, 3);
        const double len = wall_length(s_, w);
        if (width > len - 0.1) continue;
        const double uc = rng_.uniform(width / 2 + 0.05, len - width / 2 - 0.05);
        // Keep doorways, boundaries and the space before them clear (windows only need the sill).
        bool blocked = false;
        for (const auto& op : s_.openings)
            if (op.wall == w && op.kind != OpeningKind::Window && uc + width / 2 > op.u0 - 0.1 && uc - width / 2 < op.u1 + 0.1)
                blocked = true;
        if (blocked) continue;
        const V3 a = on_wall(w, uc - width / 2, gap, 0), b = on_wall(w, uc + width / 2, gap + depth, 0);
        Footprint f{std::min(a.x, b.x), std::min(a.y, b.y), std::max(a.x, b.x), std::max(a.y, b.y)};
        // The door swing and passage in front of openings stays free.
        bool in_front = false;
        for (const auto& op : s_.openings) {
            if (op.kind == OpeningKind::Window) continue;
            const V3 p = on_wall(op.wall, op.u0, 0, 0), q = on_wall(op.wall, op.u1, 0.9, 0);
            const Footprint keep{std::min(p.x, q.x), std::min(p.y, q.y), std::max(p.x, q.x), std::max(p.y, q.y)};
            if (f.x0 < keep.x1 && f.x1 > keep.x0 && f.y0 < keep.y1 && f.y1 > keep.y0) in_front = true;
        }
        if (in_front || !free_area(f)) continue;
        wall = w;
        u = uc;
        fp = f;
        used_.push_back(f);
        return true;
    }
    return false;
}

std::optional<Builder::WallSlot> Builder::wall_item(const std::string& type, double width, double depth,
                                                    bool hard_negative) {
    WallSlot slot;
    Footprint fp{};
    if (!place_against_wall(width, depth, slot.wall, slot.u, fp)) return std::nullopt;
    slot.yaw = wall_yaw(slot.wall);
    slot.object = begin_object(type, kClutter, slot.wall, hard_negative);
    return slot;
}

void Builder::add_simple(const std::string& type, double w, double d, double h, Material m, const V3& colour, double z0,
                         bool hard_negative) {
    const auto slot = wall_item(type, w, d, hard_negative);
    if (!slot) return;
    const V3 c = on_wall(slot->wall, slot->u, 0.02 + d / 2, z0 + h / 2);
    Surface sf = make_surface(m, kClutter, 0, colour, rng_);
    if (m == Material::Metal) sf.gloss = 0.4;
    add_box(slot->object, c, V3(w / 2, d / 2, h / 2), slot->yaw, sf);
    end_object(slot->object, c, V3(w, d, h), slot->yaw * 180 / kPi);
}

void Builder::add_bed() {
    const double w = rng_.uniform(1.4, 1.8), l = rng_.uniform(2.0, 2.1);
    const auto slot = wall_item("bed", w, l);
    if (!slot) return;
    const int wall = slot->wall, obj = slot->object;
    const double u = slot->u, yaw = slot->yaw;
    const V3 wood = V3(0.4, 0.27, 0.16) * rng_.uniform(0.6, 1.5);
    add_box(obj, on_wall(wall, u, 0.02 + l / 2, 0.2), V3(w / 2, l / 2, 0.2), yaw, make_surface(Material::Wood, kClutter, 0, wood, rng_));
    Surface sheet = make_surface(Material::Fabric, kClutter, 0, V3(0.7, 0.7, 0.75) * rng_.uniform(0.5, 1.1), rng_);
    add_box(obj, on_wall(wall, u, 0.04 + l / 2, 0.5), V3(w / 2 - 0.02, l / 2 - 0.03, 0.1), yaw, sheet);
    add_box(obj, on_wall(wall, u, 0.05, 0.55), V3(w / 2, 0.03, 0.55), yaw, make_surface(Material::Wood, kClutter, 0, wood, rng_));
    end_object(obj, on_wall(wall, u, 0.02 + l / 2, 0.55), V3(w, l, 1.1), yaw * 180 / kPi);
    // Nightstands either side when there is room.
    for (double side : {-1.0, 1.0}) {
        const double nu = u + side * (w / 2 + 0.3);
        const V3 a = on_wall(wall, nu - 0.23, 0.02, 0), b = on_wall(wall, nu + 0.23, 0.45, 0);
        Footprint f{std::min(a.x, b.x), std::min(a.y, b.y), std::max(a.x, b.x), std::max(a.y, b.y)};
        if (!free_area(f)) continue;
        bool blocked = false;
        for (const auto& op : s_.openings)
            if (op.wall == wall && op.kind != OpeningKind::Window && nu + 0.3 > op.u0 && nu - 0.3 < op.u1) blocked = true;
        if (blocked) continue;
        used_.push_back(f);
        const int ns = begin_object("nightstand", kClutter, wall);
        const V3 c = on_wall(wall, nu, 0.235, 0.275);
        add_box(ns, c, V3(0.22, 0.2, 0.275), yaw, make_surface(Material::Wood, kClutter, 0, wood, rng_));
        end_object(ns, c, V3(0.44, 0.4, 0.55), yaw * 180 / kPi);
    }
}

void Builder::add_wardrobe(bool tall) {
    // A hard negative: a tall box with full-height door-like panels and handles.
    const double w = rng_.uniform(1.0, 2.0), d = 0.6, h = tall ? s_.height_m - 0.01 : rng_.uniform(1.9, 2.25);
    const auto slot = wall_item("wardrobe", w, d, true);
    if (!slot) return;
    const int wall = slot->wall, obj = slot->object;
    const double u = slot->u, yaw = slot->yaw;
    Surface panel = make_surface(Material::Panel, kClutter, 0, rng_.chance(0.5) ? V3(0.8, 0.8, 0.78) : V3(0.45, 0.3, 0.18), rng_);
    const int doors = std::max(2, static_cast<int>(std::round(w / 0.5)));
    panel.variant = 1;
    panel.scale = w / doors;
    const V3 c = on_wall(wall, u, 0.02 + d / 2, h / 2);
    add_box(obj, c, V3(w / 2, d / 2, h / 2), yaw, panel);
    Surface metal = make_surface(Material::Metal, kClutter, 0, V3(0.6, 0.6, 0.6), rng_);
    for (int i = 1; i < doors; i += 2) {
        const double hu = u - w / 2 + i * (w / doors);
        for (double du : {-0.04, 0.04})
            add_box(obj, on_wall(wall, hu + du, 0.02 + d + 0.015, 1.05), V3(0.008, 0.015, 0.12), yaw, metal);
    }
    end_object(obj, c, V3(w, d, h), yaw * 180 / kPi);
}

void Builder::add_bookshelf() {
    const double w = rng_.uniform(0.8, 1.4), d = 0.35;
    const double h = rng_.chance(0.4) ? s_.height_m - 0.01 : rng_.uniform(1.8, 2.2);
    const auto slot = wall_item("bookshelf", w, d, true);
    if (!slot) return;
    const int wall = slot->wall, obj = slot->object;
    const double u = slot->u, yaw = slot->yaw;
    const V3 c = on_wall(wall, u, 0.02 + d / 2, h / 2);
    add_box(obj, c, V3(w / 2, d / 2, h / 2), yaw, make_surface(Material::Books, kClutter, 0, V3(0.4, 0.3, 0.2), rng_));
    end_object(obj, c, V3(w, d, h), yaw * 180 / kPi);
}

void Builder::add_sofa() {
    const double w = rng_.uniform(1.6, 2.4), d = 0.9;
    const auto slot = wall_item("sofa", w, d);
    if (!slot) return;
    const int wall = slot->wall, obj = slot->object;
    const double u = slot->u, yaw = slot->yaw;
    const Surface fabric = make_surface(Material::Fabric, kClutter, 0, V3(0.3, 0.32, 0.4) * rng_.uniform(0.4, 1.6), rng_);
    add_box(obj, on_wall(wall, u, 0.02 + d / 2 + 0.05, 0.22), V3(w / 2 - 0.12, d / 2 - 0.05, 0.22), yaw, fabric);
    add_box(obj, on_wall(wall, u, 0.02 + 0.1, 0.45), V3(w / 2, 0.1, 0.45), yaw, fabric);
    add_box(obj, on_wall(wall, u - w / 2 + 0.1, 0.02 + d / 2, 0.3), V3(0.1, d / 2, 0.3), yaw, fabric);
    add_box(obj, on_wall(wall, u + w / 2 - 0.1, 0.02 + d / 2, 0.3), V3(0.1, d / 2, 0.3), yaw, fabric);
    end_object(obj, on_wall(wall, u, 0.02 + d / 2, 0.45), V3(w, d, 0.9), yaw * 180 / kPi);
}

void Builder::add_chair(const V3& at, double yaw) {
    const int obj = begin_object("chair", kClutter, -1);
    const Surface wood = make_surface(Material::Wood, kClutter, 0, V3(0.35, 0.23, 0.13) * rng_.uniform(0.6, 1.5), rng_);
    const double c = std::cos(yaw), s = std::sin(yaw);
    auto local = [&](double x, double y, double z) { return at + V3(c * x - s * y, s * x + c * y, z); };
    add_box(obj, local(0, 0, 0.45), V3(0.21, 0.21, 0.02), yaw, wood);
    add_box(obj, local(0, -0.2, 0.7), V3(0.21, 0.02, 0.25), yaw, wood);
    for (double x : {-0.18, 0.18})
        for (double y : {-0.18, 0.18}) add_box(obj, local(x, y, 0.22), V3(0.02, 0.02, 0.22), yaw, wood);
    end_object(obj, at + V3(0, 0, 0.475), V3(0.44, 0.44, 0.95), yaw * 180 / kPi);
}

void Builder::add_table(bool dining, int chairs) {
    const double w = dining ? rng_.uniform(1.2, 1.8) : rng_.uniform(0.8, 1.2), d = dining ? 0.9 : rng_.uniform(0.5, 0.7);
    const double h = dining ? 0.75 : 0.42;
    // Free-standing, in the room's middle part.
    for (int attempt = 0; attempt < 30; ++attempt) {
        const double cx = rng_.uniform(w / 2 + 0.7, std::max(w / 2 + 0.71, s_.width_m - w / 2 - 0.7));
        const double cy = rng_.uniform(d / 2 + 0.7, std::max(d / 2 + 0.71, s_.depth_m - d / 2 - 0.7));
        const double margin = chairs > 0 ? 0.55 : 0.05;
        Footprint f{cx - w / 2 - margin, cy - d / 2 - margin, cx + w / 2 + margin, cy + d / 2 + margin};
        if (!free_area(f)) continue;
        used_.push_back(f);
        const int obj = begin_object(dining ? "table" : "coffee_table", kClutter, -1);
        const Surface wood = make_surface(Material::Wood, kClutter, 0, V3(0.42, 0.28, 0.16) * rng_.uniform(0.5, 1.5), rng_);
        add_box(obj, V3(cx, cy, h - 0.02), V3(w / 2, d / 2, 0.02), 0, wood);
        for (double sx : {-1.0, 1.0})
            for (double sy : {-1.0, 1.0})
                add_box(obj, V3(cx + sx * (w / 2 - 0.05), cy + sy * (d / 2 - 0.05), (h - 0.04) / 2), V3(0.025, 0.025, (h - 0.04) / 2), 0, wood);
        end_object(obj, V3(cx, cy, h / 2), V3(w, d, h), 0);
        for (int i = 0; i < chairs; ++i) {
            const double side = i % 2 == 0 ? -1.0 : 1.0;
            const double along = chairs > 2 ? (i / 2 == 0 ? -w / 4 : w / 4) : 0.0;
            add_chair(V3(cx + along, cy + side * (d / 2 + 0.3), 0), side < 0 ? 0.0 : kPi);
        }
        return;
    }
}

void Builder::add_rug(bool dark) {
    const double w = std::min(rng_.uniform(1.2, 2.5), s_.width_m - 0.4), d = std::min(rng_.uniform(0.8, 2.0), s_.depth_m - 0.4);
    if (w < 0.5 || d < 0.5) return;
    const double cx = rng_.uniform(w / 2 + 0.1, s_.width_m - w / 2 - 0.1), cy = rng_.uniform(d / 2 + 0.1, s_.depth_m - d / 2 - 0.1);
    // Rugs and mats are floor (class 2): 4 mm boxes lying on it.
    const int obj = begin_object(s_.kind == "bathroom" ? "bath_mat" : "rug", kFloor, -1);
    s_.objects.back().dark = dark;
    const V3 colour = dark ? V3(0.06, 0.05, 0.05) : V3(0.5, 0.3, 0.25) * rng_.uniform(0.5, 1.4);
    add_box(obj, V3(cx, cy, 0.002), V3(w / 2, d / 2, 0.002), 0, make_surface(Material::Carpet, kFloor, 0, colour, rng_));
    end_object(obj, V3(cx, cy, 0.002), V3(w, d, 0.004), 0);
}

void Builder::add_picture() {
    const int wall = rng_.integer(0, 3);
    const double len = wall_length(s_, wall);
    const double w = rng_.uniform(0.3, 0.9), h = rng_.uniform(0.3, 0.7);
    if (len < w + 0.4) return;
    const double u = rng_.uniform(w / 2 + 0.2, len - w / 2 - 0.2), z = rng_.uniform(1.2, 1.7);
    for (const auto& op : s_.openings)
        if (op.wall == wall && u + w / 2 > op.u0 - 0.1 && u - w / 2 < op.u1 + 0.1) return;
    const int obj = begin_object("picture", kClutter, wall);
    const V3 c = on_wall(wall, u, 0.015, z);
    add_box(obj, c, V3(w / 2, 0.015, h / 2), wall_yaw(wall), make_surface(Material::Picture, kClutter, 0, V3(0.5, 0.5, 0.5), rng_));
    end_object(obj, c, V3(w, 0.03, h), wall_yaw(wall) * 180 / kPi);
}

void Builder::add_plant() {
    int wall = 0;
    double u = 0;
    Footprint fp{};
    if (!place_against_wall(0.4, 0.4, wall, u, fp, 0.1)) return;
    const int obj = begin_object("plant", kClutter, wall);
    const V3 base = on_wall(wall, u, 0.3, 0);
    add_box(obj, base + V3(0, 0, 0.15), V3(0.15, 0.15, 0.15), 0, make_surface(Material::Metal, kClutter, 0, V3(0.5, 0.35, 0.25), rng_));
    const double h = rng_.uniform(0.5, 1.3);
    add_box(obj, base + V3(0, 0, 0.3 + h / 2), V3(0.2, 0.2, h / 2), rng_.uniform(0, 1), make_surface(Material::Plant, kClutter, 0, V3(0.1, 0.3, 0.1), rng_));
    end_object(obj, base + V3(0, 0, (0.3 + h) / 2), V3(0.4, 0.4, 0.3 + h), 0);
}

void Builder::add_table_lamp() {
    // On a nightstand when there is one: a shade and a small light.
    for (const auto& o : s_.objects) {
        if (o.type != "nightstand") continue;
        const int obj = begin_object("table_lamp", kClutter, o.wall);
        const V3 top = o.center + V3(0, 0, o.size.z / 2);
        add_box(obj, top + V3(0, 0, 0.15), V3(0.02, 0.02, 0.15), 0, make_surface(Material::Metal, kClutter, 0, V3(0.4, 0.4, 0.4), rng_));
        add_box(obj, top + V3(0, 0, 0.38), V3(0.12, 0.12, 0.09), 0, make_surface(Material::LampShade, kClutter, 0, V3(0.9, 0.85, 0.7), rng_));
        end_object(obj, top + V3(0, 0, 0.235), V3(0.24, 0.24, 0.47), 0);
        s_.lights.push_back({top + V3(0, 0, 0.55), V3(1.0, 0.85, 0.6) * 0.5, 0});
        return;
    }
}

void Builder::add_kitchen() {
    // Base units with a worktop along one or two walls, wall units above, a fridge, maybe a table.
    const int runs = rng_.integer(1, 2);
    const V3 front = rng_.chance(0.5) ? V3(0.85, 0.85, 0.82) : V3(0.35, 0.3, 0.28) * rng_.uniform(0.8, 1.6);
    for (int r = 0; r < runs; ++r) {
        const double w = std::min(rng_.uniform(1.6, 3.2), std::max(s_.width_m, s_.depth_m) - 0.6);
        int wall = 0;
        double u = 0;
        Footprint fp{};
        if (!place_against_wall(w, 0.62, wall, u, fp)) continue;
        const int obj = begin_object("kitchen_counter", kClutter, wall);
        const double yaw = wall_yaw(wall);
        Surface doors = make_surface(Material::Panel, kClutter, 0, front, rng_);
        doors.variant = 1;
        doors.scale = 0.6;
        add_box(obj, on_wall(wall, u, 0.02 + 0.3, 0.44), V3(w / 2, 0.3, 0.44), yaw, doors);
        Surface top = make_surface(Material::TileFloor, kClutter, 0, V3(0.3, 0.3, 0.3) * rng_.uniform(0.5, 2.5), rng_);
        top.scale = 5;  // no grout visible: stone-like
        top.gloss = 0.3;
        add_box(obj, on_wall(wall, u, 0.02 + 0.31, 0.9), V3(w / 2 + 0.01, 0.31, 0.02), yaw, top);
        end_object(obj, on_wall(wall, u, 0.33, 0.46), V3(w, 0.62, 0.92), yaw * 180 / kPi);
        if (s_.height_m > 2.3) {
            const int wc = begin_object("wall_cabinets", kClutter, wall);
            const V3 c = on_wall(wall, u, 0.02 + 0.175, 1.45 + 0.35);
            add_box(wc, c, V3(w / 2, 0.175, 0.35), yaw, doors);
            end_object(wc, c, V3(w, 0.35, 0.7), yaw * 180 / kPi);
        }
    }
    add_simple("fridge", 0.6, 0.65, 1.8, Material::Metal, V3(0.8, 0.8, 0.82));
    if (s_.width_m > 2.8 && rng_.chance(0.6)) add_table(true, rng_.integer(0, 2));
}

void Builder::add_bathroom() {
    add_simple("bathtub", 1.7, 0.75, 0.55, Material::Metal, V3(0.9, 0.9, 0.9));
    add_simple("toilet", 0.4, 0.65, 0.75, Material::Metal, V3(0.92, 0.92, 0.92));
    add_simple("vanity", 0.8, 0.5, 0.85, Material::Panel, V3(0.8, 0.78, 0.75));
    // Mirror cabinet above the vanity height, towel radiator.
    add_simple("mirror_cabinet", 0.6, 0.15, 0.7, Material::Metal, V3(0.7, 0.72, 0.75), 1.25);
    add_simple("towel_radiator", 0.5, 0.08, 1.0, Material::Metal, V3(0.85, 0.85, 0.85), 0.3);
    if (rng_.chance(0.6)) add_rug(false);
}

void Builder::furnish() {
    const std::string& k = s_.kind;
    const bool hard = req_.hard_negative || rng_.chance(0.35);
    if (k == "bedroom") {
        add_bed();
        if (hard || rng_.chance(0.6)) add_wardrobe(rng_.chance(0.3));
        if (rng_.chance(0.5)) add_simple("desk", 1.2, 0.6, 0.75, Material::Wood, V3(0.45, 0.3, 0.2));
        if (rng_.chance(0.5)) add_rug(rng_.chance(0.3));
        if (rng_.chance(0.6)) add_picture();
        if (rng_.chance(0.5)) add_simple("cabinet", 0.8, 0.45, 0.9, Material::Wood, V3(0.5, 0.35, 0.22));
    } else if (k == "hall") {
        add_sofa();
        add_table(false, 0);
        if (rng_.chance(0.7)) add_rug(rng_.chance(0.3));
        if (rng_.chance(0.7)) add_simple("tv_unit", 1.6, 0.45, 0.5, Material::Wood, V3(0.3, 0.2, 0.12));
        if (hard || rng_.chance(0.5)) add_bookshelf();
        if (rng_.chance(0.4)) add_wardrobe(false);
        if (rng_.chance(0.5)) add_simple("armchair", 0.85, 0.85, 0.85, Material::Fabric, V3(0.4, 0.25, 0.2));
        if (rng_.chance(0.6)) add_plant();
        if (rng_.chance(0.7)) add_picture();
    } else if (k == "corridor") {
        if (rng_.chance(0.6)) add_rug(rng_.chance(0.3));
        if (rng_.chance(0.6)) add_simple("radiator", 0.8, 0.1, 0.6, Material::Metal, V3(0.88, 0.88, 0.88), 0.15);
        if (rng_.chance(0.7)) add_picture();
        if (hard || rng_.chance(0.3)) add_bookshelf();
        if (rng_.chance(0.4)) add_simple("coat_rack", 0.5, 0.3, 1.8, Material::Wood, V3(0.3, 0.2, 0.1));
        if (rng_.chance(0.3)) add_plant();
    } else if (k == "kitchen") {
        add_kitchen();
        if (hard) add_wardrobe(true);  // a tall pantry
    } else if (k == "bathroom") {
        add_bathroom();
    } else {  // dining
        add_table(true, rng_.integer(2, 4));
        if (rng_.chance(0.6)) add_simple("cabinet", 1.4, 0.45, 0.85, Material::Wood, V3(0.4, 0.27, 0.16));
        if (hard || rng_.chance(0.3)) add_wardrobe(false);
        if (rng_.chance(0.6)) add_plant();
        if (rng_.chance(0.7)) add_picture();
        if (rng_.chance(0.4)) add_rug(rng_.chance(0.3));
    }
}

void Builder::add_lights() {
    std::string level = req_.lighting;
    if (level == "auto") level = rng_.chance(0.2) ? "dim" : "normal";
    s_.dim = level == "dim";
    bool has_window = false;
    for (const auto& op : s_.openings) has_window |= op.kind == OpeningKind::Window;
    s_.daylight = has_window && !s_.dim && rng_.chance(0.6);
    const double area = s_.width_m * s_.depth_m;
    const int lamps = area > 20 ? 2 : 1;
    bool ceiling_lamps = true;
    double lamp_power = rng_.uniform(2.5, 4.0) * std::sqrt(area / 12.0);
    if (s_.dim) {
        static const char* kModes[] = {"night", "dusk", "small", "spill"};
        s_.dim_mode = rng_.pick(kModes);
        if (s_.dim_mode == "night") lamp_power *= 0.35;
        else ceiling_lamps = false;
        if (s_.dim_mode == "small") {
            add_table_lamp();
            if (s_.lights.empty() || s_.lights.back().space != 0)
                s_.lights.push_back({V3(0.4, 0.4, 1.4), V3(1.0, 0.85, 0.6) * 0.6, 0});  // a floor lamp in a corner
        } else if (s_.dim_mode == "dusk") {
            s_.daylight = false;
        } else if (s_.dim_mode == "spill") {
            for (const auto& op : s_.openings)
                if (op.space >= 0) {
                    V3 origin, axis;
                    wall_frame(s_, op.wall, origin, axis);
                    s_.lights.push_back({origin + axis * ((op.u0 + op.u1) / 2) + wall_inward_normal(op.wall) * 0.2 + V3(0, 0, 1.8),
                                         V3(1, 0.95, 0.85) * 0.5, 0});
                    break;
                }
        }
    }
    if (ceiling_lamps) {
        for (int i = 0; i < lamps; ++i) {
            const double fx = lamps == 1 ? 0.5 : (i == 0 ? 0.3 : 0.7);
            const V3 at = s_.width_m > s_.depth_m ? V3(s_.width_m * fx, s_.depth_m * 0.5, s_.height_m)
                                                  : V3(s_.width_m * 0.5, s_.depth_m * fx, s_.height_m);
            const int obj = begin_object("ceiling_lamp", kClutter, -1);
            add_box(obj, at - V3(0, 0, 0.05), V3(0.18, 0.18, 0.05), 0,
                    make_surface(Material::LampShade, kClutter, 0, V3(0.9, 0.9, 0.85), rng_));
            end_object(obj, at - V3(0, 0, 0.05), V3(0.36, 0.36, 0.1), 0);
            s_.lights.push_back({at - V3(0, 0, 0.15), V3(1.0, 0.93, 0.8) * lamp_power, 0});
        }
    }
    if (s_.daylight || (s_.dim && s_.dim_mode == "dusk")) {
        for (const auto& op : s_.openings) {
            if (op.kind != OpeningKind::Window) continue;
            V3 origin, axis;
            wall_frame(s_, op.wall, origin, axis);
            const V3 at = origin + axis * ((op.u0 + op.u1) / 2) + wall_inward_normal(op.wall) * 0.8 +
                          V3(0, 0, (op.z0 + op.z1) / 2);
            const double p = s_.daylight ? rng_.uniform(2.0, 4.0) : 0.4;
            s_.lights.push_back({at, V3(0.85, 0.92, 1.0) * p, 0});
        }
    }
    // A crude stand-in for the light walls bounce around: proportional to the lamps' power per area.
    double total = 0;
    for (const auto& l : s_.lights)
        if (l.space == 0) total += (l.power.x + l.power.y + l.power.z) / 3;
    s_.ambient = V3(1, 1, 1) * (0.02 + 0.06 * total / std::max(4.0, area));
}

Scene Builder::build() {
    s_.seed = req_.seed;
    choose_kind_and_size();
    make_shell();
    place_openings();
    add_trims();
    furnish();
    add_lights();
    return std::move(s_);
}

}  // namespace

const char* const* room_kinds() { return kKinds; }

bool is_room_kind(const std::string& kind) {
    for (const char* const* k = kKinds; *k != nullptr; ++k)
        if (kind == *k) return true;
    return false;
}

Scene generate_scene(const SceneRequest& request) {
    if (request.kind != "auto" && !is_room_kind(request.kind))
        throw std::invalid_argument("unknown room kind '" + request.kind +
                                    "' (expected auto, hall, corridor, kitchen, dining, bedroom or bathroom)");
    if (request.lighting != "auto" && request.lighting != "normal" && request.lighting != "dim")
        throw std::invalid_argument("unknown lighting '" + request.lighting + "' (expected auto, normal or dim)");
    if (request.doors < -1 || request.doors > 3) throw std::invalid_argument("doors must be 0..3");
    return Builder(request).build();
}

}  // namespace roomsense::hal::sim
