# A named pose in a frame, with approach and leave poses relative to it (first paper, II-A1).
string name
string frame
geometry_msgs/Pose pose
geometry_msgs/Pose approach_pose   # relative to pose; all-zero quaternion is invalid
geometry_msgs/Pose leave_pose      # relative to pose
