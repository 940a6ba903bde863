# Fast DDS for the participants: one DomainParticipant per process, typed writers and readers
# with per-topic QoS, liveliness-aware waits, ROS 2's names on the wire. Only participant sources
# include bus.hpp.
add_library(narrate_dds STATIC src/bus.cpp src/ros_names.cpp)
target_include_directories(narrate_dds PUBLIC include)
target_link_libraries(narrate_dds PUBLIC narrate_msgs fastrtps fastcdr PRIVATE narrate_core narrate_warnings)
