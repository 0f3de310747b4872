"""Parameters of the kinematics node: robot geometry (``geometry.*``, read-only) and run values.

The geometry rows are the model of Section 2 of Tang et al. (Sensors 2024). The paper gives no
dimensions, so every geometry default is an assumed value for a 1 m x 1 m hip platform (see the README).
``config/robot_geometry.yaml`` sets them, ``config/hybrid_leg_kinematics.yaml`` sets the run values.
"""
from __future__ import annotations

import math

from iapf_common.parameters import ParameterSpec

GEOMETRY_PARAMETERS = (
    ParameterSpec("geometry.platform_size_x_m", 1.0, "Hip platform length (body x).", 0.2, 5.0, live=False),
    ParameterSpec("geometry.platform_size_y_m", 1.0, "Hip platform width (body y).", 0.2, 5.0, live=False),
    ParameterSpec("geometry.platform_thickness_m", 0.04, "Hip platform thickness (drawing only).", 0.001, 0.5,
                  live=False),
    ParameterSpec("geometry.platform_attachment_radius_m", 0.40,
                  "Radius of the main cylinders' upper universal joints on the hip platform.", 0.05, 2.5,
                  live=False),
    ParameterSpec("geometry.platform_attachment_half_angle_rad", 0.20,
                  "Half the angle between the two upper joints of a pair (pairs midway between plates).",
                  0.0, 0.9, live=False),
    ParameterSpec("geometry.arch_attachment_radius_m", 0.32,
                  "Radius of the main cylinders' lower joints on the three leg-fixing plates.", 0.05, 2.5,
                  live=False),
    ParameterSpec("geometry.arch_attachment_half_angle_rad", 0.25,
                  "Half the angle between the two lower joints on one leg-fixing plate.", 0.0, 0.9,
                  live=False),
    ParameterSpec("geometry.home_arch_depth_m", 0.48,
                  "Depth of the arch frame below the hip platform in the home pose (legs perpendicular).",
                  0.05, 3.0, live=False),
    ParameterSpec("geometry.main_cylinder_min_length_m", 0.40,
                  "Main cylinder joint-to-joint length fully retracted.", 0.05, 3.0, live=False),
    ParameterSpec("geometry.main_cylinder_stroke_m", 0.25, "Main cylinder stroke.", 0.01, 2.0, live=False),
    ParameterSpec("geometry.universal_joint_max_angle_rad", 0.70,
                  "Largest angle between a main cylinder and its plate normal, at either universal joint.",
                  0.05, 1.5, live=False),
    ParameterSpec("geometry.auxiliary_cylinder_min_length_m", 0.15,
                  "Auxiliary cylinder length (plate to rod end) fully retracted.", 0.01, 2.0, live=False),
    ParameterSpec("geometry.auxiliary_cylinder_stroke_m", 0.15, "Auxiliary cylinder stroke.", 0.01, 2.0,
                  live=False),
    ParameterSpec("geometry.foot_leg_yaw_rad", math.pi,
                  "Yaw of the foot leg's plate pattern about the hip z axis (legs 180 degrees apart).",
                  -math.pi, math.pi, live=False),
    ParameterSpec("geometry.wheel_leg_yaw_rad", 0.0, "Yaw of the wheel leg's plate pattern about the hip z axis.",
                  -math.pi, math.pi, live=False),
    ParameterSpec("geometry.foot_plate_radius_m", 0.34,
                  "Radius of the foot leg's auxiliary cylinders (one per leg-fixing plate).", 0.05, 2.5,
                  live=False),
    ParameterSpec("geometry.foot_plate_thickness_m", 0.02, "Foot plate thickness below the rod end.", 0.0, 0.3,
                  live=False),
    ParameterSpec("geometry.wheel_radius_m", 0.08, "Drive wheel radius.", 0.01, 1.0, live=False),
    ParameterSpec("geometry.wheel_track_m", 0.56, "Distance between the two drive wheels (on the body y axis).",
                  0.05, 3.0, live=False),
    ParameterSpec("geometry.guide_wheel_offset_m", 0.30,
                  "Guide (steerable) wheel ahead of the drive axle, on the body x axis.", 0.05, 3.0,
                  live=False),
    ParameterSpec("geometry.guide_wheel_radius_m", 0.05, "Guide (universal) wheel radius.", 0.01, 1.0,
                  live=False),
)

NODE_PARAMETERS = (
    ParameterSpec("mode", "wheel", "Locomotion mode; changeable at runtime (also via ~/set_foot_mode).",
                  choices=("wheel", "foot")),
    ParameterSpec("control_rate_hz", 10.0, "Joint command rate (paper: 0.1 s sampling time).", 0.5, 200.0,
                  live=False),
    ParameterSpec("visualization_rate_hz", 2.0, "Rate of /legs/poses and /legs/markers (sim time).", 0.1, 200.0,
                  live=False),
    ParameterSpec("cmd_vel_timeout_s", 0.5, "No /cmd_vel for this long means stop (sim time).", 0.01, 10.0),
    ParameterSpec("body_height_m", 0.785,
                  "Hip platform height above flat ground, set by the auxiliary cylinders; changeable at runtime "
                  "(reached over mode_switch_duration_s; a height the auxiliary stroke cannot hold is refused).",
                  0.1, 5.0),
    ParameterSpec("max_drive_wheel_speed_radps", 10.0, "Drive wheel speed limit.", 0.1, 500.0),
    ParameterSpec("max_guide_wheel_speed_radps", 20.0, "Guide wheel speed limit.", 0.1, 500.0),
    ParameterSpec("mode_switch_duration_s", 2.0,
                  "Time to move the auxiliary cylinders on a mode switch or a body_height_m change.",
                  0.1, 30.0, live=False),
    ParameterSpec("gait.step_period_s", 2.0, "Foot mode: one full cycle (each leg swings once).", 0.2, 60.0, live=False),
    ParameterSpec("gait.lift_height_m", 0.04, "Foot mode: swing leg arch-frame lift.", 0.0, 0.5,
                  live=False),
    ParameterSpec("gait.lift_fraction", 0.25, "Foot mode: share of the swing spent lifting (and lowering).",
                  0.05, 0.45, live=False),
    ParameterSpec("gait.max_stride_m", 0.12, "Foot mode: largest hip advance per half cycle.", 0.0, 1.0,
                  live=False),
    ParameterSpec("gait.max_turn_rad", 0.20, "Foot mode: largest hip yaw change per half cycle.", 0.0, 1.0,
                  live=False),
    ParameterSpec("ik.tolerance", 1e-12, "Closed-loop residual (log6 norm) at which the IK stops.", 1e-15, 1e-3, live=False),
    ParameterSpec("ik.max_iterations", 30, "Newton iterations of the closed-loop IK.", 1, 1000,
                  live=False),
    ParameterSpec("frame_id", "base_link", "Frame of the published leg poses and markers (hip centre).",
                  live=False),
)

PARAMETERS = GEOMETRY_PARAMETERS + NODE_PARAMETERS
