# The whole cell.
string source  # who describes it: "sim", "mock", a driver's name
float64 control_period  # s between the robot's state samples and commands
bool lockstep  # true: the robot waits for each tick's command (the simulator);
# false: it runs on its own clock (a real arm, --hardware)
ArmDescription[<=4] arms
