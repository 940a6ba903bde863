# NARRATE launch file: the Stack demo against a robot side that runs on its own clock, as a real
# arm does (`narrate node sim --hardware`): it steps at 1 kHz of wall time whether or not a
# command came, applies the newest, and stops with a reflex after 20 cycles in a row without one.
# The other participants learn it from /robot/cell and need no flag. Run it with
#   narrate launch components/launch/stack_hardware.yaml [--seed S] [--json]
# A network between the tracker and the arm: add "--latency-ms", "2", "--jitter-ms", "1",
# "--loss", "0.01" to the sim's args. The format is stack.yaml's.
seed: 1
partition: auto
nodes:
  - name: sim
    node: sim
    args: ["--task", "stack", "--hardware"]
    episode: true
  - name: language
    node: language
    args: ["--task", "stack", "--llm", "offline", "--query", "stack all cubes on top of the blue one"]
  - name: mpc
    node: mpc
    args: ["--task", "stack"]
  - name: tracker
    node: tracker
    args: ["--task", "stack"]
