# algo/: pure computation. No I/O, no allocation after construction, deterministic.
add_library(roomsense_algo STATIC
  arena.cpp
  block_matcher.cpp
  diffusion.cpp
  edge_regions.cpp
  region_labels.cpp
  reflectance.cpp
  segmenter.cpp
  texture.cpp
  disparity_filters.cpp
  hysteresis_filter.cpp
  rectifier.cpp
  remap.cpp
  stereo_matcher.cpp
)
target_include_directories(roomsense_algo PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(roomsense_algo
  PUBLIC opencv_core opencv_imgproc opencv_calib3d Eigen3::Eigen
  PRIVATE roomsense_warnings)
