"""ROS glue: nodes, services and msg <-> model conversions (the only layer importing rospy)."""
