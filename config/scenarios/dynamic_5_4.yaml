# Paper Section 5.4 (Figures 17-18, Table 2): pursue a moving goal (0.1 m/s) past moving obstacles
# (0.1 m/s) at the Table 1 robot speed 0.2 m/s. A straight pursuit meets the goal near (15, 4.8) after
# ~72 s (~14.5 m); both obstacles cross that path about when the robot gets there.
name: dynamic_5_4
description: Goal moving -y at 0.1 m/s; two discs crossing the pursuit path at 0.1 m/s.
dt_s: 0.1
timeout_s: 400.0
robot:
  start: [1.0, 1.0, 0.785398]
world:
  bounds: {x_m: [-1.0, 18.0], y_m: [-4.0, 15.0]}
  moving_obstacles:
    - name: obstacle_1
      radius_m: 0.5
      position: [6.0, 5.0]
      motion: {type: linear, velocity_mps: [0.0, -0.1]}
    - name: obstacle_2
      radius_m: 0.5
      position: [11.0, -1.5]
      motion: {type: linear, velocity_mps: [0.0, 0.1]}
  goal:
    position: [15.0, 12.0]
    motion: {type: linear, velocity_mps: [0.0, -0.1]}
