# The simulated world of the pipeline's perception test (the second paper's barrier): the crate the
# planning scene knows, and a barrier across the way from `scan` to `goal` that only the camera sees.
frame: world
objects:
- name: crate
  box: [0.2, 0.2, 0.3]
  pose: [0.7, 0.0, 0.95, 0, 0, 0, 1]
- name: barrier
  box: [0.7, 0.04, 0.6]
  pose: [0.55, 0.0, 1.1, 0, 0, 0, 1]
