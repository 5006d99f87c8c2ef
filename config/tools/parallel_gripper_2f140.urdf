<?xml version="1.0"?>
<!-- A two-finger parallel gripper shaped like a Robotiq 2F-140, built from primitives.
     Mount its root link on the robot flange (tool0); gripper_tcp is the tool centre point. -->
<robot name="parallel_gripper_2f140">
  <link name="gripper_base_link">
    <visual><origin xyz="0 0 0.035"/><geometry><cylinder radius="0.045" length="0.07"/></geometry><material name="gripper_dark"><color rgba="0.2 0.2 0.22 1"/></material></visual>
    <collision><origin xyz="0 0 0.035"/><geometry><cylinder radius="0.045" length="0.07"/></geometry></collision>
    <visual><origin xyz="0 0 0.1"/><geometry><box size="0.17 0.07 0.06"/></geometry><material name="gripper_dark"/></visual>
    <collision><origin xyz="0 0 0.1"/><geometry><box size="0.17 0.07 0.06"/></geometry></collision>
  </link>
  <link name="gripper_left_finger">
    <visual><origin xyz="0 0 0.04"/><geometry><box size="0.02 0.03 0.08"/></geometry><material name="gripper_dark"/></visual>
    <collision><origin xyz="0 0 0.04"/><geometry><box size="0.02 0.03 0.08"/></geometry></collision>
  </link>
  <link name="gripper_right_finger">
    <visual><origin xyz="0 0 0.04"/><geometry><box size="0.02 0.03 0.08"/></geometry><material name="gripper_dark"/></visual>
    <collision><origin xyz="0 0 0.04"/><geometry><box size="0.02 0.03 0.08"/></geometry></collision>
  </link>
  <link name="gripper_tcp"/>
  <!-- finger_joint is the opening of one finger from the centre: 0 closed, 0.07 open (140 mm stroke) -->
  <joint name="gripper_finger_joint" type="prismatic">
    <parent link="gripper_base_link"/>
    <child link="gripper_left_finger"/>
    <origin xyz="0.01 0 0.13"/>
    <axis xyz="1 0 0"/>
    <limit lower="0.0" upper="0.07" velocity="0.1" effort="125"/>
  </joint>
  <joint name="gripper_right_finger_joint" type="prismatic">
    <parent link="gripper_base_link"/>
    <child link="gripper_right_finger"/>
    <origin xyz="-0.01 0 0.13"/>
    <axis xyz="-1 0 0"/>
    <limit lower="0.0" upper="0.07" velocity="0.1" effort="125"/>
    <mimic joint="gripper_finger_joint" multiplier="1" offset="0"/>
  </joint>
  <joint name="gripper_tcp_joint" type="fixed">
    <parent link="gripper_base_link"/>
    <child link="gripper_tcp"/>
    <origin xyz="0 0 0.2"/>
  </joint>
</robot>
