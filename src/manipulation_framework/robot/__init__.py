"""Robot model (URDF), move groups and kinematics (FK, Jacobian, IK solvers)."""
