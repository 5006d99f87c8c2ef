<?xml version="1.0"?>
<!-- A two-finger parallel gripper (85 mm stroke) built from primitives, each finger on its own joint
     (no mimic: the controller drives both), closing along y. Mount its root link on the robot flange
     (tool0). It has no tool-centre-point link: make_cell adds one between the fingertips. -->
<robot name="two_finger_gripper">
  <link name="tfg_base_link">
    <visual><origin xyz="0 0 0.03"/><geometry><cylinder radius="0.04" length="0.06"/></geometry><material name="tfg_grey"><color rgba="0.35 0.35 0.38 1"/></material></visual>
    <collision><origin xyz="0 0 0.03"/><geometry><cylinder radius="0.04" length="0.06"/></geometry></collision>
    <visual><origin xyz="0 0 0.075"/><geometry><box size="0.06 0.14 0.03"/></geometry><material name="tfg_grey"/></visual>
    <collision><origin xyz="0 0 0.075"/><geometry><box size="0.06 0.14 0.03"/></geometry></collision>
  </link>
  <link name="tfg_left_finger">
    <visual><origin xyz="0 0.01 0.03"/><geometry><box size="0.03 0.02 0.06"/></geometry><material name="tfg_grey"/></visual>
    <collision><origin xyz="0 0.01 0.03"/><geometry><box size="0.03 0.02 0.06"/></geometry></collision>
  </link>
  <link name="tfg_right_finger">
    <visual><origin xyz="0 -0.01 0.03"/><geometry><box size="0.03 0.02 0.06"/></geometry><material name="tfg_grey"/></visual>
    <collision><origin xyz="0 -0.01 0.03"/><geometry><box size="0.03 0.02 0.06"/></geometry></collision>
  </link>
  <!-- each joint is its finger's travel from the centre: 0 closed, 0.0425 open -->
  <joint name="tfg_left_finger_joint" type="prismatic">
    <parent link="tfg_base_link"/>
    <child link="tfg_left_finger"/>
    <origin xyz="0 0 0.09"/>
    <axis xyz="0 1 0"/>
    <limit lower="0.0" upper="0.0425" velocity="0.1" effort="100"/>
  </joint>
  <joint name="tfg_right_finger_joint" type="prismatic">
    <parent link="tfg_base_link"/>
    <child link="tfg_right_finger"/>
    <origin xyz="0 0 0.09"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0.0" upper="0.0425" velocity="0.1" effort="100"/>
  </joint>
</robot>
