"""Motion planning: OMPL planners by name, shortcutting, time parameterisation, Cartesian moves."""
