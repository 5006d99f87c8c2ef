# An object to manipulate, grasped at any of its grasping locations (II-A3).
string name
string type
Grasp[] grasping_locations              # location poses relative to the object (location.frame unused)
string frame_id                         # of pose; empty: the planning frame
geometry_msgs/Pose pose                 # where the object is
shape_msgs/SolidPrimitive[] primitives  # its geometry: box [x y z], sphere [r], cylinder [height radius]
geometry_msgs/Pose[] primitive_poses    # relative to pose
string place                            # in lists: "box 'a'", "slot 's'" or "the gripper"
