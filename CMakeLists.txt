cmake_minimum_required(VERSION 3.0.2)
project(manipulation_framework)

find_package(catkin REQUIRED COMPONENTS
  message_generation
  std_msgs
  geometry_msgs
  sensor_msgs
  trajectory_msgs
  shape_msgs
  visualization_msgs
  actionlib_msgs
)

catkin_python_setup()

add_message_files(FILES
  ErrorCodes.msg
  JointPositions.msg
  Location.msg
  Grasp.msg
  Object.msg
  Box.msg
  Slot.msg
  SlotsGroup.msg
  CollisionObject.msg
  LocationIk.msg
  ActionOutcome.msg
)

add_service_files(FILES
  GetPositionFK.srv
  GetPositionIK.srv
  AddLocations.srv
  RemoveLocations.srv
  ListLocations.srv
  GetLocationIk.srv
  AddCollisionObjects.srv
  RemoveCollisionObjects.srv
  MoveCollisionObject.srv
  ListCollisionObjects.srv
  AttachObject.srv
  DetachObject.srv
  GetScene.srv
  Plan.srv
  ToolCommand.srv
  SetFault.srv
  AddBoxes.srv
  AddObjects.srv
  AddSlotsGroups.srv
  AddSlots.srv
  RemoveNames.srv
  ListBoxes.srv
  ListObjects.srv
  ListSlotsGroups.srv
  ReconcileWorldModel.srv
  GetSimWorld.srv
)

add_action_files(FILES
  RunSkill.action
  PickObjects.action
  PlaceObjects.action
  GoTo.action
  ExecuteAction.action
  PlanAndMove.action
)

generate_messages(DEPENDENCIES std_msgs geometry_msgs sensor_msgs trajectory_msgs shape_msgs actionlib_msgs)

catkin_package(CATKIN_DEPENDS message_runtime std_msgs geometry_msgs sensor_msgs trajectory_msgs shape_msgs
  visualization_msgs actionlib_msgs)

catkin_install_python(PROGRAMS
  scripts/kinematics_server
  scripts/kinematics_demo
  scripts/planning_server
  scripts/cell_urdf
  scripts/sim_cell
  scripts/configuration_manager
  scripts/skills_demo
  scripts/run_mission
  scripts/make_cell
  DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION}
)

install(DIRECTORY launch config DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})

if(CATKIN_ENABLE_TESTING)
  find_package(rostest REQUIRED)
  add_rostest(test/ros/kinematics.test)
  add_rostest(test/ros/planning_server.test)
endif()
