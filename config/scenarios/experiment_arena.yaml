# Paper Section 6 (Figures 20-26): the 15.5 m x 25 m outdoor arena. UWB anchors A (0, 0), B (15.5, 0) and
# C (0, 25) stand at three corners (their positions are uwb_sim parameters, config/uwb_sim.yaml); A is the
# map origin, AB the x axis, AC the y axis. The paper starts at (10, 0); the start here is (10, 0.8) so the
# 0.5 m robot body lies inside the arena. Speed 0.5 m/s and sampling time 0.1 s as in Section 6.3.
# Corridors between obstacle surfaces on the intended routes are >= 3 m: the planner sees lidar points with
# influence rho0 = 2 m and safety distance S = 1 m, so narrower gaps are effectively closed for it.
# Obstacles are grouped (cars, boxes, u_zone) so arena_variant_XX.yaml can replace one group at a time.
name: experiment_arena
description: >-
  Section 6 arena: a car across the start line (static avoidance), two more parked cars, commodity boxes,
  a pedestrian walking back and forth across the route at 0.3 m/s, and a U zone of plates and columns
  open toward the start with the goal (5, 21) behind it.
dt_s: 0.1
timeout_s: 300.0
planner_overrides:
  robot_speed_mps: 0.5
robot:
  start: [10.0, 0.8, 1.5707963]
world:
  bounds: {x_m: [0.0, 15.5], y_m: [0.0, 25.0]}
  static_obstacles:
    cars:
      - {type: box, center: [9.2, 5.5], size_m: [1.8, 4.5]}
      - {type: box, center: [2.2, 6.0], size_m: [1.8, 4.5]}
      - {type: box, center: [14.0, 11.0], size_m: [1.8, 4.5]}
    boxes:
      - {type: box, center: [5.0, 10.5], size_m: [1.0, 0.8]}
      - {type: box, center: [9.0, 14.5], size_m: [1.2, 1.2], yaw_rad: 0.3}
      - {type: box, center: [2.0, 14.0], size_m: [0.8, 0.8]}
      - {type: box, center: [11.5, 18.0], size_m: [1.0, 0.6]}
    u_zone:
      - {type: wall, points: [[3.0, 16.2], [3.0, 19.0], [7.0, 19.0], [7.0, 16.2]]}
      - {type: circle, center: [3.0, 16.2], radius_m: 0.15}
      - {type: circle, center: [3.0, 19.0], radius_m: 0.15}
      - {type: circle, center: [5.0, 19.0], radius_m: 0.15}
      - {type: circle, center: [7.0, 19.0], radius_m: 0.15}
      - {type: circle, center: [7.0, 16.2], radius_m: 0.15}
  moving_obstacles:
    - name: pedestrian
      radius_m: 0.3
      position: [1.5, 12.0]
      motion: {type: back_and_forth, to: [11.0, 12.0], speed_mps: 0.3}
  goal:
    position: [5.0, 21.0]
