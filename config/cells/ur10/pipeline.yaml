# The motion-planning pipeline of the UR10 cell (the second paper's heuristics), read by the
# planning server's plan_and_move action; ~reload_pipeline re-reads it while the server runs.
# NPC requests skip the PointCloud* heuristics; WPC requests run them all.
pipeline:
  - PointCloudRetrieval: {topic: /sim_camera/points, timeout: 3.0}
  - PointCloudDownsamplingFilter: {leaf_size: 0.02}   # the OctoMap's resolution: finer buys nothing
  - PointCloudClusterFilter: {tolerance: 0.03, min_points: 10}   # strays that no surface explains go
  - PointCloudOctomap: {max_range: 3.5, self_padding: 0.03, clear: true}
  - Planning: {planning_time: 5.0, num_planning_attempts: 1}
  - SimplePathConverter: {parameter: ~last_trajectory}
  - MoveRobot: {}
# Named moves, as in the paper: the pose Goal [x, y, z, qx, qy, qz, qw] of ToolFrameIdTF in
# BaseFrameIdTF; any pair of frames is converted to the group's base_link and gripper_tcp.
moves:
  scan: {BaseFrameIdTF: world, ToolFrameIdTF: gripper_tcp, Goal: [0.55, 0.45, 1.15, 1.0, 0.0, 0.0, 0.0]}
  goal: {BaseFrameIdTF: world, ToolFrameIdTF: gripper_tcp, Goal: [0.55, -0.45, 1.15, 1.0, 0.0, 0.0, 0.0]}
  home_tool0: {BaseFrameIdTF: base_link, ToolFrameIdTF: tool0, Goal: [0.0, 0.4, 0.6, 0.0, 0.7071068, 0.7071068, 0.0]}
