# A container objects are picked from (II-A4).
string name
Object[] objects                        # in lists: the objects in it now (ignored when adding: use add_objects)
Location location                       # where it is (its shapes are relative to it)
shape_msgs/SolidPrimitive[] primitives  # its walls, if any (collision objects box/<name>)
geometry_msgs/Pose[] primitive_poses    # relative to location
string support                          # the link or scene object its objects rest on
