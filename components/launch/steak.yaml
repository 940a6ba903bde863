# NARRATE launch file: the multi-process Cook Steak run (two arms, offline language backend,
# the paper's query). Run it with
#   narrate launch components/launch/steak.yaml [--seed S] [--domain N] [--partition NAME] [--json]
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
# Two arms (left, right): every node takes the scene, and so both arms, from --task.
seed: 1
partition: auto
nodes:
  - name: sim
    node: sim
    args: ["--task", "steak"]
    episode: true
  - name: language
    node: language
    args: ["--task", "steak", "--llm", "offline", "--query", "cook the steak"]
  - name: mpc
    node: mpc
    args: ["--task", "steak"]
  - name: tracker
    node: tracker
    args: ["--task", "steak"]
