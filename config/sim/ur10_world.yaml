# The simulated world of the UR10 cell: what the gripper closes on and the compliant controller
# touches (ground truth; the planning scene is loaded separately from config/worlds/).
frame: world
objects:
  - {name: crate, box: [0.2, 0.2, 0.3], pose: [0.7, 0.0, 0.95, 0, 0, 0, 1]}
  - {name: part_a, box: [0.04, 0.04, 0.06], pose: [0.6, 0.45, 0.83, 0, 0, 0, 1]}
  - {name: part_b, cylinder: [0.02, 0.08], pose: [0.6, -0.45, 0.84, 0, 0, 0, 1]}
