# The panda cell's mission (Made by make_cell from package://example-robot-data/robots/panda_description/urdf/panda.urdf):
# a box of cubes, a tray of three single slots (every spot checked reachable from above, collision-free),
# and the job: every cube into the tray. Edit it.
world:
  boxes:
  - name: box_a
    location:
      frame: world
      pose: [0.3264, 0.2739, 0.022, 0, 0, 0, 1]
  types:
    cube:
      shapes:
      - box: [0.04, 0.04, 0.04]
      grasps:
      - tool: gripper
        pose: [0, 0, 0, 0.707106781, 0.707106781, 0.0, 0.0]
        approach: [0.0, 0.0, -0.12, 0, 0, 0, 1]
        leave: [0.0, 0.0, -0.12, 0, 0, 0, 1]
      - tool: gripper
        pose: [0, 0, 0, 0.0, 1.0, 0.0, 0.0]
        approach: [0.0, 0.0, -0.12, 0, 0, 0, 1]
        leave: [0.0, 0.0, -0.12, 0, 0, 0, 1]
      - tool: gripper
        pose: [0, 0, 0, -0.707106781, 0.707106781, 0.0, 0.0]
        approach: [0.0, 0.0, -0.12, 0, 0, 0, 1]
        leave: [0.0, 0.0, -0.12, 0, 0, 0, 1]
      - tool: gripper
        pose: [0, 0, 0, 1.0, 0.0, 0.0, 0.0]
        approach: [0.0, 0.0, -0.12, 0, 0, 0, 1]
        leave: [0.0, 0.0, -0.12, 0, 0, 0, 1]
  objects:
  - name: cube_1
    type: cube
    box: box_a
    pose: [0.2764, 0.2239, 0.022, 0, 0, 0, 1]
  - name: cube_2
    type: cube
    box: box_a
    pose: [0.3764, 0.2239, 0.022, 0, 0, 0, 1]
  - name: cube_3
    type: cube
    box: box_a
    pose: [0.3264, 0.3339, 0.022, 0, 0, 0, 1]
  slots_groups:
  - name: tray
    slots:
    - name: tray_0
      size: 1
      location:
        frame: world
        pose: [0.2264, -0.2739, 0.022, 0.707106781, 0.707106781, 0.0, 0.0]
        approach: [0.0, 0.0, -0.12, 0, 0, 0, 1]
        leave: [0.0, 0.0, -0.12, 0, 0, 0, 1]
    - name: tray_1
      size: 1
      location:
        frame: world
        pose: [0.3264, -0.2739, 0.022, 0.707106781, 0.707106781, 0.0, 0.0]
        approach: [0.0, 0.0, -0.12, 0, 0, 0, 1]
        leave: [0.0, 0.0, -0.12, 0, 0, 0, 1]
    - name: tray_2
      size: 1
      location:
        frame: world
        pose: [0.4264, -0.2739, 0.022, 0.707106781, 0.707106781, 0.0, 0.0]
        approach: [0.0, 0.0, -0.12, 0, 0, 0, 1]
        leave: [0.0, 0.0, -0.12, 0, 0, 0, 1]
mission:
- action: go_to
  params:
    location_names: [home]
- pick:
    object_types: [cube]
  place:
    slots_group_names: [tray]
  repeat: true
- action: go_to
  params:
    location_names: [home]
