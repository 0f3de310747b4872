# Paper Section 5.1 (Figures 9-10): a far goal and one obstacle close to the straight start-goal line.
# The strong far-field attraction of classic APF drags the robot past the obstacle inside the safety range
# S = 1 m; IAPF's distance threshold d0 = 2 m bounds the attraction and keeps the robot outside S.
name: collision_5_1
description: Far goal, one column 0.8 m beside the straight line (surface 0.3 m from it).
dt_s: 0.1
timeout_s: 300.0
robot:
  start: [1.0, 0.0, 0.0]
world:
  bounds: {x_m: [-2.0, 30.0], y_m: [-8.0, 8.0]}
  static_obstacles:
    - {type: circle, center: [12.0, 0.8], radius_m: 0.5}
  goal:
    position: [26.0, 0.0]
