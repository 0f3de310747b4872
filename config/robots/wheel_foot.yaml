# Robot description: the wheel-foot hybrid parallel-leg robot of Tang et al. (Sensors 2024) in wheel mode.
# Read by every node (/** section): the planner derives its field geometry, speed regulation, collision monitor
# and guidance grid from it, sim_world simulates this footprint and these limits. Schema and ranges:
# src/iapf_common/iapf_common/robot.py.
/**:
  ros__parameters:
    robot:
      radius_m: 0.5                  # Table 1: robot body radius
      max_speed_mps: 1.0
      max_accel_mps2: 1.0
      max_decel_mps2: 1.0            # braking limit
      max_turn_rate_radps: 2.0
      max_angular_accel_radps2: 4.0
