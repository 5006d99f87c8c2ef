# What the simulated world of the UR10 cell holds beside the world model's objects (sim.yaml's
# world_model: the mission's): the crate the planner knows from world.yaml and a part only the gripper
# finds. Ground truth: what the gripper closes on and the compliant controller touches.
frame: world
objects:
- name: crate
  box: [0.2, 0.2, 0.3]
  pose: [0.7, 0.0, 0.95, 0, 0, 0, 1]
- name: part_a
  box: [0.04, 0.04, 0.06]
  pose: [0.4, 0.6, 0.83, 0, 0, 0, 1]
