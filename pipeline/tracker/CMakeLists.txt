# Trajectory Tracker (paper eq. 10): robot model from the URDF (checked by narrate_urdf, then
# urdfdom -> KDL) and the Cartesian impedance controller. Knows nothing about the simulator:
# joint state in, joint torques out.
add_library(narrate_tracker STATIC src/robot_model.cpp src/reference.cpp src/arm_plant.cpp
                                   src/trajectory_tracker.cpp src/gripper.cpp)
target_include_directories(narrate_tracker PUBLIC include PRIVATE src)
target_link_libraries(narrate_tracker PUBLIC narrate_core narrate_urdf Eigen3::Eigen
                      PRIVATE PkgConfig::URDFDOM PkgConfig::OROCOS_KDL narrate_warnings)
