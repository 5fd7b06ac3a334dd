# algo/: pure computation. No I/O, no allocation after construction, deterministic.
add_library(roomsense_algo STATIC
  arena.cpp
  rectifier.cpp
  remap.cpp
)
target_include_directories(roomsense_algo PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(roomsense_algo
  PUBLIC opencv_core opencv_imgproc opencv_calib3d Eigen3::Eigen
  PRIVATE roomsense_warnings)
