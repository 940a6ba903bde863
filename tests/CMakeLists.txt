# GoogleTest suites (ctest runs each test case on its own) and benchmarks.
function(narrate_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE GTest::gtest_main GTest::gmock narrate_warnings)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})  # shared test helpers
  gtest_discover_tests(${name} DISCOVERY_MODE PRE_TEST DISCOVERY_TIMEOUT 30)
endfunction()

narrate_test(test_symbolic symbolic/test_graph.cpp symbolic/test_tape.cpp)
target_link_libraries(test_symbolic PRIVATE narrate_symbolic)

narrate_test(test_dialect dialect/test_parser.cpp dialect/test_errors.cpp
             dialect/test_derivatives.cpp dialect/test_od_answer.cpp dialect/test_scene.cpp
             dialect/test_keep_out.cpp)
target_link_libraries(test_dialect PRIVATE narrate_dialect)
target_compile_definitions(test_dialect PRIVATE NARRATE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# Benchmarks print figures (never timed unit tests): make bench
# It also compares the KKT solver's AMD order with its former own one, on captured KKT matrices
# (the solver's internal steps, pipeline/kkt/src).
add_executable(narrate_bench_mpc bench/bench_mpc.cpp)
target_include_directories(narrate_bench_mpc PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}
                                                     ${PROJECT_SOURCE_DIR}/pipeline/kkt/src)
target_link_libraries(narrate_bench_mpc PRIVATE narrate_mpc narrate_kkt PkgConfig::IPOPT
                                                benchmark::benchmark narrate_warnings)

# The one URDF validator (pipeline/urdf).
narrate_test(test_urdf urdf/test_validator.cpp urdf/test_compose.cpp)
target_link_libraries(test_urdf PRIVATE narrate_urdf)
target_compile_definitions(test_urdf PRIVATE NARRATE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

narrate_test(test_kkt kkt/test_ma27.cpp)
target_link_libraries(test_kkt PRIVATE narrate_kkt Eigen3::Eigen spdlog::spdlog)

narrate_test(test_idl idl/test_cdr_roundtrip.cpp idl/test_msg_files.cpp)
target_link_libraries(test_idl PRIVATE narrate_msgs narrate_msg_definitions)
target_compile_definitions(test_idl PRIVATE NARRATE_IDL_DIR="${PROJECT_SOURCE_DIR}/idl")
# The scene conversion of the participants (components/nodes/src/convert.cpp) over the wire.
narrate_test(test_scene_convert idl/test_scene_convert.cpp)
target_link_libraries(test_scene_convert PRIVATE narrate_nodes narrate_msgs)
target_include_directories(test_scene_convert PRIVATE ${PROJECT_SOURCE_DIR}/components/nodes/src)
# The cell description (/robot/cell, /robot_description): the simulated cell's, the arms built
# from it, its IDL sample and the descriptions refused.
narrate_test(test_cell_description nodes/test_cell_description.cpp)
target_link_libraries(test_cell_description PRIVATE narrate_nodes narrate_msgs)
target_include_directories(test_cell_description PRIVATE ${PROJECT_SOURCE_DIR}/components/nodes/src)
# Camera frames <-> sensor_msgs (components/nodes/src/sensor_convert.cpp) and what is refused.
narrate_test(test_sensor_convert idl/test_sensor_convert.cpp)
target_link_libraries(test_sensor_convert PRIVATE narrate_nodes narrate_msgs)
target_include_directories(test_sensor_convert PRIVATE ${PROJECT_SOURCE_DIR}/components/nodes/src)

narrate_test(test_mpc mpc/test_trajectory_generator.cpp mpc/test_horizon_nlp.cpp)
# The fallback test hands Ipopt the KKT solver's entry points with corrupted work arrays; the
# NLP's derivatives are tested directly (it is private to the library).
target_link_libraries(test_mpc PRIVATE narrate_mpc narrate_kkt PkgConfig::IPOPT spdlog::spdlog)
target_include_directories(test_mpc PRIVATE ${PROJECT_SOURCE_DIR}/pipeline/mpc/src)

narrate_test(test_cli cli/test_cli.cpp)
target_link_libraries(test_cli PRIVATE nlohmann_json::nlohmann_json)
target_compile_definitions(test_cli PRIVATE NARRATE_BIN="$<TARGET_FILE:narrate>"
                                            FIXTURES="${CMAKE_CURRENT_SOURCE_DIR}/fixtures")
add_dependencies(test_cli narrate)
# narrate bench --shard I/N and narrate bench merge: the merge of 3 shards = the unsharded run.
narrate_test(test_bench cli/test_bench.cpp)
target_link_libraries(test_bench PRIVATE nlohmann_json::nlohmann_json)
target_compile_definitions(test_bench PRIVATE NARRATE_BIN="$<TARGET_FILE:narrate>")
add_dependencies(test_bench narrate)

# Perception on the simulated cell's noisy frames: the sensor model, markers, fusion, depth
# clusters, calibration, the CLI.
narrate_test(test_perception perception/test_point_cloud.cpp perception/test_sensor_noise.cpp
             perception/test_frames.cpp perception/test_markers.cpp perception/test_fusion.cpp
             perception/test_clusters.cpp perception/test_calibration.cpp
             perception/test_scene_tracker.cpp perception/test_posed_visuals.cpp
             perception/test_visibility.cpp perception/test_cell_json.cpp)
target_link_libraries(test_perception PRIVATE narrate_perception_sim)
narrate_test(test_perception_cli perception/test_perception_cli.cpp)
target_link_libraries(test_perception_cli PRIVATE narrate_perception_sim nlohmann_json::nlohmann_json)
target_compile_definitions(test_perception_cli PRIVATE NARRATE_BIN="$<TARGET_FILE:narrate>")
add_dependencies(test_perception_cli narrate)

# Perception figures: narrate_bench_perception prints errors against the truth and frame times.
add_executable(narrate_bench_perception bench/bench_perception.cpp)
target_link_libraries(narrate_bench_perception PRIVATE narrate_perception_sim narrate_warnings)

# Simulator: robots and URDF loading, scenes and judges, grasps, rendering, video. The render
# test runs OpenCV's ArUco detector on the images.
find_package(OpenCV 4 REQUIRED COMPONENTS core imgcodecs aruco)
narrate_test(test_sim sim/test_robot.cpp sim/test_grasp.cpp sim/test_scenes.cpp sim/test_world.cpp
             sim/test_checkers.cpp sim/test_task_query.cpp sim/test_contact_monitor.cpp
             sim/test_stack_judge.cpp sim/test_pyramid_judge.cpp sim/test_l_judge.cpp
             sim/test_clean_judge.cpp sim/test_move_wet_judge.cpp sim/test_cook_steak_judge.cpp
             sim/test_render.cpp sim/test_video.cpp sim/test_scene_geometry.cpp)
target_link_libraries(test_sim PRIVATE narrate_sim ${OpenCV_LIBS})
narrate_test(test_sim_cli sim/test_sim_cli.cpp)
target_link_libraries(test_sim_cli PRIVATE nlohmann_json::nlohmann_json)
target_compile_definitions(test_sim_cli PRIVATE NARRATE_BIN="$<TARGET_FILE:narrate>"
                                                SIM_FIXTURES="${CMAKE_CURRENT_SOURCE_DIR}/sim/fixtures")
add_dependencies(test_sim_cli narrate)

# Simulator figures: narrate_bench_sim prints the real-time factors and the render time.
add_executable(narrate_bench_sim bench/bench_sim.cpp)
target_link_libraries(narrate_bench_sim PRIVATE narrate_sim narrate_warnings)

# The tracker: model (its URDF errors against the simulator's), controller, and the 1 kHz path's
# allocations (test_realtime.cpp replaces malloc and operator new in this binary with counting
# versions).
narrate_test(test_tracker tracker/test_tracker.cpp tracker/test_realtime.cpp tracker/test_arm_plant.cpp)
target_link_libraries(test_tracker PRIVATE narrate_tracker narrate_episode narrate_sim)
target_compile_definitions(test_tracker PRIVATE NARRATE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

add_executable(narrate_bench_tracker bench/bench_tracker.cpp)
target_include_directories(narrate_bench_tracker PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(narrate_bench_tracker PRIVATE narrate_tracker narrate_runner narrate_warnings)
target_compile_definitions(narrate_bench_tracker PRIVATE NARRATE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

pkg_check_modules(CPP_HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
narrate_test(test_language language/test_backends.cpp language/test_plan.cpp
             language/test_designers.cpp language/test_prompts.cpp language/test_offline.cpp
             language/test_instruction.cpp language/test_scene_description.cpp
             language/test_chat_images.cpp)
target_link_libraries(test_language PRIVATE narrate_language narrate_prompts PkgConfig::CPP_HTTPLIB
                                            nlohmann_json::nlohmann_json)
# The offline planner's rules are tested directly too (they are private to the library).
target_include_directories(test_language PRIVATE ${PROJECT_SOURCE_DIR}/pipeline/language/src)

# The closed loop: the tracker on the simulated arms; MPC -> tracker -> simulator on the shipped
# plans (prompts/plans).
narrate_test(test_executive episode/test_executive.cpp)
target_link_libraries(test_executive PRIVATE narrate_episode)

narrate_test(test_closed_loop episode/test_closed_loop.cpp episode/test_verdict.cpp
             episode/test_mock_cell.cpp episode/test_perception_block.cpp)
target_link_libraries(test_closed_loop PRIVATE narrate_runner narrate_sim narrate_tracker)
target_compile_definitions(test_closed_loop PRIVATE NARRATE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# Closed-loop figures of the shipped plans: narrate_bench_closed_loop [--tasks ...] [--seeds 1-20]
add_executable(narrate_bench_closed_loop bench/bench_closed_loop.cpp)
target_link_libraries(narrate_bench_closed_loop PRIVATE narrate_runner narrate_warnings)
target_compile_definitions(narrate_bench_closed_loop PRIVATE NARRATE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# Language-driven episodes: offline, through the HTTP client and a loopback server, replayed.
narrate_test(test_language_loop episode/test_language_loop.cpp)
target_link_libraries(test_language_loop PRIVATE narrate_runner narrate_language PkgConfig::CPP_HTTPLIB
                                                 nlohmann_json::nlohmann_json)
narrate_test(test_run_cli episode/test_run_cli.cpp)
target_link_libraries(test_run_cli PRIVATE nlohmann_json::nlohmann_json PkgConfig::CPP_HTTPLIB)
target_compile_definitions(test_run_cli PRIVATE NARRATE_BIN="$<TARGET_FILE:narrate>"
                                                NARRATE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(test_run_cli narrate)

# Launcher (components/launch): launch files, the process Supervisor (with /bin/sh children),
# docker/compose.yaml against the shipped launch file, and `narrate launch` itself.
narrate_test(test_launch launch/test_launch_file.cpp launch/test_supervisor.cpp
             launch/test_outcome.cpp launch/test_compose.cpp)
target_link_libraries(test_launch PRIVATE narrate_launch yaml-cpp nlohmann_json::nlohmann_json)
target_compile_definitions(test_launch PRIVATE NARRATE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
narrate_test(test_launch_cli launch/test_launch_cli.cpp)
target_compile_definitions(test_launch_cli PRIVATE NARRATE_BIN="$<TARGET_FILE:narrate>"
                                                   NARRATE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(test_launch_cli narrate)

# The DDS layer: ask-again on best-effort streams, Subscription handlers, writers leaving.
narrate_test(test_bus dds/test_bus.cpp)
target_link_libraries(test_bus PRIVATE narrate_dds)
target_compile_definitions(test_bus PRIVATE NARRATE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# DDS participants: multi-process = in-process to 1e-9, partitions keep runs apart, a vanished
# participant is noticed and named.
narrate_test(test_participants nodes/test_participants.cpp)
target_link_libraries(test_participants PRIVATE narrate_dds nlohmann_json::nlohmann_json
                                                PkgConfig::CPP_HTTPLIB)
target_compile_definitions(test_participants PRIVATE NARRATE_BIN="$<TARGET_FILE:narrate>"
                                                     NARRATE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(test_participants narrate)

# The camera participant's recorded and V4L2 sources (the sim source runs in the launches above).
narrate_test(test_camera_participant nodes/test_camera_participant.cpp)
target_link_libraries(test_camera_participant PRIVATE narrate_dds narrate_msgs narrate_sim
                                                      narrate_perception)
target_compile_definitions(test_camera_participant PRIVATE NARRATE_BIN="$<TARGET_FILE:narrate>")
add_dependencies(test_camera_participant narrate)

# The simulator participant's lockstep loop, its transitions driven without DDS.
narrate_test(test_sim_lockstep nodes/test_sim_lockstep.cpp nodes/test_sim_free_running.cpp
             nodes/test_waits.cpp)
target_link_libraries(test_sim_lockstep PRIVATE narrate_nodes narrate_msgs)
target_include_directories(test_sim_lockstep PRIVATE ${PROJECT_SOURCE_DIR}/components/nodes/src)

# The one SIGINT/SIGTERM handler, with signals raised in the test process.
narrate_test(test_stop_signal nodes/test_stop_signal.cpp)
target_link_libraries(test_stop_signal PRIVATE narrate_stop_signal)

# narrate topic list|echo, narrate bag, narrate viz: discovery, JSON echo, record and play of run
# topics, the live view.
narrate_test(test_topics introspect/test_topics.cpp introspect/test_bag.cpp introspect/test_viz.cpp)
target_link_libraries(test_topics PRIVATE narrate_introspect narrate_dds narrate_nodes
                                          nlohmann_json::nlohmann_json SQLite::SQLite3 yaml-cpp)
find_program(NODE_EXECUTABLE node REQUIRED)  # the official readers of our bags (tests/npm)
target_compile_definitions(test_topics PRIVATE NARRATE_BIN="$<TARGET_FILE:narrate>"
                                               NARRATE_NODE="${NODE_EXECUTABLE}"
                                               NARRATE_NPM_DIR="${PROJECT_SOURCE_DIR}/tests/npm"
                                               NARRATE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(test_topics narrate)
# Participant figures: state -> command round trip, multi-process vs in-process real-time factor.
add_executable(narrate_bench_dds bench/bench_dds.cpp)
target_link_libraries(narrate_bench_dds PRIVATE narrate_dds nlohmann_json::nlohmann_json narrate_warnings)
target_compile_definitions(narrate_bench_dds PRIVATE NARRATE_BIN="$<TARGET_FILE:narrate>"
                                                     NARRATE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(narrate_bench_dds narrate)

# The build graph: the MPC and tracker participants link no simulator (Bullet, the scenes and
# their URDF loader), no perception (PCL, OpenCV) and no camera code; the full binary does, so the
# check sees them when they are there.
add_executable(narrate_control_nodes_only build/control_nodes_main.cpp)
target_link_libraries(narrate_control_nodes_only PRIVATE narrate_control_nodes narrate_warnings)
set(narrate_sim_libs "Bullet|libpcl|opencv|urdfdom_world|assimp")
add_test(NAME BuildGraph.TheMpcAndTrackerParticipantsLinkNoSimulatorNorPerception
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/build/check_links.sh none "${narrate_sim_libs}"
                 $<TARGET_FILE:narrate_control_nodes_only>)
add_test(NAME BuildGraph.TheCheckSeesTheSimulatorInTheFullBinary
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/build/check_links.sh some "Bullet"
                 $<TARGET_FILE:narrate>)
# The language participant: no simulator library and none of the simulator's own code (its
# scenes, world, renderer: symbols in narrate::sim); it may read images (OpenCV).
add_executable(narrate_language_node_only build/language_node_main.cpp)
target_link_libraries(narrate_language_node_only PRIVATE narrate_language_nodes narrate_warnings)
set(narrate_sim_shared "Bullet|urdfdom_world|assimp")
set(narrate_sim_code "narrate::sim::")
add_test(NAME BuildGraph.TheLanguageParticipantLinksNoSimulatorLibrary
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/build/check_links.sh none "${narrate_sim_shared}"
                 $<TARGET_FILE:narrate_language_node_only>)
add_test(NAME BuildGraph.TheLanguageParticipantHoldsNoSimulatorCode
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/build/check_links.sh nosym "${narrate_sim_code}"
                 $<TARGET_FILE:narrate_language_node_only>)
# The perception participant: no physics library and none of the simulator's scenes or world;
# its robot self-filter renders the robot's URDF with the simulator's rasterizer
# (narrate_sim_render), which is neither.
add_executable(narrate_perception_node_only build/perception_node_main.cpp)
target_link_libraries(narrate_perception_node_only PRIVATE narrate_perception_nodes
                                                           narrate_warnings)
set(narrate_sim_world "narrate::sim::(make_scene|World::|SceneSpec::|EpisodeMonitor|build_world)")
add_test(NAME BuildGraph.ThePerceptionParticipantLinksNoPhysics
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/build/check_links.sh none "Bullet"
                 $<TARGET_FILE:narrate_perception_node_only>)
add_test(NAME BuildGraph.ThePerceptionParticipantHoldsNoSceneNorWorld
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/build/check_links.sh nosym "${narrate_sim_world}"
                 $<TARGET_FILE:narrate_perception_node_only>)
add_test(NAME BuildGraph.TheCheckSeesTheWorldInTheFullBinary
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/build/check_links.sh sym "${narrate_sim_world}"
                 $<TARGET_FILE:narrate>)
add_test(NAME BuildGraph.TheControlParticipantsHoldNoSimulatorCode
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/build/check_links.sh nosym "${narrate_sim_code}"
                 $<TARGET_FILE:narrate_control_nodes_only>)
add_test(NAME BuildGraph.TheCheckSeesSimulatorCodeInTheFullBinary
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/build/check_links.sh sym "narrate::sim::make_scene"
                 $<TARGET_FILE:narrate>)

# MCAP bags (components/mcap): round trips, files cut off or damaged, and the official readers
# (tests/npm/read_mcap.mjs: @mcap/core, @foxglove/rosmsg2-serialization) on what we write.
find_program(NODE_EXECUTABLE node REQUIRED)
narrate_test(test_mcap mcap/test_mcap.cpp)
target_link_libraries(test_mcap PRIVATE narrate_mcap nlohmann_json::nlohmann_json)
target_include_directories(test_mcap PRIVATE ${PROJECT_SOURCE_DIR}/components/mcap/src)
target_compile_definitions(test_mcap PRIVATE NARRATE_NODE="${NODE_EXECUTABLE}"
                                             NARRATE_NPM_DIR="${PROJECT_SOURCE_DIR}/tests/npm")

# The Foxglove WebSocket server (components/viz) against the official client
# (tests/npm/viz_client.mjs: @foxglove/ws-protocol, @foxglove/rosmsg2-serialization) and raw sockets:
# what it advertises and sends, bad and stalled clients, shutdown.
find_program(NODE_EXECUTABLE node REQUIRED)
narrate_test(test_viz_server viz/test_viz_server.cpp)
target_link_libraries(test_viz_server PRIVATE narrate_viz nlohmann_json::nlohmann_json)
target_include_directories(test_viz_server PRIVATE ${PROJECT_SOURCE_DIR}/components/viz/src)
target_compile_definitions(test_viz_server PRIVATE NARRATE_NODE="${NODE_EXECUTABLE}"
                                                   NARRATE_NPM_DIR="${PROJECT_SOURCE_DIR}/tests/npm")

# The topics ROS 2 viewers expect (/joint_states, /tf, /tf_static, /scene/markers) during a
# multi-process run, against the URDF, the robot side's state, forward kinematics and the plans.
narrate_test(test_viewer_topics nodes/test_viewer_topics.cpp)
target_link_libraries(test_viewer_topics PRIVATE narrate_nodes narrate_msgs)
target_include_directories(test_viewer_topics PRIVATE ${PROJECT_SOURCE_DIR}/components/nodes/src)
target_compile_definitions(test_viewer_topics PRIVATE NARRATE_BIN="$<TARGET_FILE:narrate>")
add_dependencies(test_viewer_topics narrate)
