# Slots used interchangeably.
string name
Slot[] slots
