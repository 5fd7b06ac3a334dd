// FrameContext: what one frame's stages read and write, each part by name and type, so the data flow
// between stages is explicit and checked by the compiler. The pipeline owns one; a stage writes its
// parts (headers over its own arena buffers) and reads the parts of the stages before it. A part of a
// stage that did not run (disabled, or an invalid frame) is empty or false.
#pragma once

#include "algo/dense/diffusion.hpp"
#include "algo/dense/edge_regions.hpp"
#include "algo/depth/hysteresis_filter.hpp"
#include "algo/depth/stereo_rig.hpp"
#include "algo/geometry/depth_edges.hpp"
#include "algo/image/reflectance.hpp"
#include "algo/image/segmenter.hpp"
#include "algo/room/doors.hpp"
#include "algo/room/room_function.hpp"
#include "algo/room/room_map.hpp"
#include "algo/room/room_model.hpp"

#include <opencv2/core.hpp>

namespace roomsense::algo {

// Whether the views are the right way round (the stereo stage's check on the first frames).
struct PairCheck {
    bool checked = false;        // decided on this frame
    bool looks_swapped = false;  // this frame matched far better with left and right exchanged
    double matched_fraction = 0, swapped_matched_fraction = 0;
};

// What the loop's frame budget asks of this frame's stages (app/frame_budget.hpp sets it by level; all
// false: the full pipeline). A stage that sheds work reads its own flag.
struct Degradation {
    bool without_filter = false;            // the hysteresis filter does not run (the matcher's map goes on)
    bool fewer_iterations = false;          // diffuse: at most diffusion.degraded_max_iterations passes
    bool without_segmentation = false;      // reflectance, segment, texture do not run (diffuse uses its Sobel map)
    bool half_resolution_matching = false;  // stereo: the pair matched at half size, the disparity scaled up
};

struct FrameContext {
    Degradation degradation;

    // The pair as the camera delivered it (grey or BGR), and whether it could be read; the odometry.
    bool valid = false;
    char reason[256] = {};
    cv::Mat left, right;
    OdometryPose odometry;

    // rectify: the left view in the camera's format and in grey (an alias for grey cameras), the right in grey.
    cv::Mat rectified_left, rectified_left_gray, rectified_right_gray;
    // stereo: CV_16SC1 x16 disparity (0 = no match) and CV_8UC1 confidence; the exchanged-views check.
    cv::Mat disparity, confidence;
    int disparity_pixels = 0;
    PairCheck pair_check;
    // filter: the filtered disparity (x16, 0 = removed); the matcher's own map when the filter is off.
    cv::Mat disparity_filtered;
    int filtered_pixels = 0;
    HysteresisStats filter_stats;
    // depth: Z in mm of the filtered disparity (CV_16UC1, 0 = none).
    cv::Mat depth_mm;

    // reflectance, segment, texture (segment.enabled): the colour-image stages.
    bool segmented = false;
    ReflectanceStats reflectance_stats;
    cv::Mat gradient_x, gradient_y, chroma_r, chroma_g, smoothed_gray;  // reflectance's, CV_32FC1 / CV_8UC1
    cv::Mat regions, fine_regions;  // CV_16UC1 region ids (1.., 0 = none): the texture step's, the diffusion's
    SegmentStats segment_stats;
    cv::Mat wall_mask;  // CV_8UC1, 255 = wall-like (wall, floor or ceiling)
    int wall_regions = 0;
    double wall_fraction = 0;

    // diffuse: the region map it kept to, the dense disparity (px) and depth (mm), and its confidence.
    bool diffused = false;
    cv::Mat diffusion_regions, disparity_dense, depth_dense_mm, depth_confidence;
    EdgeRegionsStats region_stats;
    DiffusionStats diffusion_stats;

    // edges: seed 002's boundary classes per pixel (CV_8UC1 EdgeClass) and the surface regions between
    // the edges (CV_16UC1, 1.., 0 = edge, no depth or small).
    cv::Mat edge_labels;
    cv::Mat surface_regions;
    EdgeStats edge_stats;
    bool edges_found = false;

    // planes: the frame's planar surfaces (the stage's own array), and the plane of each grid cell
    // (CV_8UC1, plane index + 1, 0 = none) of plane_cell_px pixels.
    const Plane* planes = nullptr;
    int plane_count = 0;
    PlaneStats plane_stats;
    cv::Mat plane_cells;
    int plane_cell_px = 0;

    // room: the cuboid, and every left-image pixel's class (CV_8UC1, CONTRACT codes).
    bool room_built = false;
    RoomModel room;
    cv::Mat labels;  // refined by the doors stage (4 and 5)

    // doors: the room's open doors, closed doors and open boundaries; the wall-like mask less their
    // pixels (CV_8UC1, where the colour stages ran; else empty).
    DoorList doors;
    cv::Mat wall_mask_doors;

    // fuse: the room over the sequence (room and doors above are then the fused ones, in this frame's
    // camera frame), the map with the camera's pose and path; how far the room reaches along each of the
    // room's directions where no wall is known (a lower bound from the points, m).
    bool fused = false;
    const RoomMap* room_map = nullptr;
    double room_reach_m[4] = {};

    // function: what the room is for, the evidence it was decided on, and per door (doors' order) a guess
    // for the space seen through it (unknown for closed doors). The doors stage writes the guesses with
    // its doors.
    bool function_ran = false;
    RoomFunction function;
    RoomEvidence function_evidence;
    RoomFunction beyond[sizeof(DoorList::doors) / sizeof(Door)];
    double beyond_depth_m[sizeof(DoorList::doors) / sizeof(Door)] = {};
};

}  // namespace roomsense::algo
