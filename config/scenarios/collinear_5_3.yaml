# Paper Section 5.3 (Figures 13-14): start, obstacle and goal on one line, so the attraction and the
# repulsion are anti-parallel and classic APF stops at a zero-force point; IAPF's symmetric virtual goal
# breaks the symmetry.
name: collinear_5_3
description: Start (1, 0), column of radius 0.5 m at (8, 0), goal (15, 0), all on the x axis.
dt_s: 0.1
timeout_s: 300.0
robot:
  start: [1.0, 0.0, 0.0]
world:
  bounds: {x_m: [-2.0, 18.0], y_m: [-8.0, 8.0]}
  static_obstacles:
    - {type: circle, center: [8.0, 0.0], radius_m: 0.5}
  goal:
    position: [15.0, 0.0]
