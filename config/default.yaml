# roomsense configuration: every key with its unit, range and default.
# Written by 'roomsense --print-config'; config/default.yaml is this output with the defaults.

# Frame budget: a frame whose work (total less the wait for the frame, acquire) exceeds it is a deadline miss.
# unit: ms; a number in 1..10000; default: 100
budget_ms: 100

# Where 'roomsense run' takes stereo pairs from: sim = the simulated camera (sim.*), replay = a recorded capture (replay.path), v4l2 or libcamera = cameras (v4l2.* or libcamera.*, with calibration.path).
# one of sim,replay,v4l2,libcamera; default: sim
source: sim

degrade:
  # Shed work when frames run over budget_ms (docs/design.md, "The frame budget"): on, off, or auto = on for cameras (v4l2, libcamera), off for replays and the simulator, whose results must not depend on the machine.
  # one of auto,on,off; default: auto
  mode: auto
  # A frame whose work is under this share of budget_ms counts towards coming down a level.
  # a number in 0.1..1; default: 0.7
  recover_ratio: 0.7
  # Frames in a row under recover_ratio before the level comes down one step (doubled after a try that missed).
  # unit: frames; an integer in 1..100000; default: 30
  recover_frames: 30
  # The highest level used: 1 no segmentation, 2 no hysteresis filter and fewer diffusion iterations, 3 half-resolution matching, 4 every other frame skipped.
  # an integer in 0..4; default: 4
  max_level: 4
  # The lowest level: a board that always runs degraded starts and stays at or above it (at most max_level).
  # an integer in 0..4; default: 0
  min_level: 0

sim:
  # Seed of the simulated room: the same seed gives the same room, pose and noise.
  # an integer in 0..2147483647; default: 1
  seed: 1
  # Room function of the simulated room; auto = drawn from the seed.
  # one of auto,hall,corridor,kitchen,dining,bedroom,bathroom; default: auto
  kind: auto
  # trajectory = a robot-like drive (3 cm and 1 degree per frame, turning at obstacles); static = one pose.
  # one of trajectory,static; default: trajectory
  motion: trajectory
  # Width of the simulated images.
  # unit: px; an integer in 64..4096; default: 640
  width: 640
  # Height of the simulated images.
  # unit: px; an integer in 48..4096; default: 480
  height: 480
  # Horizontal field of view of the simulated cameras (sets fx = fy).
  # unit: deg; a number in 30..120; default: 75
  hfov_deg: 75
  # Stereo baseline of the simulated head (a small robot head: 5-12 cm).
  # unit: m; a number in 0.01..0.5; default: 0.06
  baseline_m: 0.06
  # Time between simulated frames (their timestamps; rendering runs as fast as it can).
  # unit: ms; a number in 1..10000; default: 100
  frame_period_ms: 100
  # Lighting of the simulated room; auto = dim in about 1 of 5 rooms.
  # one of auto,normal,dim; default: auto
  lighting: auto
  # Doors in the simulated room; -1 = as its kind usually has.
  # an integer in -1..3; default: -1
  doors: -1
  # Turns the right simulated camera by this much, unknown to its calibration (a small rectification error).
  # unit: deg; a number in 0..2; default: 0
  rectification_error_deg: 0
  # The simulated drive reports wheel odometry with a robot's drift (2 % scale, 1.5 deg/m heading bias, random error per step); 'simulate' writes it as odometry/data.csv.
  # true or false; default: true
  odometry: true

replay:
  # Capture directory replayed by 'run' with source replay ('roomsense replay CAPTURE' overrides it).
  # a string; default: ""
  path: ""
  # A frame sequence without timestamps.csv (and a single frame directory): frame k is stamped k times this period.
  # unit: ms; a number in 0.001..100000; default: 50
  frame_period_ms: 50
  # ASL captures: a right image further than this in time from the left one makes no pair.
  # unit: ms; a number in 0..1000; default: 2
  max_skew_ms: 2
  # Deliver frames at the pace of their timestamps, as the camera did; false = as fast as the loop runs.
  # true or false; default: false
  realtime: false
  # At the end of the capture start again from its first frame, times and sequence numbers going on (for soak runs); --frames stops it.
  # true or false; default: false
  loop: false

v4l2:
  # two_nodes = a left and a right capture node; side_by_side = one node whose frame is 2*width x height, the left view in its left half (common USB stereo cameras).
  # one of two_nodes,side_by_side; default: two_nodes
  layout: two_nodes
  # The left camera's node (side_by_side: the one node).
  # a string; default: "/dev/video0"
  left_device: "/dev/video0"
  # The right camera's node (two_nodes only).
  # a string; default: "/dev/video1"
  right_device: "/dev/video1"
  # Width of one view; the camera must offer it (roomsense devices lists what it does).
  # unit: px; an integer in 16..8192, a multiple of 2; default: 640
  width: 640
  # Height of one view.
  # unit: px; an integer in 16..8192; default: 480
  height: 480
  # The cameras' format; auto takes the first of GREY, YUYV, MJPEG offered at the size (MJPEG costs a decode per frame).
  # one of auto,grey,yuyv,mjpeg; default: auto
  pixel_format: auto
  # YUYV and MJPEG: deliver the left view in colour, for the colour segmentation; false = grey.
  # true or false; default: false
  colour: false
  # Frame rate asked of the cameras (VIDIOC_S_PARM); the start-up report says what they chose.
  # unit: Hz; a number in 0.1..1000; default: 20
  frame_rate_hz: 20
  # Memory-mapped buffers per node, requested once at start-up.
  # unit: buffers; an integer in 2..32; default: 4
  buffers: 4
  # Left and right buffers whose timestamps differ by more than this make no pair (two_nodes).
  # unit: ms; a number in 0..1000; default: 5
  max_skew_ms: 5
  # No frame for this many frame periods: an invalid frame flagged as a stalled camera.
  # unit: frame periods; an integer in 1..1000; default: 5
  stall_periods: 5
  # An unplugged camera (ENODEV) is reopened after this, doubling up to reopen_backoff_max_ms.
  # unit: ms; an integer in 1..60000; default: 250
  reopen_backoff_ms: 250
  # The longest wait between reopen attempts.
  # unit: ms; an integer in 1..600000; default: 4000
  reopen_backoff_max_ms: 4000
  # auto = the camera's automatic exposure; fixed = exposure_ms (an error where the camera has no such control); leave = as the camera is set.
  # one of auto,fixed,leave; default: auto
  exposure: auto
  # The fixed exposure time.
  # unit: ms; a number in 0.1..1000; default: 10
  exposure_ms: 10
  # auto, fixed (gain_value) or leave, as for exposure.
  # one of auto,fixed,leave; default: auto
  gain: auto
  # The fixed gain, in the camera's own units (V4L2_CID_GAIN; roomsense devices shows its range).
  # an integer in 0..100000; default: 32
  gain_value: 32

libcamera:
  # The libcamera module to load; empty = roomsense_libcamera.so beside the executable.
  # a string; default: ""
  module: ""
  # The left camera: its index in libcamera's list (roomsense devices) or its id.
  # a string; default: "0"
  left_camera: "0"
  # The right camera, as left_camera.
  # a string; default: "1"
  right_camera: "1"
  # Width of each camera's stream.
  # unit: px; an integer in 16..8192, a multiple of 2; default: 640
  width: 640
  # Height of each camera's stream.
  # unit: px; an integer in 16..8192, a multiple of 2; default: 480
  height: 480
  # Frame rate asked of the cameras (FrameDurationLimits).
  # unit: Hz; a number in 0.1..1000; default: 20
  frame_rate_hz: 20
  # Buffers (and requests) per camera, made once.
  # unit: buffers; an integer in 2..32; default: 4
  buffers: 4
  # Left and right frames whose sensor timestamps differ by more than this make no pair.
  # unit: ms; a number in 0..1000; default: 5
  max_skew_ms: 5
  # No pair for this many frame periods: an invalid frame flagged as a stalled camera.
  # unit: frame periods; an integer in 1..1000; default: 5
  stall_periods: 5
  # auto = the cameras' automatic exposure and gain; fixed = exposure_ms and analogue_gain.
  # one of auto,fixed; default: auto
  exposure: auto
  # The fixed exposure time.
  # unit: ms; a number in 0.01..1000; default: 10
  exposure_ms: 10
  # The fixed analogue gain.
  # a number in 1..64; default: 1
  analogue_gain: 1

calibration:
  # Calibration file used instead of the capture's own (calib.yaml, intrinsics.yml, sensor.yaml, ...); empty = the capture's.
  # a string; default: ""
  path: ""
  # Second calibration file where the format has two (extrinsics.yml, cam1 sensor.yaml, right camera_info).
  # a string; default: ""
  extrinsics_path: ""
  # Factor that turns the file's T into metres (0.001 for a T in millimetres).
  # a number in 1e-06..1000; default: 1
  translation_scale_to_m: 1
  # Smallest plausible stereo baseline; a smaller one is reported as a unit error.
  # unit: m; a number in 0.0001..10; default: 0.005
  min_baseline_m: 0.005
  # Largest plausible stereo baseline; a larger one is reported as a unit error.
  # unit: m; a number in 0.001..100; default: 1
  max_baseline_m: 1

rectify:
  # cv::stereoRectify free scaling: 0 = only valid pixels, 1 = all source pixels, -1 = OpenCV's default.
  # a number in -1..1; default: 0
  alpha: 0
  # Use R1 R2 P1 P2 from the calibration when it has them; false = always compute them from R and T.
  # true or false; default: true
  use_calibration_rectification: true
  # Processing width: the rectified images and every stage after are this wide (e.g. 320 for a 640x480 camera); 0 = the camera's width. Set with output_height.
  # unit: px; an integer in 0..8192; default: 0
  output_width: 0
  # Processing height; 0 = the camera's. Both 0, or both set.
  # unit: px; an integer in 0..8192; default: 0
  output_height: 0

stereo:
  # Matcher: bm = OpenCV StereoBM with a left-right check (the default, faster), sgbm = StereoSGBM 3-way.
  # one of bm,sgbm; default: bm
  algorithm: bm
  # Disparity search range of the stereo matcher, a multiple of 16.
  # unit: px; an integer in 16..256, a multiple of 16; default: 64
  num_disparities: 64
  # Matching window side (odd).
  # unit: px; an odd integer in 3..21; default: 9
  block_size: 9
  # Best match must beat the second best by this margin.
  # unit: %; an integer in 0..100; default: 15
  uniqueness_ratio: 15
  # StereoBM: windows with less texture than this give no match.
  # an integer in 0..1000; default: 10
  texture_threshold: 10
  # Disparity blobs smaller than this are removed as speckles (0 = off).
  # unit: px; an integer in 0..10000; default: 100
  speckle_window_px: 100
  # Largest disparity step inside one speckle blob.
  # unit: px; an integer in 0..16; default: 2
  speckle_range_px: 2
  # Keep a match only when the right view's disparity agrees (the right view is matched too).
  # true or false; default: true
  left_right_check: true
  # Largest left-right disagreement a kept match may have.
  # unit: px; a number in 0..16; default: 1
  left_right_max_diff_px: 1
  # Pixels dropped on the near side of a depth jump, where block matching fattens surfaces (0 = off).
  # unit: px; an integer in 0..32; default: 5
  discontinuity_guard_px: 5
  # A disparity difference larger than this between nearby valid pixels is a depth jump.
  # unit: px; a number in 0.25..16; default: 1
  discontinuity_jump_px: 1
  # How far apart (along a row or column) two valid pixels may be to see a jump between them.
  # unit: px; an integer in 1..16; default: 4
  discontinuity_reach_px: 4
  # Mean horizontal gradient at which a match's confidence is full (255).
  # unit: grey levels; a number in 0.1..255; default: 12
  confident_texture: 12

filter:
  # Filter the matcher's disparity (false: the matcher's output goes on as it is).
  # true or false; default: true
  enabled: true
  # median = each valid pixel becomes the median of the valid pixels in its window (the default: the best for its cost, docs/results.md); hysteresis = seed 000's iterative hysteresis filter and reconstruction.
  # one of median,hysteresis; default: median
  method: median
  # The median's window side; a pixel keeps a disparity when at least half of its window has one.
  # unit: px; an odd integer in 3..9; default: 3
  median_window_px: 3
  # Core block side; 0 = round(sqrt(image width / 10)) (seed 000, typical 7).
  # unit: px; an integer in 0..256; default: 0
  core_block_px: 0
  # Macro block side; 0 = round(image width / 10) (seed 000, typical 50).
  # unit: px; an integer in 0..1024; default: 0
  macro_block_px: 0
  # Macro-block threshold in sigmas is this over the pixel density P (seed 000: 0.25/P, 1.0 at 25 %).
  # a number in 0.001..100; default: 0.25
  macro_threshold: 0.25
  # Core-block threshold in sigmas is this over the pixel density P (seed 000: 0.175/P, 0.7 at 25 %).
  # a number in 0.001..100; default: 0.175
  core_threshold: 0.175
  # Neighbours belong to one region when their disparities differ by at most this (seed 000: a depth limit of 300 in 16-bit depth; here in disparity).
  # unit: px; a number in 0.0625..64; default: 1
  neighbour_limit_px: 1
  # A hysteresis pixel's region is significant from this share of a macro block on.
  # a number in 0..1; default: 0.02
  min_region_fraction: 0.02
  # Confidence from which a pixel counts in the block statistics (sigma).
  # an integer in 0..255; default: 128
  high_confidence: 128
  # Most passes of the filter (seed 000 iterates until few pixels change; on Middlebury a third pass changes no figure: docs/results.md).
  # an integer in 1..100; default: 2
  max_iterations: 2
  # The passes stop when fewer than this share of the pixels become noise in one (seed 000, step 7).
  # a number in 0..1; default: 0.001
  convergence_fraction: 0.001
  # Morphological reconstruction of the filtered map under the matcher's map (seed 000, step 8).
  # true or false; default: true
  reconstruct: true

reflectance:
  # 3x3 bilateral filter on the left image before the gradients (seed 000's colour pre-processing).
  # true or false; default: true
  bilateral: true
  # Range sigma of the bilateral filter (mean channel difference).
  # unit: grey levels; a number in 0.1..255; default: 12
  bilateral_sigma_grey: 12
  # A gradient across which the chromaticity (r, g) changes by at least this (|dr| + |dg|) is a reflectance change; below it the intensity change is shading (extended Weiss-Tappen rule).
  # a number in 0.0001..2; default: 0.02
  chroma_threshold: 0.02
  # A gradient of |d log I| at least this is a reflectance change even at constant chromaticity: lighting varies smoothly, a grey table against a white wall does not.
  # unit: log intensity; a number in 0.001..10; default: 0.25
  shading_max_step: 0.25
  # Segment on reflectance-only gradients (seed 000's figure F); false keeps every gradient (figure E).
  # true or false; default: true
  reflectance_only: true

segment:
  # Run the colour-image stages (reflectance, segment, texture): the region map and the wall-like mask.
  # true or false; default: true
  enabled: true
  # Two regions merge across a boundary whose reflectance step is at most the strongest one inside either plus this over its size in pixels (larger: fewer, larger regions).
  # unit: log intensity x px; a number in 0..100000; default: 100
  merge_scale: 100
  # The same for the fine map, which the diffusion keeps to: smaller, so that its regions keep the borders of objects that the map at merge_scale (the texture step's) lets go.
  # unit: log intensity x px; a number in 0..100000; default: 20
  fine_merge_scale: 20
  # Most regions in the region map (while there are more, the smallest join their neighbours).
  # an integer in 1..65535; default: 256
  max_regions: 256
  # Smallest region, as a share of the image; smaller ones join the neighbour across their weakest boundary.
  # a number in 0..1; default: 0.0005
  min_region_fraction: 0.0005
  # Regions narrower than this (from their area and perimeter) join the neighbour across their weakest boundary: the strips an antialiased or blurred boundary leaves between its two sides.
  # unit: px; a number in 0..1000; default: 6
  min_width_px: 6
  # A boundary's change of mean chromaticity |dr| + |dg| (r, g = R, G over R + G + B) counts this much log-intensity step: a change of colour at equal brightness is a boundary too.
  # unit: log intensity; a number in 0..100; default: 1
  chroma_weight: 1

texture:
  # Soft threshold: a region's co-occurrence homogeneity (H) above this (seed 000).
  # a number in 0..1; default: 0.99
  soft.homogeneity_min: 0.99
  # Score when the soft homogeneity threshold is met (seed 000).
  # a number in 0..10; default: 1
  soft_weight.homogeneity: 1
  # Hard threshold: homogeneity (H) above this scores the hard weight when the soft one is missed (seed 000).
  # a number in 0..1; default: 0.96
  hard.homogeneity_min: 0.96
  # Score when only the hard homogeneity threshold is met (seed 000).
  # a number in 0..10; default: 0.8
  hard_weight.homogeneity: 0.8
  # Soft threshold: a region's co-occurrence contrast (C) below this (seed 000).
  # a number in 0..100; default: 0.0275
  soft.contrast_max: 0.0275
  # Score when the soft contrast threshold is met (seed 000).
  # a number in 0..10; default: 1
  soft_weight.contrast: 1
  # Hard threshold: contrast (C) below this scores the hard weight when the soft one is missed (seed 000).
  # a number in 0..100; default: 0.0475
  hard.contrast_max: 0.0475
  # Score when only the hard contrast threshold is met (seed 000).
  # a number in 0..10; default: 0.7
  hard_weight.contrast: 0.7
  # Soft threshold: a region's co-occurrence correlation (R) above this (seed 000).
  # a number in -1..1; default: 0.9
  soft.correlation_min: 0.9
  # Score when the soft correlation threshold is met (seed 000).
  # a number in 0..10; default: 0.9
  soft_weight.correlation: 0.9
  # Hard threshold: correlation (R) above this scores the hard weight when the soft one is missed (seed 000).
  # a number in -1..1; default: 0.85
  hard.correlation_min: 0.85
  # Score when only the hard correlation threshold is met (seed 000).
  # a number in 0..10; default: 0.6
  hard_weight.correlation: 0.6
  # Soft threshold: a region's co-occurrence energy (U) above this (seed 000).
  # a number in 0..1; default: 0.6
  soft.energy_min: 0.6
  # Score when the soft energy threshold is met (seed 000).
  # a number in 0..10; default: 0.3
  soft_weight.energy: 0.3
  # Hard threshold: energy (U) above this scores the hard weight when the soft one is missed (seed 000).
  # a number in 0..1; default: 0.3
  hard.energy_min: 0.3
  # Score when only the hard energy threshold is met (seed 000).
  # a number in 0..10; default: 0.1
  hard_weight.energy: 0.1
  # Soft threshold: a region's co-occurrence entropy (E) below this (seed 000).
  # a number in 0..20; default: 5.5
  soft.entropy_max: 5.5
  # Score when the soft entropy threshold is met (seed 000).
  # a number in 0..10; default: 0.8
  soft_weight.entropy: 0.8
  # Hard threshold: entropy (E) below this scores the hard weight when the soft one is missed (seed 000).
  # a number in 0..20; default: 7
  hard.entropy_max: 7
  # Score when only the hard entropy threshold is met (seed 000).
  # a number in 0..10; default: 0.5
  hard_weight.entropy: 0.5
  # A region is wall-like when its texture score exceeds this (seed 000: 3.0 of 4.0).
  # a number in 0..10; default: 3
  score_threshold: 3
  # A wall-like region spans more than this share of the image (seed 000: Iw * Ih / 15).
  # a number in 0..1; default: 0.06666666667
  min_span_fraction: 0.06666666667
  # A wall-like region's mean grey level is above this (seed 000: 100 / 255).
  # unit: grey levels; a number in 0..255; default: 100
  min_mean_grey: 100
  # Judge the grey-level test as if the image's median grey were 128, as an auto-exposed camera (the seed's) delivers it: a dimly lit room's walls are not all below 100; false = the absolute 100 / 255.
  # true or false; default: true
  normalise_exposure: true
  # Grey levels of the co-occurrence matrix (8, as MATLAB's graycomatrix, which the seed's thresholds fit).
  # an integer in 2..64; default: 8
  levels: 8

regions:
  # Region map for the diffusion (until the 2D segmentation): a disparity step larger than this between valid neighbours is a region border.
  # unit: px; a number in 0.0625..64; default: 1
  depth_jump_px: 1
  # Region map for the diffusion: pixels whose 3x3 Sobel |Gx| + |Gy| (0..2040) reaches this are region borders (2041 = depth edges only).
  # unit: grey levels; an integer in 1..2041; default: 100
  gradient_threshold: 100

diffusion:
  # Run the piecewise isotropic diffusion (seed 000): the filtered disparity made dense inside regions.
  # true or false; default: true
  enabled: true
  # estimation: known disparities stay as they are, holes are filled; filtering: known ones are smoothed too (seed 000's two modes).
  # one of estimation,filtering; default: estimation
  mode: estimation
  # Filtering mode: weight of a known disparity against its 4 neighbours (each weight 1).
  # a number in 0.001..1000; default: 1
  data_weight: 1
  # Converged when the largest residual |A u - B| / diag is below this (seed 000: AbsErrTol; its solver comparison converges to 0.01).
  # unit: px; a number in 1e-06..10; default: 0.01
  abs_err_tol_px: 0.01
  # Most passes over the blocks per multigrid level (seed 000: MaxItr); a frame that hits it reports converged: false.
  # an integer in 1..100000; default: 500
  max_iterations: 500
  # Most passes per level on frames the frame budget degrades to fewer diffusion iterations (docs/design.md, "The frame budget").
  # an integer in 1..100000; default: 40
  degraded_max_iterations: 40
  # Multigrid levels (1 = none); each halves the size, the coarsest is at least two blocks wide.
  # an integer in 1..8; default: 4
  levels: 4
  # Side of the blocks the image is solved in (the working set of one block visit).
  # unit: px; an integer in 4..256; default: 16
  block_px: 16
  # Multigrid level k (0 = finest) is solved to abs_err_tol_px times this to the k (a coarse level only starts the next).
  # a number in 1..100; default: 2
  coarse_tolerance_factor: 2
  # A block is visited again while a visit moves it, or a neighbour's border, by more than this times the level's tolerance; convergence is still decided by the exact residual (this only orders the work).
  # a number in 0.1..100; default: 3
  visit_change_factor: 3
  # After each full visit of a block (its rows, then its columns) this many visits solve its columns only (half the work; 0 = every visit full).
  # an integer in 0..16; default: 2
  column_visits: 2
  # Filtered disparities under this are no sample (the matcher's search floor: disparity 0 never wins, so under 1 px its sub-pixel fit leans on a value it cannot confirm; such depths lie beyond fx * baseline / 1 px). Every dense value is a mean of samples, so none is under it either.
  # unit: px; a number in 0..64; default: 1
  min_disparity_px: 1
  # Dense confidence (depth_confidence.png): a diffused pixel farther than this from the nearest sample of its region (along the region) is guessed, confidence 0; nearer ones fall from 254 next to a sample to 1 at this distance (255 = a sample).
  # unit: px; a number in 1..1000; default: 32
  support_radius_px: 32
  # Dense confidence: a diffused pixel whose disparity differs from that nearest sample's by more than this is guessed too (the solve carried it across a step the region map would call a depth edge, as regions.depth_jump_px); smaller differences lower the confidence in proportion.
  # unit: px; a number in 0.0625..64; default: 1
  support_change_px: 1

edges:
  # Depth edges (seed 000): the small scale s of the second difference d(p+s) + d(p-s) - 2 d(p).
  # unit: px; an integer in 1..32; default: 2
  scale_small_px: 2
  # Depth edges: the large scale of the second difference (weak creases).
  # unit: px; an integer in 1..64; default: 9
  scale_large_px: 9
  # Depth edges: length of the slope estimates on either side of a disparity step.
  # unit: px; an integer in 1..32; default: 4
  slope_px: 4
  # Occluding edge: the far side at least this share farther than the near side (Z_far / Z_near - 1).
  # a number in 0.001..10; default: 0.05
  jump_depth_ratio: 0.05
  # Occluding edge: the step beyond the slopes at least this many px (stereo noise floor).
  # unit: px; a number in 0..64; default: 0.5
  jump_min_px: 0.5
  # Crease (convex / concave): the change of the disparity's slope across it at least this.
  # unit: px/px; a number in 0..10; default: 0.015
  crease_slope_change: 0.015
  # Crease: |second difference| at least this many px at any scale (noise floor).
  # unit: px; a number in 0..64; default: 0.2
  crease_min_px: 0.2
  # A chain is kept only with one pixel past this times its class's thresholds.
  # a number in 1..100; default: 1.25
  hysteresis_ratio: 1.25
  # Chains (8-connected edge pixels) with fewer pixels are dropped.
  # unit: px; an integer in 1..1000000; default: 12
  min_chain_px: 12
  # Surface regions (4-connected non-edge pixels with depth) with fewer pixels get id 0.
  # unit: px; an integer in 1..1000000; default: 200
  min_region_px: 200
  # Most surface regions per frame (in raster order); further ones are counted as overflow.
  # an integer in 1..65535; default: 1024
  max_regions: 1024

planes:
  # Side of the square cells the image is cut into; a cell is the unit surfaces grow by.
  # unit: px; an integer in 4..64; default: 16
  cell_px: 16
  # Share of a cell's pixels that must have a disparity for the cell to take part.
  # a number in 0.01..1; default: 0.1
  cell_min_valid: 0.1
  # A cell seeds a surface when its samples fit one disparity plane within this RMS (a few times the matcher's sub-pixel noise).
  # unit: px; a number in 0.01..10; default: 0.25
  cell_rms_max_px: 0.25
  # A neighbouring cell joins a surface when its samples fit the surface's plane within this RMS.
  # unit: px; a number in 0.01..10; default: 0.5
  grow_rms_max_px: 0.5
  # ... and within this many times the RMS about the cell's own plane (a cell beyond a crease fits its own plane better).
  # a number in 1..100; default: 2
  grow_rms_ratio: 2
  # Two surfaces merge when all their samples fit one plane within this RMS (and their normals agree).
  # unit: px; a number in 0.01..10; default: 0.5
  merge_rms_max_px: 0.5
  # Two surfaces merge only when their normals are within this angle.
  # unit: deg; a number in 0..90; default: 10
  merge_angle_deg: 10
  # Fewest cells a surface needs to be kept.
  # unit: cells; an integer in 1..10000; default: 4
  min_plane_cells: 4
  # Most surfaces per frame (fixed memory); more are counted as overflow and dropped.
  # an integer in 1..64; default: 32
  max_planes: 32
  # Also use the dense (diffused) disparity where its confidence is high enough.
  # true or false; default: false
  use_dense: false
  # Least diffusion confidence (0..255) of a dense sample the plane fits use (with use_dense).
  # an integer in 0..255; default: 200
  dense_confidence_min: 200
  # The final fit of each surface: irls = seed 000's re-weighted least squares on inverse depth; ransac = 3-point RANSAC then least squares on its inliers, for comparison only.
  # one of irls,ransac; default: irls
  fitter: irls
  # RANSAC's inlier distance to the plane (the comparison fitter only).
  # unit: m; a number in 0.001..1; default: 0.02
  ransac_threshold_m: 0.02
  # RANSAC's hypotheses per surface (the comparison fitter only).
  # an integer in 1..100000; default: 200
  ransac_iterations: 200
  # Re-weighted passes of the robust plane fit after its least-squares start.
  # an integer in 0..50; default: 5
  fit.iterations: 5
  # Huber's constant: residuals beyond this many robust sigmas (1.4826 MAD) weigh less.
  # unit: sigma; a number in 0.1..10; default: 1.345
  fit.huber_k: 1.345
  # Fewest depth samples a plane is fitted to.
  # unit: px; an integer in 3..1000000; default: 30
  fit.min_samples: 30

room:
  # The floor's normal is within this of the camera's nominal up (its pitch and roll range): a steeper plane is not floor or ceiling.
  # unit: deg; a number in 0..90; default: 25
  floor_tilt_max_deg: 25
  # The camera's pitch as mounted (> 0 looks up): gives up where neither floor nor ceiling is seen.
  # unit: deg; a number in -90..90; default: 0
  nominal_pitch_deg: 0
  # A wall's normal is within this of horizontal (perpendicular to up).
  # unit: deg; a number in 0..45; default: 12
  horizontal_tol_deg: 12
  # A wall's normal is within this of one of the Manhattan frame's four horizontal directions.
  # unit: deg; a number in 0..45; default: 12
  manhattan_tol_deg: 12
  # Least share of the image a plane's cells cover for it to be a floor, ceiling or wall.
  # a number in 0..1; default: 0.01
  min_support_fraction: 0.01
  # Where the walls' up found no floor and the ceiling then measured up, the floor is swept for again along the ceiling's up; steep planes' points refuse it only at the view's bottom edge (a wall seen from near), not where furniture stands on a far strip of floor.
  # true or false; default: true
  floor_from_ceiling: true
  # A pixel is on a room surface when its depth is within this (or label_tolerance_rel of the depth, the larger) of the surface's; nearer is clutter, farther is seen through an opening.
  # unit: m; a number in 0..5; default: 0.05
  label_tolerance_m: 0.05
  # The tolerance of label_tolerance_m relative to the depth (stereo depth error grows with depth).
  # a number in 0..1; default: 0.04
  label_tolerance_rel: 0.04
  # The labels' tolerance is also at least this much disparity at the pixel's depth, Z^2 dd / (f B): stereo's depth error grows with the square of the depth, faster than label_tolerance_rel allows far off.
  # unit: px; a number in 0..16; default: 0.5
  label_tolerance_px: 0.5
  # Half-width of the window in which measured points count for a surface at one distance (the sweep).
  # unit: m; a number in 0.005..1; default: 0.04
  sweep_window_m: 0.04
  # The sweep's window relative to the distance (stereo depth error grows with it), if larger.
  # a number in 0..0.5; default: 0.02
  sweep_window_rel: 0.02
  # A surface's peak in the sweep holds this many times the points of the windows three widths off (a surface seen edge-on spreads its points evenly and has no peak).
  # a number in 0..100; default: 0
  sweep_prominence: 0
  # A floor or ceiling found by the sweep has at most this share of the swept points beyond it (farther than its window and the labels' tolerance): nothing is below a floor or above a ceiling but outliers; a table's or a shelf's top has more.
  # a number in 0..1; default: 0.1
  beyond_share_max: 0.1
  # Least share of the image's width a surface's measured points span to be a floor, ceiling or wall.
  # a number in 0..1; default: 0.1
  min_span: 0.1
  # The farthest surface in a direction is the room's if it spans at least this share of the widest one in that direction (the convexity assumption; a patch seen through a doorway spans less).
  # a number in 0..1; default: 0.7
  span_ratio: 0.7
  # A floor farther below the camera than this is not taken.
  # unit: m; a number in 0.1..100; default: 3
  camera_height_max_m: 3
  # A ceiling is at least this high above the floor (building codes ask 2.1-2.5 m of a habitable room; lower only under a sloping roof): a lower level surface is a shelf's, a table's or a cabinet's.
  # unit: m; a number in 0..10; default: 2
  room_height_min_m: 2
  # A wall's points reach this high above the floor (or the image's top tenth): clutter stops lower.
  # unit: m; a number in 0..10; default: 1.5
  wall_min_height_m: 1.5
  # The share of a wall's points that reach wall_min_height_m (or the image's top tenth): a few stray points of another surface crossing the plane do not make a cabinet's front tall (0: one point is enough).
  # a number in 0..1; default: 0.02
  wall_tall_share_min: 0.02
  # A matte wall measured only at its foot stands tall where a wall-like surface (the texture stage's) without depth runs from the image's top tenth down to within this height (a skirting) of its contact with the floor (0: only measured points count).
  # unit: m; a number in 0..1; default: 0.15
  wall_foot_max_m: 0.15
  # A wall's points and contact lines extend this far along it (5th to 95th percentile): a surface, not a vertical line such as a corner's edge, a pipe or a leg seen end-on.
  # unit: m; a number in 0..10; default: 0.15
  wall_min_width_m: 0.15
  # Walls meet at corners (seed 000's cuboid): a wall candidate with the points of a wall beside it more than this far beyond its plane, seen past its ends (not through an opening in it), is a furniture face, and its direction is swept again beyond it (0: not asked).
  # unit: m; a number in 0..10; default: 0.25
  corner_margin_m: 0.25
  # A wall's points are at least this share in the texture stage's wall-like mask (seed 000 ranks walls by texture); 0 = not asked.
  # a number in 0..1; default: 0
  wall_like_min: 0
  # Pixels without a measured depth are labelled by their dense depth where its confidence (0..255) is at least this, else by the room surface their ray meets (256: never the dense depth).
  # an integer in 0..256; default: 128
  label_dense_confidence_min: 128
  # A pixel without depth that the texture stage does not call wall-like is clutter, not the room surface its ray meets, when its colour region (seed 000's reflectance segmentation: one region, one surface) has at least this many pixels with a depth on or in front of the room's surfaces and more of them in front (0: the box alone decides).
  # unit: px; an integer in 0..1000000; default: 20
  label_region_votes_min: 20
  # A measured pixel in front of the room's surface is that surface, not clutter, when at most this share of its colour region's measured pixels (label_region_votes_min at least) stand in front: a region is one surface (seed 000's segmentation), and its few pixels off it are stereo's mismatches (a repeated pattern, a floor nearer than the disparity range) (0: off).
  # a number in 0..1; default: 0.5
  label_region_outlier_share: 0.5
  # A patch of colour regions the texture stage does not call wall-like (a picture, a mirror, a hanging cabinet) whose border runs at least this share along wall-like regions labelled wall is clutter: an object on the wall, a few centimetres proud of it, within the depth's tolerance (0: off).
  # a number in 0..1; default: 0.9
  label_on_wall_border_min: 0.9

doors:
  # Cell of the grid in a wall's plane (seed 001's projection of the depth onto the wall).
  # unit: m; a number in 0.01..0.5; default: 0.05
  cell_m: 0.05
  # The grid covers this much of a wall along it, centred on the camera (memory: length x height / cell^2).
  # unit: m; a number in 1..100; default: 16
  wall_length_max_m: 16
  # The grid covers the wall from the floor up to this height.
  # unit: m; a number in 1..20; default: 3.2
  wall_height_max_m: 3.2
  # A doorway is at least this wide (seed 001: 0.6-1.3 m).
  # unit: m; a number in 0.1..5; default: 0.6
  door_width_min_m: 0.6
  # A doorway is at most this wide; between it and boundary_width_min_m the nearer one is taken.
  # unit: m; a number in 0.1..5; default: 1.3
  door_width_max_m: 1.3
  # An opening whose top is seen is at least this high (seed 001: doorways 1.8-2.4 m).
  # unit: m; a number in 0.1..5; default: 1.8
  door_height_min_m: 1.8
  # An opening whose top is out of the image is this high where less of it is seen (the middle of seed 001's 1.8-2.4 m); more where more is seen.
  # unit: m; a number in 0.1..5; default: 2.1
  door_height_nominal_m: 2.1
  # An open boundary (seed 000: a kitchen or dining area joined to a hall) is at least this wide.
  # unit: m; a number in 0.1..20; default: 1.4
  boundary_width_min_m: 1.4
  # An opening whose top is out of the image is taken when at least this much of it is seen.
  # unit: m; a number in 0.1..5; default: 1
  seen_height_min_m: 1
  # Least share of an opening's cells that see beyond the wall (the rest hidden by clutter or without depth).
  # a number in 0..1; default: 0.35
  open_share_min: 0.35
  # An opening stands on the floor line: its lowest seen empty cell is at most this high.
  # unit: m; a number in 0..2; default: 0.3
  floor_gap_max_m: 0.3
  # Doors and openings kept per frame (the largest); more are counted in `overflow`.
  # an integer in 0..32; default: 8
  max_doors: 8
  # Look for closed doors in the walls' ortho-images (seed 003's Hough transform).
  # true or false; default: true
  closed_doors: true
  # Pixel of a wall's ortho-image (seed 003: the wall rendered to a fixed scale).
  # unit: m; a number in 0.005..0.2; default: 0.02
  ortho_cell_m: 0.02
  # A closed door's outline is at least this wide (seed 003: 70-120 cm).
  # unit: m; a number in 0.1..5; default: 0.7
  closed_width_min_m: 0.7
  # A closed door's outline is at most this wide.
  # unit: m; a number in 0.1..5; default: 1.2
  closed_width_max_m: 1.2
  # A closed door's outline is at least this high (seed 003: 200-240 cm).
  # unit: m; a number in 0.1..5; default: 2
  closed_height_min_m: 2
  # A closed door's outline is at most this high.
  # unit: m; a number in 0.1..5; default: 2.4
  closed_height_max_m: 2.4
  # Least grey-level step across an ortho-image edge for it to vote (per pixel, Sobel scaled to one level).
  # unit: grey levels; a number in 0..180; default: 12
  edge_min: 12
  # Least share of each side of a door outline (jambs and head) covered by voting edges.
  # a number in 0..1; default: 0.55
  outline_support_min: 0.55
  # A weaker step (at least this, under edge_min) votes too where it runs on along its own direction into one of edge_min (Canny's hysteresis, its low threshold half the high): a door's jamb is a thin line whose contrast dips along it (edge_min: no weak votes).
  # unit: grey levels; a number in 0..180; default: 6
  edge_weak_min: 6
  # Least share of a closed door's cells with depth that lie on the wall's plane (not clutter in front).
  # a number in 0..1; default: 0.5
  on_wall_share_min: 0.5
  # Where no floor is found (a door seen from near, the floor out of view), look for closed doors by their jambs and head alone: heights are then taken from a floor just below the view, the door's head must be seen, and the door is door_height_nominal_m high below it.
  # true or false; default: true
  closed_without_floor: true
  # A closed door's frame (its architrave, around the leaf on the jambs and the head) is labelled door with the leaf (label 5 is leaf and frame); door casings are about 6-9 cm. The door's width stays its leaf's.
  # unit: m; a number in 0..0.5; default: 0.07
  frame_width_m: 0.07
  # An opening leads somewhere: the farthest of what is seen through it (the 90th percentile of its pixels' distance behind the wall's plane) lies farther than a wall is thick. Shallower is a niche, a gap between cabinets, or a wall placed in front of the true one.
  # unit: m; a number in 0..10; default: 0.3
  seen_through_min_m: 0.3
  # An opening's side moves out by up to this to its jamb's reveal (the face of the wall's thickness, seen through the opening at its far side): the reveal's first centimetres lie within the depth's tolerance of the wall, so the grid calls them wall and the opening narrower by about the tolerance times the view's obliquity (0: the grid's edge).
  # unit: m; a number in 0..2; default: 0.3
  reveal_reach_m: 0.3
  # Pixels the room stage saw beyond a wall (label 4) outside every opening found are labelled wall: a wall placed a little in front of its plane, or stereo noise, more often than an opening missed.
  # true or false; default: true
  stray_beyond_is_wall: true

fuse:
  # Fuse the frames into one room (each frame's JSON and descriptor carry the fused room); false = each frame's own.
  # true or false; default: true
  enabled: true
  # A frame's wall is the map's wall of its direction when their offsets differ by less than this (after the predicted motion).
  # unit: m; a number in 0.01..5; default: 0.35
  match_m: 0.35
  # Two walls of one direction in the map closer than this are one (no wall is kept twice).
  # unit: m; a number in 0..2; default: 0.12
  merge_m: 0.12
  # A frame registers only if its Manhattan frame is within this of the predicted heading (mod 90 degrees), and within three sigmas of the prediction and the frame together.
  # unit: deg; a number in 1..44; default: 25
  turn_max_deg: 25
  # A frame's Manhattan heading is this uncertain (1 sigma): the heading kept is the prediction and the frame's, each weighted by its certainty (a scalar Kalman filter).
  # unit: deg; a number in 0.01..45; default: 3
  heading_sigma_deg: 3
  # The odometry's turn between two frames is this uncertain (1 sigma).
  # unit: deg; a number in 0.001..45; default: 0.5
  odometry_turn_sigma_deg: 0.5
  # Without odometry (predicted to turn on as in the last steps), the robot may have turned this much otherwise between two frames (1 sigma).
  # unit: deg; a number in 0.001..90; default: 8
  turn_sigma_deg: 8
  # A frame's wall offset is this uncertain (1 sigma), plus wall_sigma_rel of its distance: the camera's position is the prediction corrected by the walls matched, each weighted by its certainty (a Kalman filter per axis).
  # unit: m; a number in 0.001..5; default: 0.05
  wall_sigma_m: 0.05
  # See wall_sigma_m (stereo depth error grows with distance).
  # a number in 0..1; default: 0.02
  wall_sigma_rel: 0.02
  # The odometry's motion between two frames is this uncertain (1 sigma), plus odometry_step_sigma_rel of its length.
  # unit: m; a number in 0.0001..5; default: 0.01
  odometry_step_sigma_m: 0.01
  # See odometry_step_sigma_m.
  # a number in 0..1; default: 0.05
  odometry_step_sigma_rel: 0.05
  # Without odometry, the camera may have moved this much between two frames (1 sigma).
  # unit: m; a number in 0.0001..5; default: 0.05
  motion_sigma_m: 0.05
  # A wall hypothesis is the room's after this many frames saw it (before that, only where nothing else is).
  # an integer in 1..1000; default: 3
  wall_frames_min: 3
  # The farthest wall of a direction is the room's if it was seen in at least this share of the frames of the most-seen one (seed 000's convexity over the sequence; a patch seen once through an opening is not).
  # a number in 0..1; default: 0.5
  wall_support_ratio: 0.5
  # This many frames in a row whose walls agree with each other but not with the map's heading (and at least half as many as the map holds) restart the room's map from them: its first frame's heading was wrong.
  # an integer in 1..100000; default: 5
  restart_after_frames: 5
  # A frame's door is the map's door on the same wall when their centres along it differ by less than this.
  # unit: m; a number in 0.01..5; default: 0.5
  door_match_m: 0.5
  # The camera this far beyond an open doorway's or open boundary's plane, within its width, is in a new room.
  # unit: m; a number in 0..5; default: 0.3
  new_room_past_door_m: 0.3
  # A wall hypothesis the camera stands this far behind (not through a doorway) was not the room's: dropped.
  # unit: m; a number in 0..5; default: 0.3
  outside_wall_m: 0.3
  # Predict the motion between frames from the source's odometry where it has one.
  # true or false; default: true
  use_odometry: true

function:
  # Corridor rule (seed 000: parallel walls a short distance apart): both walls of an axis seen at most this far apart.
  # unit: m; a number in 0..10; default: 2
  corridor_width_max_m: 2
  # Corridor rule: and at least this far apart (a passage a robot drives through; narrower walls are clutter taken for walls).
  # unit: m; a number in 0..10; default: 0.8
  corridor_width_min_m: 0.8
  # Corridor rule: the other axis reaches at least this many times the corridor's width (seen, or a lower bound).
  # a number in 1..20; default: 2
  corridor_length_ratio_min: 2
  # Hall rule (seed 000: large areas): a floor area (or its lower bound) of at least this is a hall or living area.
  # unit: m2; a number in 0..1000; default: 20
  hall_area_min_m2: 20
  # Hall rule (seed 000: large areas with more than one door): with two or more doorways, this area is enough.
  # unit: m2; a number in 0..1000; default: 12
  hall_doors_area_min_m2: 12
  # Boundary rule (seed 000: kitchen or dining by the size of the open boundary to the hall): an open boundary at least this wide is a dining area's, a narrower one a kitchen's.
  # unit: m; a number in 0..20; default: 1.8
  dining_boundary_min_m: 1.8
  # Single-door rule (seed 000: bedroom or bath by area and depth): a room of at most this area is a bathroom.
  # unit: m2; a number in 0..1000; default: 7
  bathroom_area_max_m2: 7
  # Single-door rule: a room whose shorter axis is at most this is a bathroom; also the space seen through a doorway that ends within this is a bathroom, a deeper one a bedroom.
  # unit: m; a number in 0..100; default: 2.6
  bathroom_depth_max_m: 2.6
  # The space seen through a doorway is guessed only where the view reaches at least this far behind the wall (less: the view is cut by the leaf or the reveal, too thin to say).
  # unit: m; a number in 0..100; default: 1
  beyond_depth_min_m: 1
  # Where no wall is seen in a direction, the room reaches at least this quantile of its measured points' distances that way (a lower bound; the top is left to stray depth).
  # a number in 0.5..1; default: 0.98
  reach_quantile: 0.98
  # Evidence too thin: a type whose rule's confidence is under this is reported as unknown.
  # a number in 0..1; default: 0.3
  type_conf_min: 0.3
  # The corridor rule is asked (off: to measure what it contributes).
  # true or false; default: true
  rule_corridor: true
  # The hall rules are asked.
  # true or false; default: true
  rule_hall: true
  # The open-boundary rule (kitchen or dining) is asked.
  # true or false; default: true
  rule_boundary: true
  # The single-doorway rule (bedroom or bathroom) is asked.
  # true or false; default: true
  rule_single_door: true
  # A room closed on both axes and no larger than a bathroom is one, without a door seen.
  # true or false; default: true
  rule_small_room: true

link:
  # Where the descriptor link goes: a tty (serial port), a pty, a FIFO or a regular file; empty = no link (--link PATH overrides).
  # a string; default: ""
  path: ""
  # Serial ports: the line rate (8N1, raw); one of the standard rates.
  # unit: baud; an integer in 9600..3000000; default: 115200
  baud: 115200
  # Frames waiting for a slow reader; a frame that does not fit is dropped and counted (writes never block).
  # unit: bytes; an integer in 2048..1048576; default: 8192
  queue_bytes: 8192
  # A Status message after every this many frames (0 = only at the end of a run).
  # unit: frames; an integer in 0..100000; default: 10
  status_every_frames: 10
  # After EIO, EPIPE or a hang-up (or a FIFO without a reader) the link is reopened after this, doubling up to 5 s.
  # unit: ms; an integer in 1..60000; default: 200
  reopen_backoff_ms: 200

memory:
  # The most memory the pipeline's stages may take their buffers from at start-up (too little fails start-up, naming the stage); what they do not take is given back, so the arena is what they claim.
  # unit: MiB; an integer in 1..4096; default: 128
  arena_mb: 128
  # A check for tests, off (-1) on a board: before every stage, and after the last, the stages' shared scratch memory is filled with this byte, so a stage that reads scratch it did not write in the same run (or a later reader of it) changes the output. Costs a fill of the scratch per stage.
  # an integer in -1..255; default: -1
  scratch_fill: -1

realtime:
  # At start-up, touch every arena page the stages took and run one blank pair through the stages, so that the first frame costs what a later one does.
  # true or false; default: true
  warm_start: true
  # mlockall: the pages the loop has touched stay in memory (a one-line warning where not permitted).
  # true or false; default: true
  lock_memory: true
  # SCHED_FIFO at this priority (1..99; needs CAP_SYS_NICE, else a warning); 0 = the normal scheduler.
  # an integer in 0..99; default: 0
  priority: 0
  # Pin the loop to this CPU; -1 = any.
  # an integer in -1..1023; default: -1
  cpu: -1

telemetry:
  # Frames at the start excluded from the steady-state heap-allocation figure.
  # unit: frames; an integer in 0..1000; default: 3
  warmup_frames: 3
