# Timing statistics of one controller's update loop.
string name
string type
time timestamp
bool running
duration max_time
duration mean_time
duration variance_time
int32 num_control_loop_overruns
time time_last_control_loop_overrun
