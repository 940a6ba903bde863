# The multi-process Stack demo as containers: one service per participant of
# components/launch/stack.yaml, each running exactly the command `narrate launch` would start
# (`narrate node KIND ARGS... --seed 1`); domain and partition come from the environment
# (NARRATE_DOMAIN, NARRATE_PARTITION), fixed here so that the four containers find each other.
# tests/launch/test_compose.cpp checks that these commands match the launch file.
#
#   docker compose -f docker/compose.yaml up --build --abort-on-container-exit --exit-code-from sim
#
# The sim service runs the episode; its exit ends the demo (--abort-on-container-exit stops the
# others, --exit-code-from sim makes its exit code compose's: 0 success, 1 task failed).
# network_mode host: Fast DDS discovery uses multicast on the host's interfaces. No common
# /dev/shm (no ipc: host): docker/fastdds_udp.xml (FASTRTPS_DEFAULT_PROFILES_FILE) keeps every
# sample on UDP, data sharing off; a ROS 2 container beside them takes the same file (with
# RMW_FASTRTPS_USE_QOS_FROM_XML=1). init: a real PID 1 that forwards signals and reaps.
services:
  sim:
    image: narrate:latest
    build: {context: .., dockerfile: docker/Dockerfile}
    command: ["narrate", "node", "sim", "--task", "stack", "--seed", "1"]
    environment: {NARRATE_DOMAIN: "17", NARRATE_PARTITION: "narrate-compose", NARRATE_LOG: "info",
                  FASTRTPS_DEFAULT_PROFILES_FILE: /opt/narrate/docker/fastdds_udp.xml}
    network_mode: host
    init: true
    stop_signal: SIGINT
  language:
    image: narrate:latest
    build: {context: .., dockerfile: docker/Dockerfile}
    command: ["narrate", "node", "language", "--task", "stack", "--llm", "offline", "--query",
              "stack all cubes on top of the blue one", "--seed", "1"]
    environment: {NARRATE_DOMAIN: "17", NARRATE_PARTITION: "narrate-compose", NARRATE_LOG: "info",
                  FASTRTPS_DEFAULT_PROFILES_FILE: /opt/narrate/docker/fastdds_udp.xml}
    network_mode: host
    init: true
    stop_signal: SIGINT
  mpc:
    image: narrate:latest
    build: {context: .., dockerfile: docker/Dockerfile}
    command: ["narrate", "node", "mpc", "--task", "stack", "--seed", "1"]
    environment: {NARRATE_DOMAIN: "17", NARRATE_PARTITION: "narrate-compose", NARRATE_LOG: "info",
                  FASTRTPS_DEFAULT_PROFILES_FILE: /opt/narrate/docker/fastdds_udp.xml}
    network_mode: host
    init: true
    stop_signal: SIGINT
  tracker:
    image: narrate:latest
    build: {context: .., dockerfile: docker/Dockerfile}
    command: ["narrate", "node", "tracker", "--task", "stack", "--seed", "1"]
    environment: {NARRATE_DOMAIN: "17", NARRATE_PARTITION: "narrate-compose", NARRATE_LOG: "info",
                  FASTRTPS_DEFAULT_PROFILES_FILE: /opt/narrate/docker/fastdds_udp.xml}
    network_mode: host
    init: true
    stop_signal: SIGINT
