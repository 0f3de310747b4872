# Paper Section 5.3 (Figures 15-16): a U-shaped trap open toward the start with the goal behind it.
# Classic APF enters the U and oscillates at its bottom; IAPF's dynamic virtual goal leads it out and around.
name: u_trap_5_3
description: U of plates, 5 m wide inside and 3 m deep, open toward the start; goal 3 m behind its back.
dt_s: 0.1
timeout_s: 400.0
robot:
  start: [1.0, 0.0, 0.0]
world:
  bounds: {x_m: [-2.0, 17.0], y_m: [-10.0, 10.0]}
  static_obstacles:
    u_trap:
      - {type: wall, points: [[7.0, 2.5], [10.0, 2.5], [10.0, -2.5], [7.0, -2.5]]}
  goal:
    position: [13.0, 0.0]
