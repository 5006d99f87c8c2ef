# Incremental joint motion: displacements and/or velocities per named joint.
Header header
string[] joint_names
float64[] displacements
float64[] velocities
float64 duration
