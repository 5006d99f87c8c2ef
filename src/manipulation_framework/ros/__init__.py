"""ROS glue: nodes, services and msg <-> model conversions (the only layer importing rospy)."""

import faulthandler

# a node that dies of a signal (a fault in compiled code) prints every thread's Python stack to its
# stderr (the roslaunch screen or log) before it goes: the one trace such a death leaves
faulthandler.enable()
