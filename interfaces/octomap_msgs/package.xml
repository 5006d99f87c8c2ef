<?xml version="1.0"?>
<package format="2">
  <name>octomap_msgs</name>
  <version>0.3.5</version>
  <description>
    Interface-only build of octomap_msgs (0.3.5), the messages moveit_msgs uses: upstream names and MD5 sums.
  </description>
  <maintainer email="dev@manipulation-framework.invalid">Manipulation framework team</maintainer>
  <license>BSD</license>

  <buildtool_depend>catkin</buildtool_depend>
  <build_depend>message_generation</build_depend>
  <exec_depend>message_runtime</exec_depend>
  <depend>geometry_msgs</depend>
  <depend>std_msgs</depend>
</package>
