// The simulated world: a box room (walls with thickness and openings), adjoining spaces seen through
// open doorways and boundaries, furniture as oriented boxes, lights, and the bookkeeping the ground
// truth needs (ids, instances, classes). Built once; the renderer only reads it.
#pragma once

#include "hal/source/sim/geometry.hpp"

#include <cstdint>
#include <string>
#include <vector>

namespace roomsense::hal::sim {

// The pixel classes of docs/interface.md.
enum Label : std::uint8_t {
    kVoid = 0,
    kWall = 1,
    kFloor = 2,
    kCeiling = 3,
    kSeenThrough = 4,
    kClosedDoor = 5,
    kClutter = 6,
    kWindow = 7
};

enum class Material : std::uint8_t {
    Paint,      // matte, low-contrast mottling: the hard case for stereo (seed 000)
    Wallpaper,  // stripes / dots / diamonds
    WallTile,   // square tiles with grout
    WoodFloor,  // planks with grain and joints
    TileFloor,
    Carpet,
    CeilingPaint,
    Wood,
    Fabric,
    Panel,  // painted panels with grooves: wardrobe doors, door leaves
    Metal,
    Glass,  // window glass: shows a bright outdoor backdrop
    Books,
    Picture,
    Plant,
    LampShade,  // emissive
};

struct Surface {
    Material material = Material::Paint;
    std::uint8_t label = kWall;
    std::uint16_t instance = 0;
    V3 albedo{0.7, 0.7, 0.7};   // linear RGB
    V3 albedo2{0.5, 0.5, 0.5};  // second colour of a pattern
    double gloss = 0;           // specular weight
    double scale = 0.2;         // pattern period (m): tile size, plank width, stripe period
    std::uint32_t seed = 1;
    int variant = 0;         // wallpaper pattern, panel layout
    double tile_height = 0;  // WallTile walls: tiles up to this height (m), paint above; 0 = full
};

// A box rotated by `yaw` about z: furniture parts, door leaves and frames, trims.
struct Box {
    V3 center, half;
    double cos_yaw = 1, sin_yaw = 0;
    Surface surface;
    int object = -1;  // index into Scene::objects, or -1
    int space = 0;    // which space's lights shine on it
};

// An axis-aligned interior seen from inside: the room itself or a space behind an opening.
struct Space {
    V3 lo, hi;
    Surface wall[4];  // 0: y = lo.y, 1: x = hi.x, 2: y = hi.y, 3: x = lo.x
    Surface floor, ceiling;
    std::string type;  // room function of an adjoining space
    std::string id;
};

enum class OpeningKind : std::uint8_t { DoorOpen, DoorClosed, Boundary, Window };

// A rectangular hole through a main-room wall: [u0, u1] along the wall's axis (x for walls 0 and 2,
// y for 1 and 3), [z0, z1] in height, through the wall's thickness.
struct Opening {
    OpeningKind kind = OpeningKind::DoorOpen;
    int wall = 0;
    double u0 = 0, u1 = 0, z0 = 0, z1 = 0;
    double recess_m = 0;  // closed door: leaf behind the wall plane; window: glass depth
    int space = -1;       // adjoining space seen through (open door, boundary)
    std::uint16_t instance = 0;
    Surface lining;  // tunnel sides (jambs, reveals)
    Surface end;     // door leaf or glass
    std::string id;
    std::string leaf_style = "none";
    double open_leaf_angle_deg = -1;  // < 0: no open leaf
    bool has_frame = false;
};

struct Light {
    V3 position;
    V3 power;  // linear RGB; irradiance = power * cos / d^2
    int space = 0;
};

// Furniture items and other objects listed in scene.json.
struct Object {
    std::string id, type;
    std::uint8_t label = kClutter;
    bool hard_negative = false, dark = false;
    int wall = -1;    // the wall it stands against, or -1
    V3 center, size;  // room frame; size along its own x / y / z
    double yaw_deg = 0;
    std::uint16_t instance = 0;
    int space = 0;
    V3 lo, hi;  // axis-aligned bounds of its boxes (ray culling)
};

struct Instance {
    std::uint16_t inst = 0;
    std::string type, id, wall_id;
};

struct Scene {
    std::string kind;        // hall, corridor, kitchen, dining, bedroom, bathroom
    std::string floor_kind;  // wood, tile, carpet
    double width_m = 0, depth_m = 0, height_m = 0;
    double wall_thickness_m[4] = {0.12, 0.12, 0.12, 0.12};
    std::vector<Space> spaces;  // [0] is the room
    std::vector<Opening> openings;
    std::vector<Box> boxes;
    std::vector<Object> objects;
    std::vector<Light> lights;
    std::vector<Instance> instances;
    V3 ambient{0.02, 0.02, 0.02};  // per space 0 (others get a share)
    bool dim = false;
    std::string dim_mode = "none";
    bool daylight = false;
    std::uint32_t seed = 0;
    std::vector<int> trim_instances[4];  // per wall: skirting instance ids

    const Space& room() const { return spaces[0]; }
    std::uint16_t add_instance(const std::string& type, const std::string& id, const std::string& wall_id = "");
};

// Inward normal and wall-axis helpers for the main room (walls 0..3 as in Space::wall).
V3 wall_inward_normal(int wall);
// The wall's own coordinate frame: point = origin + u * axis + z * up, facing into the room.
void wall_frame(const Scene& scene, int wall, V3& origin, V3& axis);
double wall_length(const Scene& scene, int wall);

}  // namespace roomsense::hal::sim
