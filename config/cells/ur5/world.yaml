# Locations and scene objects of the ur5 cell loaded at start (Made by make_cell from package://example-robot-data/robots/ur_description/urdf/ur5_robot.urdf): add your own.
locations: []
scene_objects: []
