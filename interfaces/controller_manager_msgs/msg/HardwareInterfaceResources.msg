# The resources a controller claims from one hardware interface.
string hardware_interface
string[] resources
