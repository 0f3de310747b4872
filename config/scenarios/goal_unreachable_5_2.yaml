# Paper Section 5.2 (Figures 11-12): several obstacles within rho0 = 2 m of the goal, on its far side as seen
# from the start. Near the goal the classic APF attraction (k_ax rho_g) is weak while their repulsion points
# back toward the start, so APF settles short of the goal; IAPF's distance factor shrinks the repulsion as
# the robot nears the goal. (The earlier layout ringed the goal symmetrically: the repulsions cancelled at
# the goal and classic APF reached it.)
name: goal_unreachable_5_2
description: Three columns 1.3-1.42 m from the goal on its far side; the approach from -x is open.
dt_s: 0.1
timeout_s: 300.0
robot:
  start: [1.0, 0.0, 0.0]
world:
  bounds: {x_m: [-2.0, 20.0], y_m: [-8.0, 8.0]}
  static_obstacles:
    - {type: circle, center: [16.3, 0.0], radius_m: 0.3}
    - {type: circle, center: [15.9, 1.1], radius_m: 0.3}
    - {type: circle, center: [15.9, -1.1], radius_m: 0.3}
  goal:
    position: [15.0, 0.0]
