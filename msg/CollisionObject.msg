# A world collision object: primitives and meshes posed relative to `pose` (in frame_id).
string id
string frame_id                       # empty: the planning frame
geometry_msgs/Pose pose
shape_msgs/SolidPrimitive[] primitives  # box [x y z], sphere [r], cylinder [height radius]
geometry_msgs/Pose[] primitive_poses
string[] mesh_files                   # package:// or file:// URIs (STL, OBJ, DAE)
geometry_msgs/Pose[] mesh_poses
