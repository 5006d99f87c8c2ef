# The cached IK of one location for one group: row k of approach and leave pairs with row k of pose.
string location
string group
string[] joint_names
JointPositions[] pose
JointPositions[] approach
JointPositions[] leave
float64[] costs
