# Locations and scene objects of the two-arm cell loaded at start: add your own.
locations: []
scene_objects: []
