# The clock of a lockstep run; topic /clock (best effort, keep last 1), published by the
# simulator at every MPC tick.
uint64 tick  # physics ticks since the start
float64 t  # sim seconds
