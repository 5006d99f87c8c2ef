# A loaded controller: its name, state (e.g. running, stopped), type and claimed resources.
string name
string state
string type
HardwareInterfaceResources[] claimed_resources
