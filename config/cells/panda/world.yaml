# Locations and scene objects of the panda cell loaded at start (Made by make_cell from package://example-robot-data/robots/panda_description/urdf/panda.urdf): add your own.
locations: []
scene_objects: []
