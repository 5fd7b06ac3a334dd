# roomsense configuration: every key with its unit, range and default.
# Written by 'roomsense --print-config'; config/default.yaml is this output with the defaults.

# Frame budget: a frame whose total time exceeds it is reported as a deadline miss.
# unit: ms; a number in 1..10000; default: 100
budget_ms: 100

# Where 'roomsense run' takes stereo pairs from: sim = the simulated camera (sim.*), replay = a recorded capture (replay.path).
# one of sim,replay; default: sim
source: sim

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

replay:
  # Capture directory replayed by 'run' with source replay ('roomsense replay CAPTURE' overrides it).
  # a string; default: ""
  path: ""
  # Frame directories carry no timestamps: frame k is stamped k times this period.
  # unit: ms; a number in 0.001..100000; default: 50
  frame_period_ms: 50
  # ASL captures: a right image further than this in time from the left one makes no pair.
  # unit: ms; a number in 0..1000; default: 2
  max_skew_ms: 2
  # Deliver frames at the pace of their timestamps, as the camera did; false = as fast as the loop runs.
  # true or false; default: false
  realtime: false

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

stereo:
  # Disparity search range of the stereo matcher, a multiple of 16 (the matcher stage is not in this build yet).
  # unit: px; an integer in 16..256, a multiple of 16; default: 64
  num_disparities: 64

memory:
  # Memory the pipeline's stages take their buffers from at start-up; too little fails start-up.
  # unit: MiB; an integer in 1..4096; default: 64
  arena_mb: 64

telemetry:
  # Frames at the start excluded from the steady-state heap-allocation figure.
  # unit: frames; an integer in 0..1000; default: 3
  warmup_frames: 3
