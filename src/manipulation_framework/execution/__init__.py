"""The execution layer: protocols toward the robot and MoveIt-style execution monitoring."""
