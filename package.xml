<?xml version="1.0"?>
<package format="3">
  <name>manipulation_framework</name>
  <version>0.1.0</version>
  <description>
    Action-and-skill manipulation framework: robot model and kinematics, planning scene,
    motion planning, locations, skills, actions and a heuristic perception pipeline.
  </description>
  <maintainer email="dev@manipulation-framework.invalid">Manipulation framework team</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>

  <build_depend>message_generation</build_depend>
  <build_export_depend>message_runtime</build_export_depend>
  <exec_depend>message_runtime</exec_depend>

  <depend>std_msgs</depend>
  <depend>geometry_msgs</depend>
  <depend>sensor_msgs</depend>
  <depend>trajectory_msgs</depend>
  <depend>shape_msgs</depend>
  <depend>visualization_msgs</depend>
  <depend>actionlib_msgs</depend>
  <exec_depend>actionlib</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>tf2_ros</exec_depend>

  <exec_depend>rospy</exec_depend>
  <exec_depend>python3-pykdl</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-lxml</exec_depend>
  <exec_depend>robot_state_publisher</exec_depend>
  <!-- Interface packages the cell's drivers speak; built from interfaces/ when the system lacks them. -->
  <exec_depend>control_msgs</exec_depend>
  <exec_depend>controller_manager_msgs</exec_depend>
  <exec_depend>configuration_msgs</exec_depend>
  <exec_depend>moveit_msgs</exec_depend>
  <exec_depend>octomap_msgs</exec_depend>
  <exec_depend>object_recognition_msgs</exec_depend>

  <test_depend>rostest</test_depend>
  <test_depend>python3-pytest</test_depend>
</package>
