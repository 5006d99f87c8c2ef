# A small world for the UR10 cell: two bins on the table and a crate between them.
locations:
  - {name: bin_left, frame: world, pose: [0.6, 0.45, 1.0, 1.0, 0.0, 0.0, 0.0],
     approach: [0, 0, -0.12, 0, 0, 0, 1], leave: [0, 0, -0.15, 0, 0, 0, 1]}
  - {name: bin_right, frame: world, pose: [0.6, -0.45, 1.0, 1.0, 0.0, 0.0, 0.0],
     approach: [0, 0, -0.12, 0, 0, 0, 1], leave: [0, 0, -0.15, 0, 0, 0, 1]}
scene_objects:
  - id: crate
    header: {frame_id: world}
    primitives: [{type: box, dimensions: [0.2, 0.2, 0.3]}]
    primitive_poses: [{position: [0.7, 0.0, 0.95], orientation: [0, 0, 0, 1]}]
