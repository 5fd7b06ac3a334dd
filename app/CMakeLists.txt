# app/: the firmware: config, frame loop, telemetry, CLI. Everything but main() is a library so the
# tests run the same loop the board runs.
add_custom_target(roomsense_git_revision
  BYPRODUCTS ${CMAKE_CURRENT_BINARY_DIR}/git_revision.cpp
  COMMAND ${CMAKE_COMMAND} -DSRC=${PROJECT_SOURCE_DIR} -DOUT=${CMAKE_CURRENT_BINARY_DIR}/git_revision.cpp
          -P ${CMAKE_CURRENT_SOURCE_DIR}/git_revision.cmake
  COMMENT "git revision for --version")

add_library(roomsense_app STATIC
  bench.cpp
  reflectance_image.cpp
  config.cpp
  frame_loop.cpp
  pipeline.cpp
  session.cpp
  signals.cpp
  stage_configs.cpp
  telemetry.cpp
  version.cpp
  ${CMAKE_CURRENT_BINARY_DIR}/git_revision.cpp
)
add_dependencies(roomsense_app roomsense_git_revision)
target_compile_definitions(roomsense_app PRIVATE ROOMSENSE_VERSION="${PROJECT_VERSION}")
target_link_libraries(roomsense_app
  PUBLIC roomsense_algo roomsense_hal yaml-cpp benchmark::benchmark
  PRIVATE opencv_ximgproc roomsense_warnings)
# Only the headers of libcamera (its version); see version.cpp for why the library is not linked.
target_include_directories(roomsense_app SYSTEM PRIVATE ${LIBCAMERA_INCLUDE_DIRS})

# The heap counter replaces malloc, so it is linked into executables, not into the library.
if(ROOMSENSE_COUNT_HEAP)
  add_library(roomsense_heap_counter OBJECT heap_counter.cpp)
else()
  add_library(roomsense_heap_counter OBJECT heap_counter_off.cpp)
endif()
target_include_directories(roomsense_heap_counter PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(roomsense_heap_counter PRIVATE roomsense_warnings)

add_executable(roomsense main.cpp)
target_link_libraries(roomsense PRIVATE roomsense_app roomsense_heap_counter CLI11::CLI11 opencv_core roomsense_warnings)
# The executable lands in the top of the build tree: build/roomsense.
set_target_properties(roomsense PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
