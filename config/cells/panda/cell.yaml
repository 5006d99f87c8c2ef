# A Franka Panda on the floor with its own hand: the numeric-IK (7-DOF) reference cell.
cell:
  name: panda_cell
  robot:
    urdf: package://example-robot-data/robots/panda_description/urdf/panda.urdf
    # its <disable_collisions> pairs join the allowed-collision matrix: the fingers of the
    # closed hand touch by design (without a key, <pkg>/srdf/<urdf stem>.srdf is used when it exists)
    srdf: package://example-robot-data/robots/panda_description/srdf/panda.srdf
    parent: world

move_groups:
  panda_arm:
    base_link: panda_link0
    tip_link: panda_link8
    tool_link: panda_hand_tcp
    preferred_configuration: [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]
    ik_solver: auto
    ik_timeout: 0.005
    max_ik_solutions: 8
