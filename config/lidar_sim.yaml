# Simulated Delta-1A 2D lidar (uwb_lidar_sim.lidar_node); defaults and ranges in uwb_lidar_sim/params.py.
lidar_sim:
  ros__parameters:
    use_sim_time: true
    scenario: ""                       # empty: the world sim_world runs (/sim/scenario)
    rate_hz: 6.0
    beam_count: 360
    range_min_m: 0.15
    range_max_m: 5.0
    range_noise_fraction: 0.01
    mount_x_m: 0.0
    mount_y_m: 0.0
    mount_yaw_rad: 0.0
    frame_id: laser
    seed: 0
