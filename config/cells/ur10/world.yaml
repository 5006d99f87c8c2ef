# The demo's world (planning side) for the UR10 cell: the crate the planner avoids, two bins, and
# the places of the two parts that the simulated world (config/cells/ur10/sim_world.yaml) holds. The
# parts themselves are not in the planning scene: the gripper finds them (as in issue 12's demo).
locations:
  - {name: bin_left, frame: world, pose: [0.6, 0.45, 1.0, 1.0, 0.0, 0.0, 0.0],
     approach: [0, 0, -0.12, 0, 0, 0, 1], leave: [0, 0, -0.15, 0, 0, 0, 1]}
  - {name: bin_right, frame: world, pose: [0.6, -0.45, 1.0, 1.0, 0.0, 0.0, 0.0],
     approach: [0, 0, -0.12, 0, 0, 0, 1], leave: [0, 0, -0.15, 0, 0, 0, 1]}
  - {name: part_a, frame: world, pose: [0.40, 0.60, 0.83, 1.0, 0.0, 0.0, 0.0],
     approach: [0, 0, -0.12, 0, 0, 0, 1], leave: [0, 0, -0.15, 0, 0, 0, 1]}
  - {name: drop_right, frame: world, pose: [0.40, -0.60, 0.85, 1.0, 0.0, 0.0, 0.0],
     approach: [0, 0, -0.12, 0, 0, 0, 1], leave: [0, 0, -0.15, 0, 0, 0, 1]}
  - {name: screw_spot, frame: world, pose: [0.45, -0.15, 0.9, 1.0, 0.0, 0.0, 0.0],
     approach: [0, 0, -0.1, 0, 0, 0, 1], leave: [0, 0, -0.12, 0, 0, 0, 1]}
scene_objects:
  - id: crate
    header: {frame_id: world}
    primitives: [{type: box, dimensions: [0.2, 0.2, 0.3]}]
    primitive_poses: [{position: [0.7, 0.0, 0.95], orientation: [0, 0, 0, 1]}]
