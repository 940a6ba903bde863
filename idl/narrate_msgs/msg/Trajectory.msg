# One receding-horizon solution of the Trajectory Generator; topic /mpc/trajectory
# (reliable, volatile: consumed at the MPC tick it was solved for).
# SolveStatus
uint32 SOLVE_OPTIMAL=0
uint32 SOLVE_ACCEPTABLE=1
uint32 SOLVE_MAX_ITERATIONS=2
uint32 SOLVE_INFEASIBLE=3
uint32 SOLVE_FAILED=4

std_msgs/Header header
uint64 tick  # the physics tick it was solved at (lockstep)
uint32 formulation_id
float64 dt  # s between horizon points
ArmTrajectory[<=2] arms
float64 objective  # J
float64 objective_delta  # J - J of the previous step (same formulation)
uint32 status  # a SolveStatus: SOLVE_OPTIMAL, SOLVE_ACCEPTABLE, SOLVE_MAX_ITERATIONS, SOLVE_INFEASIBLE, SOLVE_FAILED
uint32 iterations
float64 solve_time_s
bool hold  # true: the solve failed and the arms must hold
float64 stage_objective  # the OD objective at the first planned state
float64 max_violation  # largest constraint violation of the plan
string message  # why it holds, or the solver's note
