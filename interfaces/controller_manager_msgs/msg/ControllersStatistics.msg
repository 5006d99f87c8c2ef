# Statistics of every controller of a controller manager.
Header header
ControllerStatistics[] controller
