# One joint configuration, in the joint order given beside it.
float64[] positions
