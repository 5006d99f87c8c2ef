<?xml version="1.0"?>
<package format="2">
  <name>control_msgs</name>
  <version>1.5.2</version>
  <description>
    Interface-only build of control_msgs (Noetic, 1.5) for systems that do not ship it: the
    upstream package, type and field names, so MD5 sums match those of real drivers.
  </description>
  <maintainer email="dev@manipulation-framework.invalid">Manipulation framework team</maintainer>
  <license>BSD</license>

  <buildtool_depend>catkin</buildtool_depend>
  <build_depend>message_generation</build_depend>
  <exec_depend>message_runtime</exec_depend>
  <depend>actionlib_msgs</depend>
  <depend>geometry_msgs</depend>
  <depend>std_msgs</depend>
  <depend>trajectory_msgs</depend>
</package>
