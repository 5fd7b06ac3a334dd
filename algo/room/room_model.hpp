// RoomModel: seed 000's enclosing room, "built by selecting wall surfaces to fit approximate cuboidal
// constraints". From the frame's planes: the floor (the lowest near-horizontal plane below the camera,
// within the camera's known tilt), the up direction (the floor's normal; else the ceiling's; else the
// nominal camera pitch), the Manhattan frame (the planes' horizontal normals grouped by their angle
// modulo 90 degrees, weighted by support), and per Manhattan direction the wall: by the seed's
// convexity assumption the room is the convex box around the camera, so the wall is the farthest
// well-supported plane facing that way and what stands in front of it is clutter. Then the pixel
// labels: every pixel's ray is cast into the box (its first surface) and its depth compared with it.
// No allocation, no I/O.
#pragma once

#include "algo/core/arena.hpp"
#include "algo/core/keys.hpp"
#include "algo/geometry/plane_segmentation.hpp"

#include <opencv2/core.hpp>

#include <cstdint>

namespace roomsense::algo {

struct RoomConfig {
    double floor_tilt_max_deg = 25;
    double nominal_pitch_deg = 0;
    double horizontal_tol_deg = 12;
    double manhattan_tol_deg = 12;
    double min_support_fraction = 0.01;
    bool floor_from_ceiling = true;
    double label_tolerance_m = 0.05;
    double label_tolerance_rel = 0.04;
    double label_tolerance_px = 0.5;
    double sweep_window_m = 0.04;
    double sweep_window_rel = 0.02;
    double sweep_prominence = 0;
    double beyond_share_max = 0.1;
    double min_span = 0.1;
    double span_ratio = 0.7;
    double camera_height_max_m = 3;
    double room_height_min_m = 2.0;
    double wall_min_height_m = 1.5;
    double wall_tall_share_min = 0.02;
    double wall_foot_max_m = 0.15;
    double wall_min_width_m = 0.15;
    double corner_margin_m = 0.25;
    int label_dense_confidence_min = 128;
    int label_region_votes_min = 20;
    double label_on_wall_border_min = 0.9;
    double label_region_outlier_share = 0.5;
    double wall_like_min = 0;
};

template <class V>
void describe(RoomConfig& c, V& v) {
    v("floor_tilt_max_deg", c.floor_tilt_max_deg, Range{.min = 0, .max = 90}, "deg",
      "The floor's normal is within this of the camera's nominal up (its pitch and roll range): a steeper "
      "plane is not floor or ceiling.");
    v("nominal_pitch_deg", c.nominal_pitch_deg, Range{.min = -90, .max = 90}, "deg",
      "The camera's pitch as mounted (> 0 looks up): gives up where neither floor nor ceiling is seen.");
    v("horizontal_tol_deg", c.horizontal_tol_deg, Range{.min = 0, .max = 45}, "deg",
      "A wall's normal is within this of horizontal (perpendicular to up).");
    v("manhattan_tol_deg", c.manhattan_tol_deg, Range{.min = 0, .max = 45}, "deg",
      "A wall's normal is within this of one of the Manhattan frame's four horizontal directions.");
    v("min_support_fraction", c.min_support_fraction, Range{.min = 0, .max = 1}, "",
      "Least share of the image a plane's cells cover for it to be a floor, ceiling or wall.");
    v("floor_from_ceiling", c.floor_from_ceiling,
      "Where the walls' up found no floor and the ceiling then measured up, the floor is swept for again along "
      "the ceiling's up; steep planes' points refuse it only at the view's bottom edge (a wall seen from near), "
      "not where furniture stands on a far strip of floor.");
    v("label_tolerance_m", c.label_tolerance_m, Range{.min = 0, .max = 5}, "m",
      "A pixel is on a room surface when its depth is within this (or label_tolerance_rel of the depth, "
      "the larger) of the surface's; nearer is clutter, farther is seen through an opening.");
    v("label_tolerance_rel", c.label_tolerance_rel, Range{.min = 0, .max = 1}, "",
      "The tolerance of label_tolerance_m relative to the depth (stereo depth error grows with depth).");
    v("label_tolerance_px", c.label_tolerance_px, Range{.min = 0, .max = 16}, "px",
      "The labels' tolerance is also at least this much disparity at the pixel's depth, Z^2 dd / (f B): stereo's "
      "depth error grows with the square of the depth, faster than label_tolerance_rel allows far off.");
    v("sweep_window_m", c.sweep_window_m, Range{.min = 0.005, .max = 1}, "m",
      "Half-width of the window in which measured points count for a surface at one distance (the sweep).");
    v("sweep_window_rel", c.sweep_window_rel, Range{.min = 0, .max = 0.5}, "",
      "The sweep's window relative to the distance (stereo depth error grows with it), if larger.");
    v("sweep_prominence", c.sweep_prominence, Range{.min = 0, .max = 100}, "",
      "A surface's peak in the sweep holds this many times the points of the windows three widths off (a "
      "surface seen edge-on spreads its points evenly and has no peak).");
    v("beyond_share_max", c.beyond_share_max, Range{.min = 0, .max = 1}, "",
      "A floor or ceiling found by the sweep has at most this share of the swept points beyond it (farther than "
      "its window and the labels' tolerance): nothing is below a floor or above a ceiling but outliers; a "
      "table's or a shelf's top has more.");
    v("min_span", c.min_span, Range{.min = 0, .max = 1}, "",
      "Least share of the image's width a surface's measured points span to be a floor, ceiling or wall.");
    v("span_ratio", c.span_ratio, Range{.min = 0, .max = 1}, "",
      "The farthest surface in a direction is the room's if it spans at least this share of the widest one "
      "in that direction (the convexity assumption; a patch seen through a doorway spans less).");
    v("camera_height_max_m", c.camera_height_max_m, Range{.min = 0.1, .max = 100}, "m",
      "A floor farther below the camera than this is not taken.");
    v("room_height_min_m", c.room_height_min_m, Range{.min = 0, .max = 10}, "m",
      "A ceiling is at least this high above the floor (building codes ask 2.1-2.5 m of a habitable room; "
      "lower only under a sloping roof): a lower level surface is a shelf's, a table's or a cabinet's.");
    v("wall_min_height_m", c.wall_min_height_m, Range{.min = 0, .max = 10}, "m",
      "A wall's points reach this high above the floor (or the image's top tenth): clutter stops lower.");
    v("wall_tall_share_min", c.wall_tall_share_min, Range{.min = 0, .max = 1}, "",
      "The share of a wall's points that reach wall_min_height_m (or the image's top tenth): a few stray "
      "points of another surface crossing the plane do not make a cabinet's front tall (0: one point is enough).");
    v("wall_foot_max_m", c.wall_foot_max_m, Range{.min = 0, .max = 1}, "m",
      "A matte wall measured only at its foot stands tall where a wall-like surface (the texture stage's) "
      "without depth runs from the image's top tenth down to within this height (a skirting) of its contact "
      "with the floor (0: only measured points count).");
    v("wall_min_width_m", c.wall_min_width_m, Range{.min = 0, .max = 10}, "m",
      "A wall's points and contact lines extend this far along it (5th to 95th percentile): a surface, not a "
      "vertical line such as a corner's edge, a pipe or a leg seen end-on.");
    v("corner_margin_m", c.corner_margin_m, Range{.min = 0, .max = 10}, "m",
      "Walls meet at corners (seed 000's cuboid): a wall candidate with the points of a wall beside it more than "
      "this far beyond its plane, seen past its ends (not through an opening in it), is a furniture face, and "
      "its direction is swept again beyond it (0: not asked).");
    v("wall_like_min", c.wall_like_min, Range{.min = 0, .max = 1}, "",
      "A wall's points are at least this share in the texture stage's wall-like mask (seed 000 ranks walls by "
      "texture); 0 = not asked.");
    v("label_dense_confidence_min", c.label_dense_confidence_min, Range{.min = 0, .max = 256}, "",
      "Pixels without a measured depth are labelled by their dense depth where its confidence (0..255) is at "
      "least this, else by the room surface their ray meets (256: never the dense depth).");
    v("label_region_votes_min", c.label_region_votes_min, Range{.min = 0, .max = 1000000}, "px",
      "A pixel without depth that the texture stage does not call wall-like is clutter, not the room surface "
      "its ray meets, when its colour region (seed 000's reflectance segmentation: one region, one surface) "
      "has at least this many pixels with a depth on or in front of the room's surfaces and more of them in "
      "front (0: the box alone decides).");
    v("label_region_outlier_share", c.label_region_outlier_share, Range{.min = 0, .max = 1}, "",
      "A measured pixel in front of the room's surface is that surface, not clutter, when at most this share of "
      "its colour region's measured pixels (label_region_votes_min at least) stand in front: a region is one "
      "surface (seed 000's segmentation), and its few pixels off it are stereo's mismatches (a repeated "
      "pattern, a floor nearer than the disparity range) (0: off).");
    v("label_on_wall_border_min", c.label_on_wall_border_min, Range{.min = 0, .max = 1}, "",
      "A patch of colour regions the texture stage does not call wall-like (a picture, a mirror, a hanging "
      "cabinet) whose border runs at least this share along wall-like regions labelled wall is clutter: an "
      "object on the wall, a few centimetres proud of it, within the depth's tolerance (0: off).");
}

constexpr int kMaxRoomWalls = 4;  // one per Manhattan direction: the cuboid

enum Label : std::uint8_t {  // CONTRACT pixel classes
    kLabelUnknown = 0,
    kLabelWall = 1,
    kLabelFloor = 2,
    kLabelCeiling = 3,
    kLabelBeyond = 4,
    kLabelDoor = 5,
    kLabelClutter = 6,
    kLabelWindow = 7,
};

struct RoomSurface {
    CameraPlane plane;
    int source_plane = -1;  // index into the frame's planes
    int support = 0;        // its plane's cells (source_plane >= 0), else the sweep's points that placed it
    double confidence = 0;  // 0..1
};

struct RoomModel {
    bool found = false;  // a floor or at least one wall
    bool has_floor = false, has_ceiling = false;
    RoomSurface floor, ceiling;
    int wall_count = 0;
    RoomSurface walls[kMaxRoomWalls];
    int wall_direction[kMaxRoomWalls] = {};  // 0..3: which Manhattan direction it faces
    cv::Vec3d up{0, -1, 0};                  // the room's up in the camera frame
    bool up_measured = false;                // from the floor or ceiling, not the nominal pitch
    cv::Vec3d directions[4];                 // the Manhattan frame's horizontal directions (walls' normals)
    double width_m = -1, depth_m = -1, height_m = -1;  // < 0: the opposite surfaces were not both seen
    double camera_height_m = -1;                       // above the floor; < 0 without a floor
    double pitch_deg = 0, roll_deg = 0;                // from up (the floor's normal)
    double yaw_deg = 0;                                // the optical axis against the Manhattan frame
};

// The room's box along the rays of one image row: 1/Z of each surface is linear in x (its value at
// x = 0 and its step), so the surface a ray leaves the box by is the one with the largest 1/Z (one
// division a pixel, where a depth is compared). Floor, ceiling, then the walls in their order.
struct BoxRow {
    static constexpr int kSurfaces = kMaxRoomWalls + 2;
    int count = 0;
    std::uint8_t label[kSurfaces] = {};  // kLabelFloor, kLabelCeiling or kLabelWall
    int wall[kSurfaces] = {};            // the wall's index, -1 for floor and ceiling
    float base[kSurfaces] = {}, step[kSurfaces] = {};

    BoxRow(const RoomModel& room, const RectifiedGeometry& g, int y);
    // The surface (index into the arrays above, -1: none) the ray through column x leaves the box by,
    // and its 1/Z there (0: none).
    int nearest(int x, float& inverse) const {
        inverse = 0;
        int out = -1;
        for (int s = 0; s < count; ++s) {
            const float w = base[s] + step[s] * static_cast<float>(x);
            if (w > inverse) inverse = w, out = s;
        }
        return out;
    }
    // The row's pixels 0..width-1 as runs of one nearest surface: run r covers start[r] .. start[r+1]-1
    // (start[count] = width) and its surface is surface[r] (-1: none), as nearest() gives it pixel by
    // pixel. The nearest surface's 1/Z is the largest of lines in x, so each surface holds one interval:
    // its ends from the lines' crossings, each checked with nearest() (where one is off by rounding, the
    // pixels between are runs of their own). Returns the count, or 0 where more than max_runs are needed.
    int runs(int width, int max_runs, int* start, int* surface) const;
};

// A pixel's depth for the labels (mm, 0 = none): the measured one, else the diffused one where its
// confidence is at least `confidence_min` (`dense`, `trust` may be null: none).
inline std::uint16_t label_depth_mm(const std::uint16_t* measured, const std::uint16_t* dense, const std::uint8_t* trust,
                                    int x, int confidence_min) {
    if (measured[x] != 0) return measured[x];
    if (dense != nullptr && trust[x] >= confidence_min) return dense[x];
    return 0;
}

// The camera's height, pitch and roll from the room's floor and up, and its yaw against direction 0.
void set_camera_angles(RoomModel& room);

class RoomBuilder {
public:
    RoomBuilder(const RoomConfig& cfg, cv::Size size, Arena& arena);

    // `plane_cells`: the plane of each cell of `cell_px` pixels (PlaneSegmentation::cell_planes());
    // `depth_mm`: the measured depth (CV_16UC1, 0 = none), swept along each direction of the room.
    // `wall_mask`: the texture stage's wall-like mask (CV_8UC1, or empty: every pixel may be wall).
    // `gray`: the rectified left image (CV_8UC1, 0 where no source pixel maps; empty: all in view).
    RoomModel build(const Plane* planes, int plane_count, const cv::Mat& plane_cells, int cell_px,
                    const cv::Mat& depth_mm, const cv::Mat& wall_mask, const RectifiedGeometry& g,
                    const cv::Mat& gray = cv::Mat());

    // Labels every pixel (CV_8UC1 out): the first room surface along its ray, against the depth
    // `depth_mm` (CV_16UC1, 0 = none): on it, nearer (clutter) or farther (seen through an opening).
    // `dense_mm`, `confidence`: the diffused depth and its confidence (or empty): used where nothing was measured.
    // `regions`, `wall_mask`: the colour segmentation's region ids (CV_16UC1, 0 = none) and the texture
    // stage's wall-like mask (CV_8UC1), or empty: where nothing was measured, a pixel that is not wall-like
    // in a region mostly in front of the room's surfaces is clutter; and a patch of regions that are not
    // wall-like, set in a wall, is clutter (an object on it).
    void label(const RoomModel& room, const RectifiedGeometry& g, const cv::Mat& depth_mm, const cv::Mat& dense_mm,
               const cv::Mat& confidence, cv::Mat& labels, const cv::Mat& regions = cv::Mat(),
               const cv::Mat& wall_mask = cv::Mat());

    // The farthest well-spanned surface facing `n` (into the room) among the measured points: its
    // distance d (n.X + d = 0), or < 0.
    struct Sweep {
        double d = -1;
        int points = 0;
        double span = 0;  // share of the image's width its points cover
    };
    // `extra`: indices of points that always count (the floor's and ceiling's contact lines), weighted.
    // `floor`: when given, a surface must stand tall on it (a wall, not clutter); `planes`: when given,
    // a surface's points must not be mostly on slanted planes (a floor, not a wall's foot).
    // `skip_bits`: points marked on these surfaces (kOnFloor, kOnCeiling, by mark_on()) are left out.
    // `along`: when given, a surface's points must extend wall_min_width_m along it in this direction.
    // `min_d`: surfaces nearer than this are not asked (nor count for the widest's span).
    Sweep sweep(const cv::Vec3d& n, std::uint8_t skip_bits, const int* extra, int extra_count,
                const CameraPlane* floor, const Plane* planes, const cv::Vec3d* along = nullptr, double min_d = 0);

private:
    static constexpr std::uint8_t kOnFloor = 1, kOnCeiling = 2;
    // Marks (bit) the points within the labels' tolerance of `plane`, clears it on the others.
    void mark_on(const CameraPlane& plane, std::uint8_t bit);
    // The candidate tests of sweep(): on the points' distances along its direction (s_).
    bool mostly_on_slanted_planes(const cv::Vec3d& n, double d, double half_window, const Plane* planes) const;
    // Per plane id (0: none, never slanted) whether the plane is more than floor_tilt_max_deg off facing n.
    void slanted_planes(const cv::Vec3d& n, const Plane* planes, bool slanted[256]) const;
    // Of the points the last sweep measured (s_, those not marked skip_bits), the share beyond the surface
    // at d: farther than its window and the labels' tolerance at their own depth.
    double share_beyond(double d, std::uint8_t skip_bits) const;
    bool looks_like_wall(double d, double half_window) const;
    bool stands_tall(double d, double half_window, const CameraPlane& floor, const int* contacts, int contact_count) const;
    bool slanted_at_edge_only_ = false;  // mostly_on_slanted_planes(): a floor's steep points only at the view's edge
    // Up where no plane measured it: within floor_tilt_max_deg of `base_up` (and perpendicular to
    // `wall_normal` when given), the direction along which the measured points below the camera gather
    // into the fewest heights (the floor, tops, grout lines).
    cv::Vec3d level_up(const cv::Vec3d& base_up, const Plane* planes, const cv::Vec3d* wall_normal);
    // The 5th-to-95th percentile extent along `along` of the unskipped points within half_window of d
    // (s_), the contact points `extra` weighted as in the sweep.
    // The points on the wall `beside` (within half_beside of it) that lie beyond the wall candidate at
    // distance d along the direction of s_ (distances_along()) by more than the corner margin and are
    // seen past its ends: their rays cross its plane outside [lo, hi] along `along` (its own points'
    // extent), not through an opening in it.
    int seen_past_end(double d, const cv::Vec3d& along, double lo, double hi, const CameraPlane& beside,
                      double half_beside, std::uint8_t skip_bits) const;
    // The sweep's half window at distance d: the depth's error there.
    double window_m(double d) const;
    // s_: every point's distance along -n (a plane facing n at distance d: s = d).
    void distances_along(const cv::Vec3d& n);
    // The 5th and 95th percentiles along `along` of a surface's points and contact points; false with none.
    bool extent_interval(const cv::Vec3d& along, double d, double half_window, std::uint8_t skip_bits, const int* extra,
                         int extra_count, double& lo, double& hi) const;
    double extent_along(const cv::Vec3d& along, double d, double half_window, std::uint8_t skip_bits, const int* extra,
                        int extra_count) const;

    static constexpr int kBins = 600;          // 2 cm bins from 0 to 12 m
    static constexpr double kBinM = 0.02;
    static constexpr int kSlots = 64;          // image columns, in 64 slots, for the span
    void gather(const cv::Mat& depth_mm, const RectifiedGeometry& g, const cv::Mat& plane_cells, int cell_px,
                const cv::Mat& wall_mask, const cv::Mat& gray);

    RoomConfig cfg_;
    cv::Size size_;
    // label()'s per colour region figures (pixels), over the region map's whole 16-bit range of ids.
    static constexpr int kRegionIds = 65536;
    struct RegionTally {
        std::uint32_t on_surface, in_front;  // measured pixels on the box's surface, in front of it
        std::uint32_t pixels, wall_like;
        // Of a patch's border: all, and along wall-like regions labelled wall. Of a wall-like region's
        // border: all, and along patches (the last one met in enclosing).
        std::uint32_t border, border_on_wall, enclosing;
    };
    RegionTally* tally_ = nullptr;
    std::int32_t* patch_ = nullptr;    // union-find over region ids: the patches of regions that are not wall-like
    std::uint8_t* on_wall_ = nullptr;  // per region id: its patch is an object on a wall
    std::uint8_t* plain_ = nullptr;    // per region id: mostly not wall-like
    // The object-on-a-wall rule of label(): marks on_wall_ for the regions, from labels' first pass;
    // returns the largest region id it tallied.
    int find_objects_on_walls(const cv::Mat& labels, const cv::Mat& regions, const cv::Mat& wall_mask);
    float *x_ = nullptr, *y_ = nullptr, *z_ = nullptr;
    std::uint8_t* slot_ = nullptr;
    std::uint16_t* column_ = nullptr;
    float* row_ = nullptr;
    float *view_top_ = nullptr, *view_bottom_ = nullptr;  // per sampled column, the view's first and last rows
    float* wall_like_to_ = nullptr;  // per sampled column, the last row of the unmeasured wall-like run from the top tenth (-1: none)
    double fy_ = 1;
    double* s_ = nullptr;          // the points' distances along the current sweep's direction
    std::uint8_t* on_ = nullptr;   // kOnFloor | kOnCeiling per point
    int max_plane_id_ = 0;         // the largest plane id among the points
    std::uint8_t* plane_of_ = nullptr;
    bool* wall_like_ = nullptr;
    int points_ = 0, columns_ = 0, step_ = 2;
    int *column_point_ = nullptr, *contact_ = nullptr, *floor_contact_ = nullptr, *heading_w_ = nullptr,
        *heading_bin_ = nullptr;
    float *heading_h1_ = nullptr, *heading_h2_ = nullptr;
    int* counts_ = nullptr;
    int* extent_bins_ = nullptr;  // extent_along()'s histogram
    double* sums_ = nullptr;
    std::uint64_t* masks_ = nullptr;
};

}  // namespace roomsense::algo
