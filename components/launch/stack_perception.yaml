# NARRATE launch file: the multi-process Stack (one arm, offline language backend, the paper's
# query) with perception in the loop: the two simulated RGB-D cameras and the perception
# participant as processes of their own, the language and MPC participants planning on
# /scene/estimated (the simulator's truth only judges and feeds the cameras). Run it with
#   narrate launch components/launch/stack_perception.yaml [--seed S] [--domain N] [--partition NAME] [--json]
# It is the episode of `narrate run --task stack --perception`, to the bit.
#
# Format (every key is checked; an unknown or misspelt key is an error naming file and line):
#   domain: N          optional; DDS domain id 0-232. --domain, then NARRATE_DOMAIN, win over it.
#   partition: NAME    optional; "auto" (the default) = a partition unique to this launch, so
#                      concurrent launches never cross-talk. --partition / NARRATE_PARTITION win.
#   seed: S            optional (default 1); --seed wins. Every node gets the same --seed.
#   nodes:             the participants, each started as `narrate node KIND ARGS...
#                      --seed S --domain D --partition P` in its own process:
#     - name: NAME     unique; the log prefix "[NAME] " (letters, digits, '_', '-')
#       node: KIND     sim, robot, language, mpc, tracker, camera or perception
#       args: [...]    the node's own flags (not --seed/--domain/--partition: set above)
#       episode: true  exactly one node: its exit ends the launch and gives its exit code;
#                      with --json its verdict line is the launch's last stdout line.
seed: 1
partition: auto
nodes:
  - name: sim
    node: sim
    args: ["--task", "stack"]
    episode: true
  - name: front
    node: camera
    args: ["--task", "stack", "--name", "front"]
  - name: side
    node: camera
    args: ["--task", "stack", "--name", "side"]
  - name: perception
    node: perception
    args: ["--task", "stack", "--cameras", "front,side"]
  - name: language
    node: language
    args: ["--task", "stack", "--llm", "offline", "--query", "stack all cubes on top of the blue one", "--scene", "estimated"]
  - name: mpc
    node: mpc
    args: ["--task", "stack", "--scene", "estimated"]
  - name: tracker
    node: tracker
    args: ["--task", "stack"]
