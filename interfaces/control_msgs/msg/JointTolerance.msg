# Per-joint tolerance for trajectory execution; 0 means the controller's default,
# a negative value means no limit.
string name
float64 position
float64 velocity
float64 acceleration
