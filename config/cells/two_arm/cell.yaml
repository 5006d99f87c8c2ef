# Two UR5s side by side over one table, each with a two-finger gripper (as config/cells/ur5/, made by
# make_cell) mounted with a prefix: every link, joint and SRDF pair of an arm starts with left_ or right_.
# Written by hand from the ur5 cell: the robots list, the prefixes, the mounts 0.9 m apart, two groups.
cell:
  name: two_arm
  world_link: world
  fixtures:
  - {name: table, parent: world, xyz: [0.3, 0.0, -0.02], box: [1.6, 2.4, 0.04]}
  robots:
  - {urdf: 'package://example-robot-data/robots/ur_description/urdf/ur5_robot.urdf', prefix: left_, parent: world, xyz: [0.0, 0.45, 0.0]}
  - {urdf: 'package://example-robot-data/robots/ur_description/urdf/ur5_robot.urdf', prefix: right_, parent: world, xyz: [0.0, -0.45, 0.0]}
  tools:
  - {urdf: 'package://manipulation_framework/config/tools/two_finger_gripper.urdf', prefix: left_, parent: left_tool0}
  - {urdf: ../ur5/tcp.urdf, prefix: left_, parent: left_tfg_base_link, xyz: [0.0, 0.0, 0.13], rpy: [0.0, 0.0, 1.570796]}
  - {urdf: 'package://manipulation_framework/config/tools/two_finger_gripper.urdf', prefix: right_, parent: right_tool0}
  - {urdf: ../ur5/tcp.urdf, prefix: right_, parent: right_tfg_base_link, xyz: [0.0, 0.0, 0.13], rpy: [0.0, 0.0, 1.570796]}
move_groups:
  left_arm:
    base_link: left_base_link
    tip_link: left_wrist_3_link
    tool_link: left_tfg_base_link_tcp
    preferred_configuration: [-0.295553, -1.427011, 1.4211, 1.576707, 1.570796, -0.295552]
    ik_solver: auto
    ik_timeout: 0.005
    max_ik_solutions: 8
  right_arm:
    base_link: right_base_link
    tip_link: right_wrist_3_link
    tool_link: right_tfg_base_link_tcp
    preferred_configuration: [-0.295553, -1.427011, 1.4211, 1.576707, 1.570796, -0.295552]
    ik_solver: auto
    ik_timeout: 0.005
    max_ik_solutions: 8
  both_arms:  # both chains as one group, as MoveIt's both_arms: planned as one (joint goals; IK is per arm)
    groups: [left_arm, right_arm]
    planning_time: 5.0  # s, as MoveIt's default: twelve joints search longer (the tests' crossing: 7 of 10 in 1 s, 10 of 10 in 3 s unloaded; 3 s ran out once beside the suite)
