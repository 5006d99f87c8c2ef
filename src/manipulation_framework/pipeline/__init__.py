"""The second paper's motion-planning pipeline: heuristics from YAML, one request per motion."""
