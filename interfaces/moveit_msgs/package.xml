<?xml version="1.0"?>
<package format="2">
  <name>moveit_msgs</name>
  <version>0.11.4</version>
  <description>
    Interface-only build of moveit_msgs (Noetic, 0.11.4) for systems that do not ship it (MoveIt is not in
    Debian 12): the upstream package, type and field names, so MD5 sums match those of MoveIt's clients.
  </description>
  <maintainer email="dev@manipulation-framework.invalid">Manipulation framework team</maintainer>
  <license>BSD</license>

  <buildtool_depend>catkin</buildtool_depend>
  <build_depend>message_generation</build_depend>
  <exec_depend>message_runtime</exec_depend>
  <depend>actionlib_msgs</depend>
  <depend>geometry_msgs</depend>
  <depend>object_recognition_msgs</depend>
  <depend>octomap_msgs</depend>
  <depend>sensor_msgs</depend>
  <depend>shape_msgs</depend>
  <depend>std_msgs</depend>
  <depend>trajectory_msgs</depend>
</package>
