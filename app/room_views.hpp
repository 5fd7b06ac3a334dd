// Drawings of the room stage's model for people, written by --dump beside the stages' images:
// `overlay.png` (the model, the depth edges and the planes' cells on the left image) and `topview.png`
// (the room from above). Dump-only code: it allocates, as every PNG write does.
#pragma once

#include "algo/core/frame_context.hpp"
#include "algo/depth/stereo_rig.hpp"

#include <opencv2/core.hpp>

namespace roomsense::app {

// The rectified left image (BGR) with the pixel classes blended at about 35 %, the room's edges (where
// the cuboid's surfaces meet, as far as a ray-cast of the box alone shows them) in green, the depth
// edges in seed 002's colours (occluding red, convex blue, concave yellow), the outlines of the planes'
// cells in white, a legend line of what the room stage found and one of the room's type (rule, frames
// fused), and the doors in view. Of the left image's size.
cv::Mat room_overlay(const algo::FrameContext& frame, const algo::RectifiedGeometry& g);

// The room seen from above (480 x 480 px) in its horizontal plane: x along the Manhattan direction
// nearest the camera's right, y along the one nearest its optical axis (or the camera's right and
// forward, levelled, without walls); the camera at the origin looking up the image with its horizontal
// field of view, the walls as lines (thick where their measured points are, thin across the box the
// other walls form), the doors, the measured points as faint dots in their class's colour, the camera's
// path over the sequence (the fuse stage's; earlier rooms dim), a metre grid and a title with the
// dimensions and the frames fused ("no room" when none was found).
cv::Mat room_topview(const algo::FrameContext& frame, const algo::RectifiedGeometry& g);

}  // namespace roomsense::app
