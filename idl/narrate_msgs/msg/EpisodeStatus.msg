# Progress and outcome of an episode; topic /episode/status (reliable, transient local, keep
# last 64). The language participant reports sub-tasks as they start and end; the simulator
# reports the verdict when the episode is over.
std_msgs/Header header
string source  # "language", "sim" or "perception"
uint64 tick
float64 t
string[<=256] events  # progress lines since the last status
uint32 steps_done
uint32 steps_total
bool plan_finished
bool code_failure
string error  # a participant failed (bad input, LLM error)
string fault  # a participant this one depends on vanished; the arms hold
string designer
string query
string[<=512] plan
uint32 mpc_solves
uint32 mpc_holds
uint32 stale_waits  # times the arms held for a stale estimate (source "language")
float64[<=8192] solve_times_ms
bool over  # the episode is over (source "sim")
string verdict_json  # the verdict, as narrate run --json prints it; from
# "perception" on /perception/status its "perception" object
# On /episode/ready: the participants this one reads from ("perception", "camera front"),
# which the simulator waits for too, and the topics it writes (a camera's: colour, depth
# when it has depth, camera info).
string[<=32] awaits
string[<=32] writes
