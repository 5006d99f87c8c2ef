# The panda cell: Made by make_cell from package://example-robot-data/robots/panda_description/urdf/panda.urdf.
# The robot stands on a table (top at z = 0); its move group 'panda_arm' ends at the tool
# centre point 'panda_hand_tcp'. Home: the SRDF's group_state 'default'.
cell:
  name: panda
  world_link: world
  fixtures:
  - name: table
    parent: world
    xyz: [0.232, 0.0, -0.02]
    box: [1.85, 1.85, 0.04]
  robot: {urdf: 'package://example-robot-data/robots/panda_description/urdf/panda.urdf', parent: world, srdf: 'package://example-robot-data/robots/panda_description/srdf/panda.srdf'}
move_groups:
  panda_arm:
    base_link: panda_link0
    tip_link: panda_link7
    tool_link: panda_hand_tcp
    preferred_configuration: [0.0, -0.785398, 0.0, -2.35619, 0.0, 1.5707, 0.785398]
    ik_solver: auto
    ik_timeout: 0.005
    max_ik_solutions: 8
