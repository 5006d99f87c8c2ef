# Target opening of the gripper and the effort it may use to get there.
float64 position
float64 max_effort
