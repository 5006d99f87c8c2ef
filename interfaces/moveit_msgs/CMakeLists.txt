cmake_minimum_required(VERSION 3.0.2)
project(moveit_msgs)

# Interface only: messages, services and actions, no code.
find_package(catkin REQUIRED COMPONENTS
  actionlib_msgs geometry_msgs message_generation object_recognition_msgs octomap_msgs sensor_msgs shape_msgs std_msgs trajectory_msgs)

add_message_files(DIRECTORY msg FILES
  AllowedCollisionEntry.msg
  AllowedCollisionMatrix.msg
  AttachedCollisionObject.msg
  BoundingVolume.msg
  CartesianPoint.msg
  CartesianTrajectory.msg
  CartesianTrajectoryPoint.msg
  CollisionObject.msg
  ConstraintEvalResult.msg
  Constraints.msg
  ContactInformation.msg
  CostSource.msg
  DisplayRobotState.msg
  DisplayTrajectory.msg
  GenericTrajectory.msg
  Grasp.msg
  GripperTranslation.msg
  JointConstraint.msg
  LinkPadding.msg
  LinkScale.msg
  MotionPlanRequest.msg
  MotionPlanResponse.msg
  MoveItErrorCodes.msg
  ObjectColor.msg
  OrientationConstraint.msg
  PlaceLocation.msg
  PlannerInterfaceDescription.msg
  PlanningOptions.msg
  PlanningScene.msg
  PlanningSceneComponents.msg
  PlanningSceneWorld.msg
  PositionConstraint.msg
  PositionIKRequest.msg
  RobotState.msg
  RobotTrajectory.msg
  TrajectoryConstraints.msg
  VisibilityConstraint.msg
  WorkspaceParameters.msg
)

add_service_files(DIRECTORY srv FILES
  ApplyPlanningScene.srv
  GetCartesianPath.srv
  GetMotionPlan.srv
  GetPlanningScene.srv
  GetPositionFK.srv
  GetPositionIK.srv
  GetStateValidity.srv
  QueryPlannerInterfaces.srv
)

add_action_files(DIRECTORY action FILES
  ExecuteTrajectory.action
  MoveGroup.action
  Pickup.action
  Place.action
)

generate_messages(DEPENDENCIES actionlib_msgs geometry_msgs object_recognition_msgs octomap_msgs sensor_msgs shape_msgs std_msgs trajectory_msgs)

catkin_package(CATKIN_DEPENDS actionlib_msgs geometry_msgs message_runtime object_recognition_msgs octomap_msgs sensor_msgs shape_msgs std_msgs trajectory_msgs)
