<?xml version="1.0"?>
<package format="2">
  <name>object_recognition_msgs</name>
  <version>0.4.2</version>
  <description>
    Interface-only build of the part of object_recognition_msgs (0.4.2) that moveit_msgs uses (ObjectType):
    upstream names and MD5 sums.
  </description>
  <maintainer email="dev@manipulation-framework.invalid">Manipulation framework team</maintainer>
  <license>BSD</license>

  <buildtool_depend>catkin</buildtool_depend>
  <build_depend>message_generation</build_depend>
  <exec_depend>message_runtime</exec_depend>
  <depend>std_msgs</depend>
</package>
