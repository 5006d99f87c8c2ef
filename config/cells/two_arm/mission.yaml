# The two-arm cell's mission: both arms at the same time (together: one step per arm), each taking the
# cubes of its own box (on its outer side) into its own tray (between the arms), then both home. A motion
# starts only when it crosses none of the other arm's motions under way (else it waits, then plans again).
# Written by hand from config/cells/ur5/mission.yaml, mirrored for the right arm.
world:
  boxes:
  - name: box_left
    location:
      frame: world
      pose: [0.3158, 0.715, 0.022, 0, 0, 0, 1]
  - name: box_right
    location:
      frame: world
      pose: [0.3158, -0.715, 0.022, 0, 0, 0, 1]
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
  - name: left_cube_1
    type: cube
    box: box_left
    pose: [0.2658, 0.665, 0.022, 0, 0, 0, 1]
  - name: left_cube_2
    type: cube
    box: box_left
    pose: [0.3658, 0.665, 0.022, 0, 0, 0, 1]
  - name: left_cube_3
    type: cube
    box: box_left
    pose: [0.3158, 0.775, 0.022, 0, 0, 0, 1]
  - name: right_cube_1
    type: cube
    box: box_right
    pose: [0.2658, -0.665, 0.022, 0, 0, 0, 1]
  - name: right_cube_2
    type: cube
    box: box_right
    pose: [0.3658, -0.665, 0.022, 0, 0, 0, 1]
  - name: right_cube_3
    type: cube
    box: box_right
    pose: [0.3158, -0.775, 0.022, 0, 0, 0, 1]
  slots_groups:
  - name: tray_left
    slots:
    - name: left_tray_0
      size: 1
      location:
        frame: world
        pose: [0.2158, 0.185, 0.022, 1.0, 0.0, 0.0, 0.0]
        approach: [0.0, 0.0, -0.12, 0, 0, 0, 1]
        leave: [0.0, 0.0, -0.12, 0, 0, 0, 1]
    - name: left_tray_1
      size: 1
      location:
        frame: world
        pose: [0.3158, 0.185, 0.022, 1.0, 0.0, 0.0, 0.0]
        approach: [0.0, 0.0, -0.12, 0, 0, 0, 1]
        leave: [0.0, 0.0, -0.12, 0, 0, 0, 1]
    - name: left_tray_2
      size: 1
      location:
        frame: world
        pose: [0.4158, 0.185, 0.022, 1.0, 0.0, 0.0, 0.0]
        approach: [0.0, 0.0, -0.12, 0, 0, 0, 1]
        leave: [0.0, 0.0, -0.12, 0, 0, 0, 1]
  - name: tray_right
    slots:
    - name: right_tray_0
      size: 1
      location:
        frame: world
        pose: [0.2158, -0.185, 0.022, 1.0, 0.0, 0.0, 0.0]
        approach: [0.0, 0.0, -0.12, 0, 0, 0, 1]
        leave: [0.0, 0.0, -0.12, 0, 0, 0, 1]
    - name: right_tray_1
      size: 1
      location:
        frame: world
        pose: [0.3158, -0.185, 0.022, 1.0, 0.0, 0.0, 0.0]
        approach: [0.0, 0.0, -0.12, 0, 0, 0, 1]
        leave: [0.0, 0.0, -0.12, 0, 0, 0, 1]
    - name: right_tray_2
      size: 1
      location:
        frame: world
        pose: [0.4158, -0.185, 0.022, 1.0, 0.0, 0.0, 0.0]
        approach: [0.0, 0.0, -0.12, 0, 0, 0, 1]
        leave: [0.0, 0.0, -0.12, 0, 0, 0, 1]
mission:
- together:
  - action: go_to
    arm: left_arm
    params:
      location_names: [home]
  - action: go_to
    arm: right_arm
    params:
      location_names: [home]
- together:
  - arm: left_arm
    pick:
      box_names: [box_left]
    place:
      slots_group_names: [tray_left]
    repeat: true
  - arm: right_arm
    pick:
      box_names: [box_right]
    place:
      slots_group_names: [tray_right]
    repeat: true
- together:
  - action: go_to
    arm: left_arm
    params:
      location_names: [home]
  - action: go_to
    arm: right_arm
    params:
      location_names: [home]
