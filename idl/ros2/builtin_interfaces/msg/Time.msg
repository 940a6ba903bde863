# A time: seconds and nanoseconds (sim time on every run topic).
int32 sec
uint32 nanosec
