# Robot description: a small, fast differential-drive robot (the dense-clutter benchmark family's robot).
# Read by every node (/** section). Schema and ranges: src/iapf_common/iapf_common/robot.py.
/**:
  ros__parameters:
    robot:
      radius_m: 0.3
      max_speed_mps: 2.0
      max_accel_mps2: 2.0
      max_decel_mps2: 3.0            # braking limit
      max_turn_rate_radps: 3.0
      max_angular_accel_radps2: 8.0
