# iapf_planner node parameters (ROS 2 params file). Defaults and ranges: src/iapf_planner/iapf_planner/params.py.
# Table 1 of Tang et al. (Sensors 2024) gives rho0_m, k_*, d0_m, n, R0_m, S_m, robot_radius_m,
# robot_speed_mps, delta_f and delta_p_m; the other values are choices of this implementation.
iapf_planner:
  ros__parameters:
    # Planner: 'apf' = classic APF (Eqs 1-8), 'iapf' = improved APF (Eqs 9-12, 17, 19-26 and the symmetric dynamic
    # virtual target). [one of apf|iapf]
    algorithm: "iapf"
    # Planner step period (the paper's sampling time). [min 0.01, max 1.0]
    control_period_s: 0.1
    # Influence range rho0 of an obstacle's repulsive field (Table 1). [min 0.1, max 20.0]
    rho0_m: 2.0
    # Attractive gain on position k_ax (Table 1). [min 0.0, max 1000000.0]
    k_ax: 200.0
    # Attractive gain on relative velocity to a moving goal k_av (Table 1). [min 0.0, max 1000000.0]
    k_av: 200.0
    # Attractive gain on relative acceleration to a moving goal k_aa (Table 1). [min 0.0, max 1000000.0]
    k_aa: 200.0
    # Repulsive gain on position k_rx (Table 1). [min 0.0, max 10000000.0]
    k_rx: 1000.0
    # Repulsive gain on the approach speed of a moving obstacle k_rv (Table 1). [min 0.0, max 10000000.0]
    k_rv: 1000.0
    # Repulsive gain on the approach acceleration of a moving obstacle k_ra (Table 1). [min 0.0, max 10000000.0]
    k_ra: 1000.0
    # Goal distance d0 beyond which the IAPF attraction has constant magnitude (Eqs 9-10, Table 1). [min 0.01, max
    # 100.0]
    d0_m: 2.0
    # Exponent n of the goal-distance factor rho_g^n of the IAPF repulsion (Eq 11, Table 1). [min 0.0, max 10.0]
    n: 2.0
    # Goal-distance factor of the IAPF repulsion: 'power' = the paper's rho_g^n (Eq 11), 'saturated' =
    # (min(rho_g, d0)/d0)^n (classic repulsion beyond d0, vanishing at the goal). [one of power|saturated]
    distance_factor: "saturated"
    # Detection range R0: only obstacles closer than this are considered (Step 1 of Section 4.3, Table 1). [min
    # 0.1, max 50.0]
    R0_m: 2.5
    # Minimum safe collision distance S: radius of the safety circle for the virtual target tangents, and the
    # clearance that releases the virtual target (Table 1). [min 0.01, max 20.0]
    S_m: 1.0
    # Robot body radius r (Table 1). [min 0.01, max 10.0]
    robot_radius_m: 0.5
    # Robot speed V_rob along the resultant force (Table 1). [min 0.01, max 5.0]
    robot_speed_mps: 0.2
    # Eq 17 force threshold, relative: local minimum when |F_att + F_rep| <= delta_f * |F_att| (Table 1). [min
    # 0.0, max 1.0]
    delta_f: 0.02
    # Eq 17 position threshold: local minimum when |P_i - P_(i-2)| <= delta_p (Table 1). [min 0.0, max 1.0]
    delta_p_m: 0.01
    # Window (in moving control periods) of the added no-progress test of Eq 17 that catches oscillations longer
    # than two periods. [min 3, max 1000]
    local_minimum_window_steps: 30
    # No-progress test: local minimum when the net displacement over the window is below this fraction of the
    # distance V_rob could cover. [min 0.0, max 1.0]
    local_minimum_progress_ratio: 0.25
    # Goal reached when the fused robot centre is this close to the goal. It must leave room inside a mission's
    # tolerance (0.3 m in the scenarios) for the pose error, ~0.1-0.25 m near walls under UWB NLOS bias.
    # [min 0.01, max 5.0]
    goal_tolerance_m: 0.1
    # Goal speed above which the goal counts as moving (|V_g| != 0 in Eq 22). [min 0.0, max 5.0]
    goal_moving_speed_mps: 0.02
    # Obstacle speed above which an obstacle counts as moving (|V_obs| != 0 in Eq 26). [min 0.0, max 5.0]
    obstacle_moving_speed_mps: 0.05
    # Voxel size grouping raw obstacle points into obstacles, so the repulsion does not grow with scan density.
    # [min 0.05, max 5.0]
    obstacle_resolution_m: 0.5
    # Proportional gain from heading error (rad) to turn rate (rad/s). [min 0.01, max 50.0]
    heading_gain: 2.0
    # Heading error above which the robot turns in place (v = 0). [min 0.05, max 3.141592653589793]
    turn_in_place_rad: 1.0
    # Turn-rate limit of the commanded twist. [min 0.01, max 20.0]
    max_turn_rate_radps: 1.5
    # Linear acceleration limit of the commanded twist. [min 0.01, max 50.0]
    max_linear_accel_mps2: 1.0
    # Angular acceleration limit of the commanded twist. [min 0.01, max 200.0]
    max_angular_accel_radps2: 6.0
    # Tracker: points closer than this belong to one cluster. [min 0.01, max 5.0]
    tracker_cluster_distance_m: 0.3
    # Tracker: largest centroid jump accepted between two scans. [min 0.01, max 10.0]
    tracker_gate_m: 0.5
    # Tracker: exponential smoothing weight of the newest finite difference (1 = no smoothing). [min 0.01, max
    # 1.0]
    tracker_smoothing: 0.5
    # Tracker: clusters wider than this are walls, kept static. [min 0.05, max 20.0]
    tracker_max_extent_m: 1.2
    # Points within this distance of the UWB Tag1 take the tag's velocity and acceleration. [min 0.01, max 5.0]
    tag_radius_m: 0.5
    # Laser mount in base_link (must match lidar_sim's mount_*; no tf2 here).
    laser_x_m: 0.0
    laser_y_m: 0.0
    laser_yaw_rad: 0.0
    # Watchdogs (sim time): stale scan / UWB Tag0 fix / odometry -> zero velocity until data returns. Odometry
    # comes every 0.05 s; 0.5 s tolerates a planner a few messages behind a sim running at full speed.
    scan_timeout_s: 0.5
    pose_timeout_s: 0.5
    odom_timeout_s: 0.5
    # Pose fusion (EKF on map->odom): rates at which wheel odometry may drift from the UWB frame in position and
    # in heading (process noise). [min 0.0001, max 1.0] and [min 1e-05, max 1.0]
    odom_drift_mps: 0.02
    odom_heading_drift_radps: 0.005
    # Time constant smoothing goal/Tag1 velocity and acceleration estimates. [min 0.0, max 10.0]
    motion_smoothing_s: 0.3
    # Safety layer (src/iapf_planner/README.md "Safety layer"). A scan with more than this fraction of NaN beams
    # is rejected and holds the robot. [min 0.0, max 1.0]
    scan_max_invalid_ratio: 0.5
    # Collision monitor on the raw scan (Nav2 collision_monitor stop/slowdown semantics), after the planner's twist.
    collision_monitor_enabled: true
    # Stop zone radius = robot_radius_m + this: v = 0, turning allowed. [min 0.0, max 2.0]
    stop_zone_margin_m: 0.1
    # Slowdown zone radius = robot_radius_m + this: v scaled by slowdown_ratio. [min 0.0, max 5.0]
    slowdown_zone_margin_m: 0.3
    # Speed factor inside the slowdown zone. [min 0.0, max 1.0]
    slowdown_ratio: 0.5
    # Zones are sectors this wide either side of the direction of travel. [min 0.1, max 3.141592653589793]
    zone_half_angle_rad: 1.5707963267948966
    # Raw points that activate a zone or mark the goal occupied. [min 1, max 1000]
    zone_min_points: 3
    # Progress checker (Nav2 SimpleProgressChecker semantics) with bounded recoveries.
    progress_checker_enabled: true
    # Distance to move within movement_time_allowance_s. [min 0.01, max 10.0]
    required_movement_radius_m: 0.5
    # [min 0.5, max 600.0]
    movement_time_allowance_s: 30.0
    # Unreachable goal: no approach of required_approach_m to a static goal within approach_time_allowance_s.
    # [min 0.01, max 10.0] and [min 1.0, max 3600.0]
    required_approach_m: 0.5
    approach_time_allowance_s: 150.0
    # Recoveries (back off, planner reset) before the goal fails and the robot stops. [min 0, max 100]
    max_recoveries: 3
    # Back-off distance when the rear is clear (0 = planner reset only). [min 0.0, max 2.0]
    backoff_distance_m: 0.3
    # [min 0.01, max 1.0]
    backoff_speed_mps: 0.1
    # Global guidance (IAPF + A*, src/iapf_planner/GUIDANCE.md): off = the paper's IAPF.
    # Global guidance (Section 7's IAPF + A* hybrid): attract the IAPF to a carrot on a global path over an
    # occupancy grid of the scans when the goal is out of clear sight. Off = the paper's IAPF alone.
    guidance_enabled: false
    # Seed the guidance grid with the site map on /map (nav_msgs/OccupancyGrid, as Nav2's static layer) when one
    # arrives; the scans keep updating it. Off = the grid is built from the scans alone, unknown space optimistic.
    guidance_use_map: false
    # Occupancy grid: x of its lower-left corner in map. [min -10000.0, max 10000.0]
    grid_origin_x_m: -5.0
    # Occupancy grid: y of its lower-left corner in map. [min -10000.0, max 10000.0]
    grid_origin_y_m: -5.0
    # Occupancy grid: extent along x. [min 1.0, max 500.0]
    grid_width_m: 30.0
    # Occupancy grid: extent along y. [min 1.0, max 500.0]
    grid_height_m: 35.0
    # Occupancy grid: cell size. [min 0.02, max 1.0]
    grid_resolution_m: 0.1
    # Log-odds added to the cell of a lidar return. [min 0.01, max 10.0]
    grid_log_odds_hit: 0.85
    # Log-odds added to each cell a beam crosses before its return. [min -10.0, max -0.01]
    grid_log_odds_miss: -0.4
    # Lower clamp of the log-odds (bounds how long a freed cell takes to read occupied again). [min -20.0, max
    # -0.01]
    grid_log_odds_min: -2.0
    # Upper clamp of the log-odds (bounds how long a moving obstacle's trace takes to clear). [min 0.01, max 20.0]
    grid_log_odds_max: 3.5
    # A cell is occupied above this log-odds. [min 0.01, max 20.0]
    grid_occupied_log_odds: 0.6
    # Extra cost factor of a cell at the robot radius from an obstacle, falling linearly to 0 at robot radius + S_m.
    # [min 0.0, max 100.0]
    guidance_clearance_penalty: 10.0
    # Extra cost factor of an unknown cell (unknown space is traversable, a little dearer than known free space).
    # [min 0.0, max 100.0]
    guidance_unknown_penalty: 0.2
    # Carrot distance along the global path ahead of the robot's nearest path point. [min 0.2, max 20.0]
    guidance_lookahead_m: 2.0
    # Replan at least this often. [min 0.1, max 60.0]
    guidance_replan_period_s: 2.0
    # No event-triggered replan (path blocked, goal moved, robot off the path) sooner than this after the previous
    # one. [min 0.0, max 60.0]
    guidance_min_replan_interval_s: 0.5
    # Replan when the goal moved this far from the planned one. [min 0.01, max 100.0]
    guidance_goal_shift_m: 0.5
    # Replan when the robot is this far from the path. [min 0.1, max 100.0]
    guidance_path_deviation_m: 1.5
    # A start or goal in a lethal cell is moved to the nearest free cell within this distance. [min 0.0, max 10.0]
    guidance_snap_distance_m: 0.6
