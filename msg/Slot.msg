# A place objects are released at (II-A5): slot_size < 0 infinite, 1 single, > 1 capacity.
string name
int32 slot_size
Location location
