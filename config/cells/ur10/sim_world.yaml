# The simulated world of the UR10 cell: what the gripper closes on and the compliant controller
# touches (ground truth; the planning side is config/worlds/ and the mission's world model).
frame: world
objects:
- name: crate
  box: [0.2, 0.2, 0.3]
  pose: [0.7, 0.0, 0.95, 0, 0, 0, 1]
- name: part_a
  box: [0.04, 0.04, 0.06]
  pose: [0.4, 0.6, 0.83, 0, 0, 0, 1]
- name: cube_1
  box: [0.04, 0.04, 0.04]
  pose: [0.5, 0.36, 0.82, 0, 0, 0, 1]
- name: cube_2
  box: [0.04, 0.04, 0.04]
  pose: [0.62, 0.48, 0.82, 0, 0, 0, 1]
- name: bolt_1
  cylinder: [0.015, 0.06]
  pose: [0.5, 0.5, 0.83, 0, 0, 0, 1]
- name: bolt_2
  cylinder: [0.015, 0.06]
  pose: [0.5, -0.36, 0.83, 0, 0, 0, 1]
- name: bolt_3
  cylinder: [0.015, 0.06]
  pose: [0.62, -0.48, 0.83, 0, 0, 0, 1]
- name: cube_3
  box: [0.04, 0.04, 0.04]
  pose: [0.5, -0.5, 0.82, 0, 0, 0, 1]
