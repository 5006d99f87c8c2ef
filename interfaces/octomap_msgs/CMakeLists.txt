cmake_minimum_required(VERSION 3.0.2)
project(octomap_msgs)

# Interface only: messages, services and actions, no code.
find_package(catkin REQUIRED COMPONENTS
  geometry_msgs message_generation std_msgs)

add_message_files(DIRECTORY msg FILES
  Octomap.msg
  OctomapWithPose.msg
)

generate_messages(DEPENDENCIES geometry_msgs std_msgs)

catkin_package(CATKIN_DEPENDS geometry_msgs message_runtime std_msgs)
