# Simulator: Bullet world (double precision), URDF loading (urdfdom), task scenes and judges,
# a software renderer (RGB-D) and an mp4 writer. Bullet and OpenCV stay behind the .cpp files.
pkg_check_modules(BULLET REQUIRED IMPORTED_TARGET bullet-float64)
pkg_check_modules(URDFDOM REQUIRED IMPORTED_TARGET urdfdom)
find_package(tinyxml2 REQUIRED)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs aruco)

add_library(narrate_sim STATIC
  src/geometry.cpp
  src/mesh_io.cpp
  src/robot_description.cpp
  src/world.cpp
  src/scenes.cpp
  src/checkers.cpp
  src/render.cpp
  src/camera_noise.cpp
  src/video.cpp
)
target_include_directories(narrate_sim PUBLIC include PRIVATE src)
target_link_libraries(narrate_sim
  PUBLIC narrate_core Eigen3::Eigen
  PRIVATE PkgConfig::BULLET PkgConfig::URDFDOM tinyxml2::tinyxml2 ${OpenCV_LIBS}
          spdlog::spdlog narrate_warnings)
target_compile_definitions(narrate_sim PRIVATE
  NARRATE_SIM_ROBOTS_DIR="${CMAKE_CURRENT_SOURCE_DIR}/robots")
