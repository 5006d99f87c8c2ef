# A place objects are released at (II-A5): slot_size < 0 infinite, 1 single, > 1 capacity.
string name
int32 slot_size
Location location
string support                          # the link or scene object objects are released onto
string[] objects                        # in lists: the objects in it now
int32 placed                            # in lists: how many were placed in it since the last reset
