# A fixed depth camera over the UR10 cell, looking at the workspace (load into sim_cell/sim/camera).
frame: sim_camera_optical
parent_frame: world
pose: [1.3, 1.5, 1.9, -0.195768, -0.829288, 0.509406, 0.120254]
width: 320
height: 240
horizontal_fov: 1.2
max_range: 4.0
noise: 0.002
outliers: 0.01
rate: 2.0
topic: /sim_camera/points
