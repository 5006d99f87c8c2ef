# An object to manipulate, grasped at any of its grasping locations (II-A3).
string name
string type
Grasp[] grasping_locations
