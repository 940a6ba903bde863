# Perception: camera frames (ROS-style images and camera info) to a scene estimate. Cubes from
# ArUco markers (OpenCV), objects without markers from depth (PCL), camera extrinsics from a
# board on the table. OpenCV, PCL and yaml-cpp stay behind the .cpp files; PCL only in
# src/clusters.cpp (slow to compile).
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs calib3d aruco)
# Debian's libpcl-dev ships every PCL module; only these are linked.
pkg_check_modules(PCL REQUIRED IMPORTED_TARGET pcl_common pcl_filters pcl_sample_consensus
                  pcl_search pcl_kdtree pcl_octree pcl_segmentation)

# The default marker map and calibration board (config/*.yaml) compiled into the binary.
foreach(name marker_map calibration_board)
  set(file ${CMAKE_CURRENT_SOURCE_DIR}/config/${name}.yaml)
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${file})
  string(TOUPPER ${name} upper)
  file(READ ${file} ${upper}_YAML)
endforeach()
configure_file(src/embedded_config.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/embedded_config.cpp @ONLY)

add_library(narrate_perception STATIC
  src/point_cloud.cpp
  src/camera_frame.cpp
  src/image_io.cpp
  src/markers.cpp
  src/marker_map.cpp
  src/calibration.cpp
  src/cell_json.cpp
  src/cube_fusion.cpp
  src/clusters.cpp
  src/object_fit.cpp
  src/scene_estimator.cpp
  src/scene_tracker.cpp
  src/visibility.cpp
  src/overlay.cpp
  ${CMAKE_CURRENT_BINARY_DIR}/embedded_config.cpp)
target_include_directories(narrate_perception PUBLIC include PRIVATE src)
target_link_libraries(narrate_perception
  PUBLIC narrate_core Eigen3::Eigen
  PRIVATE ${OpenCV_LIBS} PkgConfig::PCL yaml-cpp nlohmann_json::nlohmann_json narrate_warnings)

# The simulator as perception's cell (renders, sensor noise, the board on its table): for the
# CLI, the benchmark and the tests; the perception library itself knows nothing of the simulator.
add_library(narrate_perception_sim STATIC sim/src/sim_cell.cpp)
target_include_directories(narrate_perception_sim PUBLIC sim/include)
target_link_libraries(narrate_perception_sim PUBLIC narrate_perception narrate_sim
                                             PRIVATE narrate_warnings)
