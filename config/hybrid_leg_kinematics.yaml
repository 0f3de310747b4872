# Run values of the kinematics node (defaults, ranges and descriptions: hybrid_leg_kinematics/params.py).
# The robot geometry (geometry.*) is in robot_geometry.yaml, which the node reads itself.
hybrid_leg_kinematics:
  ros__parameters:
    use_sim_time: true
    mode: wheel                        # wheel | foot; also ~/set_foot_mode (std_srvs/SetBool)
    control_rate_hz: 10.0              # paper: 0.1 s sampling time
    visualization_rate_hz: 2.0         # /legs/poses and /legs/markers
    cmd_vel_timeout_s: 0.5
    body_height_m: 0.785               # hip above ground, held by the auxiliary cylinders; runtime: ros2 param set
                                       # (0.71..0.80 m with robot_geometry.yaml, else refused with the reason)
    max_drive_wheel_speed_radps: 10.0  # 0.8 m/s at the 0.08 m wheel radius
    max_guide_wheel_speed_radps: 20.0
    mode_switch_duration_s: 2.0
    gait:
      step_period_s: 2.0
      lift_height_m: 0.04
      lift_fraction: 0.25
      max_stride_m: 0.12               # 0.12 m per 1 s half cycle: foot mode up to 0.12 m/s
      max_turn_rad: 0.20
    ik:
      tolerance: 1.0e-12
      max_iterations: 30
    frame_id: base_link
