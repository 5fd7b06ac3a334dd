# hal/: everything that touches devices and files. Interfaces at the top (stereo_source, clock); camera
# backends under source/ (replay/, sim/), calibration readers and checks under calibration/, files and
# the byte link under io/. Every .cpp of these folders is built.
file(GLOB_RECURSE ROOMSENSE_HAL_SOURCES CONFIGURE_DEPENDS
  ${CMAKE_CURRENT_SOURCE_DIR}/source/*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/calibration/*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/io/*.cpp)
add_library(roomsense_hal STATIC ${ROOMSENSE_HAL_SOURCES})
target_include_directories(roomsense_hal PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(roomsense_hal
  PUBLIC opencv_core
  PRIVATE opencv_imgcodecs yaml-cpp PNG::PNG nlohmann_json::nlohmann_json roomsense_warnings)
