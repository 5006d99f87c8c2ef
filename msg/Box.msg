# A container objects are picked from (II-A4).
string name
Object[] objects
Location location
