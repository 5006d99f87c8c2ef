"""Planning scene: world objects, OctoMap, attached objects, allowed collisions; cloned per plan."""
