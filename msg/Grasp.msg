# A grasping location and the tool that grasps there (II-A2).
string tool_name
Location location
