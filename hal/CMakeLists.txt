# hal/: everything that touches devices and files: stereo sources, calibration files, image files, clock.
add_library(roomsense_hal STATIC
  byte_link.cpp
  calibration.cpp
  image_writer.cpp
  png_reader.cpp
  replay_source.cpp
  sim/capture_writer.cpp
  sim/raycast.cpp
  sim/renderer.cpp
  sim/room_generator.cpp
  sim/shading.cpp
  sim/sim_camera.cpp
  sim/sim_source.cpp
)
target_include_directories(roomsense_hal PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(roomsense_hal
  PUBLIC opencv_core
  PRIVATE opencv_imgcodecs yaml-cpp PNG::PNG nlohmann_json::nlohmann_json roomsense_warnings)
