# The default cell: a UR10 on a table with a 2F-140-like parallel gripper on tool0.
cell:
  name: ur10_cell
  world_link: world
  fixtures:
    - {name: table, parent: world, xyz: [0.0, 0.0, 0.4], box: [1.6, 1.2, 0.8]}
  robot:
    # no SRDF: example-robot-data ships none for the UR10 (ur_description/srdf/ur10_robot.srdf)
    urdf: package://example-robot-data/robots/ur_description/urdf/ur10_robot.urdf
    parent: world
    xyz: [0.0, 0.0, 0.8]
  tools:
    - {urdf: package://manipulation_framework/config/tools/parallel_gripper_2f140.urdf, parent: tool0}

move_groups:
  manipulator:
    base_link: base_link
    tip_link: tool0
    tool_link: gripper_tcp
    preferred_configuration: [0.0, -1.5708, 1.5708, -1.5708, -1.5708, 0.0]
    joint_weights: [1.0, 1.0, 1.0, 0.5, 0.5, 0.5]
    ik_solver: auto
    ik_timeout: 0.005
    max_ik_solutions: 8
