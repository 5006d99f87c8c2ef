<?xml version="1.0"?>
<package format="2">
  <name>configuration_msgs</name>
  <version>0.0.0</version>
  <description>
    Interface-only build of configuration_msgs (CNR's cnr_ros_control) for systems that do not
    ship it: the upstream package, type and field names, so MD5 sums match.
  </description>
  <maintainer email="dev@manipulation-framework.invalid">Manipulation framework team</maintainer>
  <license>BSD</license>

  <buildtool_depend>catkin</buildtool_depend>
  <build_depend>message_generation</build_depend>
  <exec_depend>message_runtime</exec_depend>
  <depend>std_msgs</depend>
</package>
