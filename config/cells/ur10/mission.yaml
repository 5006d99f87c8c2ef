# The main job of the UR10 cell: its world model (two boxes of cubes and bolts, a tray of three single
# slots and an infinite conveyor), then the mission: every cube into the tray, every bolt onto the
# conveyor, one screw, home. The simulated world (config/cells/ur10/sim_world.yaml) holds the same objects.
world:
  boxes:
  - name: box_a
    location:
      frame: world
      pose: [0.55, 0.42, 0.8, 0, 0, 0, 1]
  - name: box_b
    location:
      frame: world
      pose: [0.55, -0.42, 0.8, 0, 0, 0, 1]
  types:
    cube:
      shapes:
      - box: [0.04, 0.04, 0.04]
      grasps:
      - tool: gripper
        pose: [0, 0, 0, 1.0, 0.0, 0.0, 0.0]
        approach: [0, 0, -0.12, 0, 0, 0, 1]
        leave: [0, 0, -0.15, 0, 0, 0, 1]
      - tool: gripper
        pose: [0, 0, 0, 0.707106781, 0.707106781, 0.0, 0.0]
        approach: [0, 0, -0.12, 0, 0, 0, 1]
        leave: [0, 0, -0.15, 0, 0, 0, 1]
      - tool: gripper
        pose: [0, 0, 0, 0.0, 1.0, 0.0, 0.0]
        approach: [0, 0, -0.12, 0, 0, 0, 1]
        leave: [0, 0, -0.15, 0, 0, 0, 1]
      - tool: gripper
        pose: [0, 0, 0, -0.707106781, 0.707106781, 0.0, 0.0]
        approach: [0, 0, -0.12, 0, 0, 0, 1]
        leave: [0, 0, -0.15, 0, 0, 0, 1]
    bolt:
      shapes:
      - cylinder: [0.015, 0.06]
      grasps:
      - tool: gripper
        pose: [0, 0, 0, 1.0, 0.0, 0.0, 0.0]
        approach: [0, 0, -0.12, 0, 0, 0, 1]
        leave: [0, 0, -0.15, 0, 0, 0, 1]
      - tool: gripper
        pose: [0, 0, 0, 0.707106781, 0.707106781, 0.0, 0.0]
        approach: [0, 0, -0.12, 0, 0, 0, 1]
        leave: [0, 0, -0.15, 0, 0, 0, 1]
      - tool: gripper
        pose: [0, 0, 0, 0.0, 1.0, 0.0, 0.0]
        approach: [0, 0, -0.12, 0, 0, 0, 1]
        leave: [0, 0, -0.15, 0, 0, 0, 1]
      - tool: gripper
        pose: [0, 0, 0, -0.707106781, 0.707106781, 0.0, 0.0]
        approach: [0, 0, -0.12, 0, 0, 0, 1]
        leave: [0, 0, -0.15, 0, 0, 0, 1]
  objects:
  - name: cube_1
    type: cube
    box: box_a
    pose: [0.5, 0.36, 0.82, 0, 0, 0, 1]
  - name: cube_2
    type: cube
    box: box_a
    pose: [0.62, 0.48, 0.82, 0, 0, 0, 1]
  - name: bolt_1
    type: bolt
    box: box_a
    pose: [0.5, 0.5, 0.83, 0, 0, 0, 1]
  - name: bolt_2
    type: bolt
    box: box_b
    pose: [0.5, -0.36, 0.83, 0, 0, 0, 1]
  - name: bolt_3
    type: bolt
    box: box_b
    pose: [0.62, -0.48, 0.83, 0, 0, 0, 1]
  - name: cube_3
    type: cube
    box: box_b
    pose: [0.5, -0.5, 0.82, 0, 0, 0, 1]
  slots_groups:
  - name: tray
    slots:
    - name: tray_0
      size: 1
      location:
        frame: world
        pose: [0.3, -0.45, 0.822, 1.0, 0.0, 0.0, 0.0]
        approach: [0, 0, -0.12, 0, 0, 0, 1]
        leave: [0, 0, -0.15, 0, 0, 0, 1]
    - name: tray_1
      size: 1
      location:
        frame: world
        pose: [0.3, -0.35, 0.822, 1.0, 0.0, 0.0, 0.0]
        approach: [0, 0, -0.12, 0, 0, 0, 1]
        leave: [0, 0, -0.15, 0, 0, 0, 1]
    - name: tray_2
      size: 1
      location:
        frame: world
        pose: [0.3, -0.25, 0.822, 1.0, 0.0, 0.0, 0.0]
        approach: [0, 0, -0.12, 0, 0, 0, 1]
        leave: [0, 0, -0.15, 0, 0, 0, 1]
  - name: conveyor
    slots:
    - name: conveyor
      size: -1
      location:
        frame: world
        pose: [0.3, 0.4, 0.84, 1.0, 0.0, 0.0, 0.0]
        approach: [0, 0, -0.12, 0, 0, 0, 1]
        leave: [0, 0, -0.15, 0, 0, 0, 1]
mission:
- action: go_to
  params:
    location_names: [home]
- pick:
    object_types: [cube]
  place:
    slots_group_names: [tray]
  repeat: true
- pick:
    object_types: [bolt]
  place:
    slots_group_names: [conveyor]
  repeat: true
- action: screw
  params: {location: screw_spot, property: M4}
- action: go_to
  params:
    location_names: [home]
