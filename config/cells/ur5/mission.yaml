# The ur5 cell's mission (Made by make_cell from package://example-robot-data/robots/ur_description/urdf/ur5_robot.urdf):
# a box of cubes, a tray of three single slots (every spot checked reachable from above, collision-free),
# and the job: every cube into the tray. Edit it.
world:
  boxes:
  - name: box_a
    location:
      frame: world
      pose: [0.3158, 0.265, 0.022, 0, 0, 0, 1]
  types:
    cube:
      shapes:
      - box: [0.04, 0.04, 0.04]
      grasps:
      - tool: gripper
        pose: [0, 0, 0, 1.0, 0.0, 0.0, 0.0]
        approach: [0.0, 0.0, -0.12, 0, 0, 0, 1]
        leave: [0.0, 0.0, -0.12, 0, 0, 0, 1]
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
  objects:
  - name: cube_1
    type: cube
    box: box_a
    pose: [0.2658, 0.215, 0.022, 0, 0, 0, 1]
  - name: cube_2
    type: cube
    box: box_a
    pose: [0.3658, 0.215, 0.022, 0, 0, 0, 1]
  - name: cube_3
    type: cube
    box: box_a
    pose: [0.3158, 0.325, 0.022, 0, 0, 0, 1]
  slots_groups:
  - name: tray
    slots:
    - name: tray_0
      size: 1
      location:
        frame: world
        pose: [0.2158, -0.265, 0.022, 1.0, 0.0, 0.0, 0.0]
        approach: [0.0, 0.0, -0.12, 0, 0, 0, 1]
        leave: [0.0, 0.0, -0.12, 0, 0, 0, 1]
    - name: tray_1
      size: 1
      location:
        frame: world
        pose: [0.3158, -0.265, 0.022, 1.0, 0.0, 0.0, 0.0]
        approach: [0.0, 0.0, -0.12, 0, 0, 0, 1]
        leave: [0.0, 0.0, -0.12, 0, 0, 0, 1]
    - name: tray_2
      size: 1
      location:
        frame: world
        pose: [0.4158, -0.265, 0.022, 1.0, 0.0, 0.0, 0.0]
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
