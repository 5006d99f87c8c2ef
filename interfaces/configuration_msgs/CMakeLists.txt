cmake_minimum_required(VERSION 3.0.2)
project(configuration_msgs)

# Interface only: messages and services, no code.
find_package(catkin REQUIRED COMPONENTS message_generation std_msgs)

add_message_files(DIRECTORY msg FILES
  ConfigurationComponent.msg
)

add_service_files(DIRECTORY srv FILES
  ListConfigurations.srv
  StartConfiguration.srv
  StopConfiguration.srv
  UpdateConfigurations.srv
)

generate_messages(DEPENDENCIES std_msgs)

catkin_package(CATKIN_DEPENDS message_runtime std_msgs)
