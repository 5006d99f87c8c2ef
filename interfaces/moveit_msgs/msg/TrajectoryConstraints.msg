moveit_msgs/Constraints[] constraints
