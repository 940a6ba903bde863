# NARRATE launch file: the pipeline against the mock robot (`narrate node robot --driver mock`),
# as ros2_control's mock hardware stands in for a real one: the Stack cell's arm moving by its
# own rigid-body dynamics (KDL from its URDF), no objects, no simulator. The plan
# (prompts/plans/mock_reach.json) reaches above fixed points, closes and opens the gripper, and
# goes round a keep-out circle; the verdict reports the tracking error and the timing. The
# language, MPC and tracker participants are the ones every other run uses. Run it with
#   narrate launch components/launch/mock_robot.yaml [--json]
# and add "--hardware" to the robot's args for a robot on its own clock. The format is
# stack.yaml's; plan paths are relative to the directory narrate runs in.
seed: 1
partition: auto
nodes:
  - name: robot
    node: robot
    args: ["--task", "stack", "--driver", "mock", "--time-limit", "30"]
    episode: true
  - name: language
    node: language
    args: ["--task", "stack", "--plan", "prompts/plans/mock_reach.json", "--query",
           "reach three points above the table, close and open the gripper"]
  - name: mpc
    node: mpc
    args: ["--task", "stack"]
  - name: tracker
    node: tracker
    args: ["--task", "stack"]
