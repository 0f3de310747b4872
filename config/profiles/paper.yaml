# Planner profile 'paper' (-p profile:=paper, evaluate --profile paper): Table 1 of Tang et al. (Sensors 2024)
# and the paper's motion model, pinned instead of derived from the robot description. With the wheel-foot robot
# (config/robots/wheel_foot.yaml) it gives the results of docs/results.md's paper tables. Values set explicitly
# (a later params file, -p) still win.
iapf_planner:
  ros__parameters:
    # Table 1
    S_m: 1.0
    rho0_m: 2.0
    R0_m: 2.5
    d0_m: 2.0
    k_ax: 200.0
    k_av: 200.0
    k_aa: 200.0
    k_rx: 1000.0
    k_rv: 1000.0
    k_ra: 1000.0
    n: 2.0
    delta_f: 0.02
    delta_p_m: 0.01
    # "The robot moves at V_rob along the resultant force" (Table 1: 0.2 m/s; the arena scenarios set 0.5 m/s).
    speed_mode: "constant"
    threat_weighting: false
    robot_speed_mps: 0.2
    # This implementation's choices for the paper's robot, as fixed numbers.
    obstacle_resolution_m: 0.5
    goal_tolerance_m: 0.1
    max_turn_rate_radps: 1.5
    max_linear_accel_mps2: 1.0
    max_linear_decel_mps2: 1.0
    max_angular_accel_radps2: 6.0
    stop_zone_margin_m: 0.1
    slowdown_zone_margin_m: 0.3
    stopping_bound_enabled: false
    evasion_enabled: false
    moving_obstacle_term: "approach"
    tracking_frame: "map"
    tracker_confirm_scans: 0
    required_movement_radius_m: 0.5
    required_approach_m: 0.5
    backoff_distance_m: 0.3
    guidance:
      grid_resolution_m: 0.1
      lookahead_m: 2.0
      goal_shift_m: 0.5
      path_deviation_m: 1.5
      snap_distance_m: 0.6
