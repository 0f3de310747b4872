# iapf_planner node parameters (ROS 2 params file). Declarations, defaults, ranges and rules:
# src/iapf_planner/iapf_planner/params.py. The robot.* parameters come from the robot description
# (config/robots/<robot>.yaml, given to every node); the parameters shown commented out are derived from it
# (src/iapf_planner/README.md, 'Parameters from the robot'): uncomment one to set it explicitly.
# Table 1 of Tang et al. (Sensors 2024) gives rho0_m, k_*, d0_m, n, R0_m, S_m, robot.radius_m,
# robot_speed_mps, delta_f and delta_p_m; profile 'paper' (config/profiles/paper.yaml) pins them. A value set
# here wins over the profile, so the parameters the profile pins are shown commented out as well (with the
# profile's value): -p profile:=paper then gives the paper's configuration with this file.
iapf_planner:
  ros__parameters:
    # Where the defaults come from: 'robot' = derived from the robot description (README, 'Parameters from the
    # robot'), 'paper' = Table 1 and the paper's constant V_rob (config/profiles/paper.yaml). Values set explicitly
    # win over both. [one of robot|paper]
    profile: "robot"
    # Planner: 'apf' = classic APF (Eqs 1-8), 'iapf' = improved APF (Eqs 9-12, 17, 19-26 and the symmetric dynamic
    # virtual target). [one of apf|iapf]
    algorithm: "iapf"
    # Planner step period (the paper's sampling time). [min 0.01, max 1]
    control_period_s: 0.1
    # Minimum safe collision distance S: radius of the safety circle for the virtual target tangents, and the
    # clearance that releases the virtual target (Table 1). [min 0.01, max 20] Derived: 2 x robot.radius_m.
    # Profile 'paper': 1.0.
    # S_m: 1.0
    # Influence range rho0 of an obstacle's repulsive field (Table 1). [min 0.02, max 40] Derived: 2 x S_m.
    # Profile 'paper': 2.0.
    # rho0_m: 2.0
    # Detection range R0: only obstacles closer than this are considered (Step 1 of Section 4.3, Table 1). [min
    # 0.03, max 50] Derived: 1.25 x rho0_m.
    # Profile 'paper': 2.5.
    # R0_m: 2.5
    # Goal distance d0 beyond which the IAPF attraction has constant magnitude (Eqs 9-10, Table 1). [min 0.01, max
    # 100] Derived: rho0_m.
    # Profile 'paper': 2.0.
    # d0_m: 2.0
    # Attractive gain on position k_ax (Table 1). [min 0, max 1e+06]
    # Profile 'paper': 200.0.
    # k_ax: 200.0
    # Attractive gain on relative velocity to a moving goal k_av (Table 1). [min 0, max 1e+06] Derived: 200 x (S_m /
    # 1 m)^1.
    # Profile 'paper': 200.0.
    # k_av: 200.0
    # Attractive gain on relative acceleration to a moving goal k_aa (Table 1). [min 0, max 1e+06] Derived: 200 x
    # (S_m / 1 m)^1.
    # Profile 'paper': 200.0.
    # k_aa: 200.0
    # Repulsive gain on position k_rx (Table 1). [min 0, max 1e+07] Derived: 1000 x (S_m / 1 m)^4.
    # Profile 'paper': 1000.0.
    # k_rx: 1000.0
    # Repulsive gain on the approach speed of a moving obstacle k_rv (Table 1). [min 0, max 1e+07] Derived: 1000 x
    # (S_m / 1 m)^1.
    # Profile 'paper': 1000.0.
    # k_rv: 1000.0
    # Repulsive gain on the approach acceleration of a moving obstacle k_ra (Table 1). [min 0, max 1e+07] Derived:
    # 1000 x (S_m / 1 m)^1.
    # Profile 'paper': 1000.0.
    # k_ra: 1000.0
    # Exponent n of the goal-distance factor rho_g^n of the IAPF repulsion (Eq 11, Table 1). [min 0, max 10]
    # Profile 'paper': 2.0.
    # n: 2.0
    # Goal-distance factor of the IAPF repulsion: 'power' = the paper's rho_g^n (Eq 11), 'saturated' = (min(rho_g,
    # d0)/d0)^n (classic repulsion beyond d0, vanishing at the goal). [one of power|saturated]
    distance_factor: "saturated"
    # Narrow passages (threat.py): an obstacle beside the path to the attraction target, farther from it than the
    # passage allows (at most S), repels only sideways; an obstacle on the path repels in full. Off = Eq 12 summed
    # over every obstacle (the paper).
    # Profile 'paper': false.
    # threat_weighting: true
    # Linear speed: 'constant' = the paper's V_rob along the resultant force (times cos of the heading error);
    # 'regulated' = up to robot_speed_mps, slowed by obstacle proximity, curvature and the goal approach (Nav2
    # regulated pure pursuit). [one of constant|regulated]
    # Profile 'paper': "constant".
    # speed_mode: "regulated"
    # Robot speed V_rob (Table 1): the speed along the resultant force ('constant'), or the cruise speed the
    # regulation starts from ('regulated'). [min 0.01, max 20] Derived: robot.max_speed_mps.
    # Profile 'paper': 0.2.
    # robot_speed_mps: 1.0
    # Regulated speed: floor of the proximity, curvature and approach regulation (the collision monitor's stopping
    # bound still applies). [min 0, max 20] Derived: 0.1 x robot_speed_mps.
    # min_regulated_speed_mps: 0.1
    # Regulated speed: body clearance (surface distance minus the radius) below which the speed falls in proportion
    # to it. [min 0, max 20] Derived: 0.5 x S_m.
    # proximity_slowdown_m: 0.5
    # Regulated speed: curvature limit, v * |omega| at most this. [min 0.01, max 50] Derived: robot.max_accel_mps2.
    # max_lateral_accel_mps2: 1.0
    # Regulated speed: near the goal the speed allows stopping at it at this deceleration, v <= sqrt(2 a d_goal).
    # [min 0.01, max 50] Derived: 0.5 x robot.max_decel_mps2.
    # goal_approach_decel_mps2: 0.5
    # Eq 17 force threshold, relative: local minimum when |F_att + F_rep| <= delta_f * |F_att| (Table 1). [min 0,
    # max 1]
    # Profile 'paper': 0.02.
    # delta_f: 0.02
    # Eq 17 position threshold: local minimum when |P_i - P_(i-2)| <= delta_p (Table 1). [min 0, max 1]
    # Profile 'paper': 0.01.
    # delta_p_m: 0.01
    # Window (in moving control periods) of the added no-progress test of Eq 17 that catches oscillations longer
    # than two periods. [min 3, max 1000]
    local_minimum_window_steps: 30
    # No-progress test: local minimum when the net displacement over the window is below this fraction of the
    # distance V_rob could cover. [min 0, max 1]
    local_minimum_progress_ratio: 0.25
    # Goal reached when the fused robot centre is this close to the goal (leave room inside a mission's tolerance
    # for the pose error: ~0.1-0.25 m under UWB NLOS). [min 0.01, max 5] Derived: 0.1 x S_m.
    # Profile 'paper': 0.1.
    # goal_tolerance_m: 0.1
    # Goal speed above which the goal counts as moving (|V_g| != 0 in Eq 22). [min 0, max 5]
    goal_moving_speed_mps: 0.02
    # Obstacle speed above which an obstacle counts as moving (|V_obs| != 0 in Eq 26). [min 0, max 5]
    obstacle_moving_speed_mps: 0.05
    # Voxel size grouping raw obstacle points into obstacles, so the repulsion does not grow with scan density. [min
    # 0.01, max 5] Derived: 0.5 x S_m.
    # Profile 'paper': 0.5.
    # obstacle_resolution_m: 0.5
    # Proportional gain from heading error (rad) to turn rate (rad/s). [min 0.01, max 50]
    heading_gain: 2.0
    # Heading error above which the robot turns in place (v = 0). [min 0.05, max 3.14159]
    turn_in_place_rad: 1.0
    # Turn-rate limit of the commanded twist. [min 0.01, max 50] Derived: robot.max_turn_rate_radps.
    # Profile 'paper': 1.5.
    # max_turn_rate_radps: 2.0
    # Linear acceleration limit of the commanded twist. [min 0.01, max 50] Derived: robot.max_accel_mps2.
    # Profile 'paper': 1.0.
    # max_linear_accel_mps2: 1.0
    # Linear deceleration limit of the commanded twist (braking). [min 0.01, max 50] Derived: robot.max_decel_mps2.
    # Profile 'paper': 1.0.
    # max_linear_decel_mps2: 1.0
    # Angular acceleration limit of the commanded twist. [min 0.01, max 500] Derived:
    # robot.max_angular_accel_radps2.
    # Profile 'paper': 6.0.
    # max_angular_accel_radps2: 4.0
    # Tracker: points closer than this belong to one cluster. [min 0.01, max 5]
    tracker_cluster_distance_m: 0.3
    # Tracker: largest centroid jump accepted between two scans. [min 0.01, max 10]
    tracker_gate_m: 0.5
    # Tracker: exponential smoothing weight of the newest finite difference (1 = no smoothing). [min 0.01, max 1]
    tracker_smoothing: 0.5
    # Tracker: clusters wider than this are walls, kept static. [min 0.05, max 20]
    tracker_max_extent_m: 1.2
    # Tracker: a cluster moves only once its centroid went one way over this many scans (0 = every matched cluster
    # reports its velocity); static clusters whose visible part changes otherwise read as moving in clutter. [min 0,
    # max 100]
    # Profile 'paper': 0.
    # tracker_confirm_scans: 4
    # Tracker confirmation: net speed over the window at least this. [min 0, max 10]
    tracker_confirm_speed_mps: 0.1
    # Tracker confirmation: net displacement over the window at least this fraction of the path of the centroid.
    # [min 0, max 1]
    tracker_confirm_straightness: 0.6
    # Tracker confirmation: a point lies in space a scan saw free when it is short of that scan's returns in its
    # bearing by more than this (plus tracker_free_tolerance_per_m per metre of range). [min 0, max 1]
    tracker_free_tolerance_m: 0.05
    # Tracker confirmation: growth of the free-space tolerance with range (range noise grows with it). [min 0, max
    # 0.5]
    tracker_free_tolerance_per_m: 0.02
    # Tracker confirmation: a cluster moves only when at least this fraction of its points lies in space the scan at
    # the window's start saw free, or of the old points around it in space the newest scan sees free; occlusion in
    # clutter moves a static cluster's visible part, hence its centroid, but leaves no such evidence. [min 0, max 1]
    tracker_free_fraction: 0.2
    # Frame the tracker differences the scan points in: 'odom' (wheel odometry: drifts slowly, never jumps) or 'map'
    # (the fused pose, which every UWB fix corrects: static clusters then seem to move). [one of odom|map]
    # Profile 'paper': "map".
    # tracking_frame: "odom"
    # Points within this distance of the UWB Tag1 take the tag's velocity and acceleration. [min 0.01, max 5]
    tag_radius_m: 0.5
    # Laser mount in base_link: x (the lidar_sim mount_x_m). [min -5, max 5]
    laser_x_m: 0.0
    # Laser mount in base_link: y. [min -5, max 5]
    laser_y_m: 0.0
    # Laser mount in base_link: yaw. [min -3.14159, max 3.14159]
    laser_yaw_rad: 0.0
    # Watchdog: a scan older than this (sim time) stops the robot. [min 0.01, max 10]
    scan_timeout_s: 0.5
    # Watchdog: a UWB Tag0 fix older than this stops the robot. [min 0.01, max 10]
    pose_timeout_s: 0.5
    # Watchdog: odometry older than this stops the robot. [min 0.01, max 10]
    odom_timeout_s: 0.5
    # Pose fusion: rate at which wheel odometry may drift from the UWB frame (process noise of the map->odom
    # offset). [min 0.0001, max 1]
    odom_drift_mps: 0.02
    # Pose fusion: rate at which the odometry heading may drift (yaw-rate bias, slip in turns); process noise of the
    # map->odom rotation. [min 1e-05, max 1]
    odom_heading_drift_radps: 0.005
    # Time constant smoothing the goal's and Tag1's velocity and acceleration estimates and the robot's
    # acceleration. [min 0, max 10]
    motion_smoothing_s: 0.3
    # Safety: a scan with more than this fraction of NaN beams (REP-117: invalid measurement) is rejected and holds
    # the robot until a valid scan. [min 0, max 1]
    scan_max_invalid_ratio: 0.5
    # Safety: stop/slowdown zones and the stopping bound on the raw scan after the planner's twist (Nav2
    # collision_monitor semantics).
    collision_monitor_enabled: true
    # Collision monitor: stop zone radius = robot.radius_m + this; v = 0 (turning in place allowed) while the zone
    # holds zone_min_points raw scan points. Also the margin kept by the stopping bound. [min 0, max 2] Derived: 0.1
    # x S_m.
    # Profile 'paper': 0.1.
    # stop_zone_margin_m: 0.1
    # Collision monitor: slowdown zone radius = robot.radius_m + this; v scaled by slowdown_ratio while the zone
    # holds zone_min_points points. [min 0, max 5] Derived: 0.3 x S_m.
    # Profile 'paper': 0.3.
    # slowdown_zone_margin_m: 0.3
    # Collision monitor: speed factor inside the slowdown zone. [min 0, max 1]
    slowdown_ratio: 0.5
    # Collision monitor: the zones are sectors this wide either side of the direction of travel (pi/2: the half disc
    # ahead, or behind when backing). [min 0.1, max 3.14159]
    zone_half_angle_rad: 1.5707963267948966
    # Collision monitor and goal check: points needed to activate a zone or to call the goal occupied. [min 1, max
    # 1000]
    zone_min_points: 3
    # Collision monitor: never drive faster than the robot can stop (at robot.max_decel_mps2, after
    # stopping_reaction_time_s) within the free distance ahead along the commanded arc.
    # Profile 'paper': false.
    # stopping_bound_enabled: true
    # Stopping bound: time from an obstacle's appearance to the start of braking (scan age + one control period).
    # [min 0, max 5]
    stopping_reaction_time_s: 0.3
    # Eqs 23-26's moving-obstacle repulsion: 'approach' = a push away along the line from the obstacle, in
    # proportion to the approach speed and acceleration; 'miss' = a push along the miss direction, sideways to the
    # relative velocity, for obstacles on a course closer than S within evasion_horizon_s (fields.py, README 'Moving
    # obstacles'). [one of approach|miss]
    # Profile 'paper': "approach".
    # moving_obstacle_term: "miss"
    # Safety: when the commanded twist would meet a moving obstacle (tracked or Tag1 scan points moving on at their
    # velocity) within evasion_takeover_s, take the closest motion primitive that does not within evasion_horizon_s,
    # so the robot never stops in a moving obstacle's lane (evasion.py).
    # Profile 'paper': false.
    # evasion_enabled: true
    # Evasion: top speed of the evasion's motion primitives, at most robot.max_speed_mps: an evasion is a safety
    # manoeuvre, and a robot held to its cruise speed cannot leave the lane of a faster walker (README 'Moving
    # obstacles'). [min 0.01, max 20] Derived: robot.max_speed_mps.
    # evasion_max_speed_mps: 1.0
    # Evasion: prediction horizon of the time to collision. [min 0.2, max 20]
    evasion_horizon_s: 5.0
    # Evasion: the evasion takes over from the planner only when the commanded twist meets a moving obstacle within
    # this time; its escapes are still rolled out over evasion_horizon_s (README 'Moving obstacles: the takeover
    # time'). [min 0.1, max 20]
    evasion_takeover_s: 3.0
    # Evasion: clearance kept from a moving obstacle's predicted points, beyond the body radius. [min 0, max 5]
    # Derived: 0.2 x S_m.
    # evasion_margin_m: 0.2
    # Evasion: the predicted obstacle grows by this much per second of prediction (the error of a tracked or Tag1
    # velocity). [min 0, max 5]
    evasion_velocity_uncertainty_mps: 0.2
    # Evasion: scan points faster than this count as moving (above the tracker's noise on static clusters). [min 0,
    # max 5]
    evasion_moving_speed_mps: 0.15
    # Safety: no-progress detection, bounded recoveries, then failure (Nav2 progress checker semantics).
    progress_checker_enabled: true
    # Progress checker: distance the robot must move from its baseline within movement_time_allowance_s. [min 0.01,
    # max 10] Derived: 0.5 x S_m.
    # Profile 'paper': 0.5.
    # required_movement_radius_m: 0.5
    # Progress checker: time allowed to move required_movement_radius_m before the robot counts as stuck. [min 0.5,
    # max 600]
    movement_time_allowance_s: 30.0
    # Unreachable-goal check: how much closer than its best distance the robot must come to a goal (that stays
    # within this of where it was) within approach_time_allowance_s. [min 0.01, max 10] Derived: 0.5 x S_m.
    # Profile 'paper': 0.5.
    # required_approach_m: 0.5
    # Unreachable-goal check: time allowed for an approach of required_approach_m before the goal fails as
    # unreachable (a robot circling a walled-in goal keeps moving, so the movement check alone never fails it). [min
    # 1, max 3600]
    approach_time_allowance_s: 150.0
    # Recoveries (back off, planner reset) tried for one goal before it fails and the robot stops. [min 0, max 100]
    max_recoveries: 3
    # Recovery: distance driven straight backward when the rear sector is clear (0 = planner reset only). [min 0,
    # max 2] Derived: 0.3 x S_m.
    # Profile 'paper': 0.3.
    # backoff_distance_m: 0.3
    # Recovery: backward speed. [min 0.01, max 1]
    backoff_speed_mps: 0.1
    guidance:
      # Global guidance (Section 7's IAPF + A* hybrid): attract the IAPF to a carrot on a global path over an
      # occupancy grid of the scans when the goal is out of clear sight. Off = the paper's IAPF alone.
      enabled: false
      # Seed the guidance grid with the site map on /map (nav_msgs/OccupancyGrid, as Nav2's static layer) when one
      # arrives; the scans keep updating it. Off = the grid is built from the scans alone, unknown space optimistic.
      use_map: false
      # Occupancy grid: x of its lower-left corner in map. [min -10000, max 10000]
      grid_origin_x_m: -5.0
      # Occupancy grid: y of its lower-left corner in map. [min -10000, max 10000]
      grid_origin_y_m: -5.0
      # Occupancy grid: extent along x. [min 1, max 500]
      grid_width_m: 30.0
      # Occupancy grid: extent along y. [min 1, max 500]
      grid_height_m: 35.0
      # Occupancy grid: cell size. [min 0.02, max 1] Derived: 0.1 x S_m.
      # Profile 'paper': 0.1.
      # grid_resolution_m: 0.1
      # Log-odds added to the cell of a lidar return. [min 0.01, max 10]
      grid_log_odds_hit: 0.85
      # Log-odds added to each cell a beam crosses before its return. [min -10, max -0.01]
      grid_log_odds_miss: -0.4
      # Lower clamp of the log-odds (bounds how long a freed cell takes to read occupied again). [min -20, max -0.01]
      grid_log_odds_min: -2.0
      # Upper clamp of the log-odds (bounds how long a moving obstacle's trace takes to clear). [min 0.01, max 20]
      grid_log_odds_max: 3.5
      # A cell is occupied above this log-odds. [min 0.01, max 20]
      grid_occupied_log_odds: 0.6
      # Extra cost factor of a cell at the robot radius from an obstacle, falling linearly to 0 at robot radius + S_m.
      # [min 0, max 100]
      clearance_penalty: 10.0
      # Extra cost factor of an unknown cell (unknown space is traversable, a little dearer than known free space).
      # [min 0, max 100]
      unknown_penalty: 0.2
      # Carrot distance along the global path ahead of the robot's nearest path point. [min 0.05, max 20] Derived: 2 x
      # S_m.
      # Profile 'paper': 2.0.
      # lookahead_m: 2.0
      # Replan at least this often. [min 0.1, max 60]
      replan_period_s: 2.0
      # No event-triggered replan (path blocked, goal moved, robot off the path) sooner than this after the previous
      # one. [min 0, max 60]
      min_replan_interval_s: 0.5
      # Replan when the goal moved this far from the planned one. [min 0.01, max 100] Derived: 0.5 x S_m.
      # Profile 'paper': 0.5.
      # goal_shift_m: 0.5
      # Replan when the robot is this far from the path. [min 0.05, max 100] Derived: 1.5 x S_m.
      # Profile 'paper': 1.5.
      # path_deviation_m: 1.5
      # A start or goal in a lethal cell is moved to the nearest free cell within this distance. [min 0, max 10]
      # Derived: 0.6 x S_m.
      # Profile 'paper': 0.6.
      # snap_distance_m: 0.6
