# algo/: pure computation, by the seed's tiers. No I/O, no allocation after construction, deterministic.
# Every .cpp of a tier's folder is built: a new stage's files need no edit here.
file(GLOB ROOMSENSE_ALGO_SOURCES CONFIGURE_DEPENDS
  ${CMAKE_CURRENT_SOURCE_DIR}/core/*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/depth/*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/image/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/dense/*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/geometry/*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/room/*.cpp)
add_library(roomsense_algo STATIC ${ROOMSENSE_ALGO_SOURCES})
target_include_directories(roomsense_algo PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(roomsense_algo
  PUBLIC opencv_core opencv_imgproc opencv_calib3d Eigen3::Eigen
  PRIVATE roomsense_warnings)
# The depth edges' row loops select between floating-point results without branches; GCC only turns
# such selects into vector code when floating-point operations may be assumed not to trap (no code
# here reads the FP exception flags; the results are the same IEEE values).
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" OR CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/geometry/depth_edges.cpp PROPERTIES COMPILE_OPTIONS -fno-trapping-math)
endif()
