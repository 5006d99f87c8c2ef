RobotState state
ObjectColor[] highlight_links
bool hide
