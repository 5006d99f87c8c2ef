# Locations and scene objects the planning server loads at start (see README, "World YAML").
locations: []
scene_objects: []
