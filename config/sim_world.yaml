# sim_world node (schema, defaults and ranges: src/sim_world/sim_world/params.py).
sim_world:
  ros__parameters:
    scenario: experiment_arena        # a name under config/scenarios/ or a path
    drive: joint_commands             # joint_commands (full chain) | cmd_vel (planner-only)
    step_s: 0.05                      # sim time step (the lidar and UWB extrapolate between steps)
    real_time_factor: 0.0             # 0 = as fast as the graph keeps up (lockstep); e.g. 1.0 = wall time
    lockstep: true                    # hold the clock while the planner has not stepped (and a command followed) for a period
    control_period_s: 0.1
    lockstep_timeout_s: 2.0           # wall s to wait at a tick for a command or a sensor sample
    # Sensors the lockstep also waits for (a sample older than lockstep_sensor_max_age_s holds the clock).
    lockstep_sensor_topics: ["/scan", "/uwb/tag0/ranges"]
    lockstep_sensor_max_age_s: 0.2    # >= the longest sensor period (lidar 6 Hz: 0.167 s)
    command_timeout_s: 0.5            # a silent drive input stops the robot after this (sim s)
    stop_on_collision: true
    shutdown_on_episode_end: false
    summary_path: ""
    goal_publish_rate_hz: 10.0
    obstacles_publish_rate_hz: 10.0
    # Cell size of the site map on /map (static obstacles, as map_server would serve them). [min 0.02, max 1.0]
    map_resolution_m: 0.1
    odom_linear_slip_ratio: 0.02
    odom_angular_slip_ratio: 0.02
    odom_yaw_rate_bias_radps: 0.0005
    seed: 0
