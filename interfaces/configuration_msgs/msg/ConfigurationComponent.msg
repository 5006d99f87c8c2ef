# One configuration: a named set of hardware interfaces and controllers, and its state.
string name
string state
string type
string[] hardware_interfaces
string[] controllers
bool hidden
