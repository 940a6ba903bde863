# Trajectory Generator: the NMPC of DESIGN §6 over the paper's point-mass model, solved by Ipopt.
add_library(narrate_mpc STATIC src/stage_program.cpp src/horizon_nlp.cpp
                               src/trajectory_generator.cpp)
target_include_directories(narrate_mpc PUBLIC include PRIVATE src)
target_link_libraries(narrate_mpc PUBLIC narrate_dialect PRIVATE narrate_kkt PkgConfig::IPOPT spdlog::spdlog
                                                         narrate_warnings)
