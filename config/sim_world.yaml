# sim_world node (schema, defaults and ranges: src/sim_world/sim_world/params.py).
sim_world:
  ros__parameters:
    scenario: experiment_arena        # a name under config/scenarios/ or a path
    drive: joint_commands             # joint_commands (full chain) | cmd_vel (planner-only)
    step_s: 0.05                      # sim time step (the lidar and UWB sample on the step at or after each due instant)
    real_time_factor: 0.0             # 0 = as fast as the graph keeps up (lockstep); e.g. 1.0 = wall time
    lockstep: true                    # every step waits for the sensors' samples and the planner's step on them
    control_period_s: 0.1             # the planner's (steps at k * 0.1 s from t = 0)
    lockstep_timeout_s: 10.0          # wall s to wait at a step for a sensor's report or the planner's answer
    # Nodes the world waits for at t = 0 (drive cmd_vel: without hybrid_leg_kinematics).
    lockstep_start_nodes: [lidar_sim, uwb_sim, iapf_planner, hybrid_leg_kinematics]
    lockstep_step_topics: ["/scan"]   # the planner steps at once on each of these
    planner_failure_end_s: 1.0        # a failure in /iapf/status this long (sim s) ends the episode: goal_failed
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
