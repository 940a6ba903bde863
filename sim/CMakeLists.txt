# Simulator: Bullet world (double precision), URDF loading (urdfdom), task scenes and judges,
# a software renderer (RGB-D) and an mp4 writer. Bullet and OpenCV stay behind the .cpp files.
# What is where: sim/README.md ("Where things are").
pkg_check_modules(BULLET REQUIRED IMPORTED_TARGET bullet-float64)
pkg_check_modules(URDFDOM REQUIRED IMPORTED_TARGET urdfdom)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs aruco)

# The robot models and the renderer, without physics: URDF -> RobotDescription, its visuals at a
# posture, and the rasterizer. A perception process renders its robot self-filter with these;
# no Bullet here (BuildGraph.* checks the perception participant).
add_library(narrate_sim_render STATIC
  src/geometry.cpp
  src/mesh_io.cpp
  src/robot_description.cpp
  src/robot_visuals.cpp
  src/render.cpp
)
target_include_directories(narrate_sim_render PUBLIC include PRIVATE src)
target_link_libraries(narrate_sim_render
  PUBLIC narrate_core Eigen3::Eigen
  PRIVATE narrate_urdf PkgConfig::URDFDOM ${OpenCV_LIBS} narrate_warnings)
target_compile_definitions(narrate_sim_render PRIVATE
  NARRATE_SIM_ROBOTS_DIR="${CMAKE_CURRENT_SOURCE_DIR}/robots")

add_library(narrate_sim STATIC
  src/world.cpp
  src/multibody_builder.cpp
  src/objects.cpp
  src/arm_control.cpp
  src/world_views.cpp
  src/posed_visuals.cpp
  src/bounds.cpp
  src/scenes.cpp
  src/thresholds.cpp
  src/task_query.cpp
  src/contact_monitor.cpp
  src/checkers.cpp
  src/judges/support.cpp
  src/judges/judge.cpp
  src/judges/cube_judge.cpp
  src/judges/stack_judge.cpp
  src/judges/pyramid_judge.cpp
  src/judges/l_judge.cpp
  src/judges/clean_judge.cpp
  src/judges/move_wet_judge.cpp
  src/judges/cook_steak_judge.cpp
  src/camera_noise.cpp
  src/video.cpp
)
target_include_directories(narrate_sim PUBLIC include PRIVATE src)
target_link_libraries(narrate_sim
  PUBLIC narrate_sim_render narrate_core Eigen3::Eigen
  PRIVATE narrate_urdf PkgConfig::BULLET PkgConfig::URDFDOM ${OpenCV_LIBS}
          spdlog::spdlog narrate_warnings)
target_compile_definitions(narrate_sim PRIVATE
  NARRATE_SIM_ROBOTS_DIR="${CMAKE_CURRENT_SOURCE_DIR}/robots")
