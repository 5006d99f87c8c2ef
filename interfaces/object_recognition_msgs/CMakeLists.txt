cmake_minimum_required(VERSION 3.0.2)
project(object_recognition_msgs)

# Interface only: messages, services and actions, no code.
find_package(catkin REQUIRED COMPONENTS
  message_generation std_msgs)

add_message_files(DIRECTORY msg FILES
  ObjectType.msg
)

generate_messages(DEPENDENCIES std_msgs)

catkin_package(CATKIN_DEPENDS message_runtime std_msgs)
