"""ROS node ``hybrid_leg_kinematics``: /cmd_vel -> /joint_commands of the wheel-foot robot (thin wrapper).

Subscribes ``/cmd_vel`` (geometry_msgs/Twist). On each new command, and on a control-rate timer (node
clock, sim time) whenever wheel mode has had no command for ``cmd_vel_timeout_s`` (the stop) or in foot mode
(the gait moves on its own), publishes
``/joint_commands`` (sensor_msgs/JointState, names and units in the package README), ``/legs/poses``
(geometry_msgs/PoseArray: hip platform, foot arch, wheel arch), ``/legs/markers`` (visualization_msgs/MarkerArray)
and ``/legs/body_twist`` (geometry_msgs/TwistStamped: the body twist the commanded joints produce). Mode by the
``mode`` parameter or the ``~/set_foot_mode`` service (std_srvs/SetBool). ``body_height_m`` and the other
live parameters can be changed at runtime (``ros2 param set``): the change is validated with the
package's ParameterSpec schema and rules and refused with the reason when invalid; the others are read-only. The geometry comes from
``config/robot_geometry.yaml`` unless ``geometry.*`` parameters are given.
A managed node (:mod:`iapf_common.lifecycle`): it publishes only while active; deactivate publishes the joint
command of a zero twist first.
"""
from __future__ import annotations

import dataclasses

from geometry_msgs.msg import Point, Pose, PoseArray, Twist, TwistStamped
from rcl_interfaces.msg import SetParametersResult
from rclpy.parameter import Parameter
from scipy.spatial.transform import Rotation
from sensor_msgs.msg import JointState
from std_srvs.srv import SetBool
from visualization_msgs.msg import Marker, MarkerArray

from iapf_common.lifecycle import ManagedNode
from iapf_common.node_main import main_for
from iapf_common.parameters import load_ros_params_file
from iapf_common.paths import config_file

from hybrid_leg_kinematics.controller import ControlOutput, KinematicsController
from hybrid_leg_kinematics.joint_names import JOINT_NAMES
from hybrid_leg_kinematics.configuration import RULES
from hybrid_leg_kinematics.params import GEOMETRY_PARAMETERS, NODE_PARAMETERS

NODE_NAME = "hybrid_leg_kinematics"


def _specs_with_geometry_file():
    values = load_ros_params_file(config_file("robot_geometry.yaml", "hybrid_leg_kinematics"), NODE_NAME)
    return tuple(dataclasses.replace(spec, default=spec.coerce(values.get(spec.name, spec.default)))
                 for spec in GEOMETRY_PARAMETERS) + NODE_PARAMETERS


def _pose_msg(matrix) -> Pose:
    pose = Pose()
    pose.position.x, pose.position.y, pose.position.z = (float(v) for v in matrix[:3, 3])
    x, y, z, w = Rotation.from_matrix(matrix[:3, :3]).as_quat()
    pose.orientation.x, pose.orientation.y, pose.orientation.z, pose.orientation.w = float(x), float(y), float(z), float(w)
    return pose


def _point(xyz) -> Point:
    return Point(x=float(xyz[0]), y=float(xyz[1]), z=float(xyz[2]))


class KinematicsNode(ManagedNode):
    """The kinematics node, a managed node (:mod:`iapf_common.lifecycle`): configure validates the parameters
    and builds the controller, publishers, subscription and service; activate starts the control timer and the
    answers to ``/cmd_vel``; deactivate publishes the joint command of a zero twist and stops them.
    ``kwargs`` go to rclpy's Node (context, parameter_overrides, cli_args...)."""

    def __init__(self, **kwargs):
        super().__init__(NODE_NAME, **kwargs)
        self.controller: KinematicsController | None = None

    def configure(self) -> None:
        values = self.parameter_values(_specs_with_geometry_file(), RULES)
        self.controller = KinematicsController(values)
        self.joint_publisher = self.create_publisher(JointState, "/joint_commands", 10)
        self.pose_publisher = self.create_publisher(PoseArray, "/legs/poses", 10)
        self.marker_publisher = self.create_publisher(MarkerArray, "/legs/markers", 10)
        self.twist_publisher = self.create_publisher(TwistStamped, "/legs/body_twist", 10)
        self.create_subscription(Twist, "/cmd_vel", self._on_cmd_vel, 10)
        self.create_service(SetBool, "~/set_foot_mode", self._on_set_foot_mode)
        self._control_period_s = 1.0 / values["control_rate_hz"]
        self._frame_id = values["frame_id"]
        self._visualization_period_s = 1.0 / values["visualization_rate_hz"]
        self._last_publish_s = None
        self._last_visualization_s = None
        self._last_warning_kinds: tuple[str, ...] = ()
        self.add_post_set_parameters_callback(self._on_parameters_set)  # last: a failed configure added none

    def activate(self) -> None:
        self.create_timer(self._control_period_s, self._on_timer)

    def deactivate(self) -> None:
        """Stop the robot: the joint command of a zero twist before the output stops."""
        self.controller.set_command(self._now_s(), 0.0, 0.0)
        self._publish()

    def cleanup(self) -> None:
        self.remove_post_set_parameters_callback(self._on_parameters_set)
        self.controller = None

    def _now_s(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    def _on_parameters_set(self, parameters) -> None:
        # Runs after the on-set callback of declare_and_validate accepted the change with the same schema.
        self.controller.update_values({p.name: p.value for p in parameters if p.name in self.controller.values})

    def _on_cmd_vel(self, msg: Twist) -> None:
        if not self.active:
            return
        try:
            self.controller.set_command(self._now_s(), msg.linear.x, msg.angular.z)
        except ValueError as error:
            self.get_logger().warning(f"ignoring /cmd_vel: {error}", throttle_duration_sec=2.0)
            return
        self._publish()

    def _on_set_foot_mode(self, request: SetBool.Request, response: SetBool.Response) -> SetBool.Response:
        mode = "foot" if request.data else "wheel"
        result: SetParametersResult = self.set_parameters([Parameter("mode", value=mode)])[0]
        response.success = result.successful
        response.message = f"mode -> {mode}" if result.successful else result.reason
        return response

    def _on_timer(self) -> None:
        # A command answers at once (so the sim's lockstep tick sees the planner's decision, not the previous
        # one); the timer keeps the gait going, and the stale-command stop once no command came for
        # cmd_vel_timeout_s. Not sooner: a timer publication of the old command while the next one is on its way
        # would be taken by sim_world's lockstep for the answer to the planner's step.
        silent = (self._last_publish_s is None
                  or self._now_s() - self._last_publish_s > self.controller.values["cmd_vel_timeout_s"])
        if silent or self.controller.state != "wheel":
            self._publish()

    def _publish(self) -> None:
        self._last_publish_s = self._now_s()
        out = self.controller.step(self._last_publish_s)
        stamp = self.get_clock().now().to_msg()
        joints = JointState(name=list(JOINT_NAMES), position=out.positions.tolist(),
                            velocity=out.velocities.tolist())
        joints.header.stamp, joints.header.frame_id = stamp, self._frame_id
        self.joint_publisher.publish(joints)
        last = self._last_visualization_s
        if last is None or self._last_publish_s - last >= self._visualization_period_s or self._last_publish_s < last:
            self._last_visualization_s = self._last_publish_s
            self._publish_visualization(out, stamp)
        twist = TwistStamped()
        twist.header.stamp, twist.header.frame_id = stamp, self._frame_id
        twist.twist.linear.x, twist.twist.angular.z = out.body_v_mps, out.body_omega_radps
        self.twist_publisher.publish(twist)
        # Logged when the kinds of warning change, not their text: a scale factor in it changes every step.
        kinds = tuple(warning.split(":", 1)[0] for warning in out.warnings)
        if kinds and kinds != self._last_warning_kinds:
            self.get_logger().warning("; ".join(out.warnings))
        self._last_warning_kinds = kinds

    def _publish_visualization(self, out: ControlOutput, stamp) -> None:
        poses = PoseArray()
        poses.header.stamp, poses.header.frame_id = stamp, self._frame_id
        poses.poses = [Pose(), _pose_msg(out.arch_poses["foot"]), _pose_msg(out.arch_poses["wheel"])]
        poses.poses[0].orientation.w = 1.0
        self.pose_publisher.publish(poses)
        self.marker_publisher.publish(self._markers(out, stamp))

    def _markers(self, out: ControlOutput, stamp) -> MarkerArray:
        def marker(marker_id, kind, color, scale):
            m = Marker(id=marker_id, type=kind, action=Marker.ADD, ns="legs")
            m.header.stamp, m.header.frame_id = stamp, self._frame_id
            m.pose.orientation.w = 1.0
            m.color.r, m.color.g, m.color.b, m.color.a = (*color, 1.0)
            m.scale.x, m.scale.y, m.scale.z = scale
            return m

        size = self.controller.geometry.platform_size_m
        platform = marker(0, Marker.CUBE, (0.6, 0.6, 0.7), size)
        platform.pose.position.z = 0.5 * size[2]
        main = marker(1, Marker.LINE_LIST, (0.9, 0.5, 0.1), (0.02, 0.0, 0.0))
        aux = marker(2, Marker.LINE_LIST, (0.2, 0.6, 0.9), (0.02, 0.0, 0.0))
        ends = marker(3, Marker.SPHERE_LIST, (0.1, 0.1, 0.1), (0.06, 0.06, 0.06))
        for leg in ("foot", "wheel"):
            main.points += [_point(p) for segment in out.main_segments_m[leg] for p in segment]
            mounts = self.controller.geometry.legs[leg].auxiliary_mounts_m @ out.arch_poses[leg][:3, :3].T \
                + out.arch_poses[leg][:3, 3]
            for top, end in zip(mounts, out.rod_ends_m[leg]):
                aux.points += [_point(top), _point(end)]
                ends.points.append(_point(end))
        return MarkerArray(markers=[platform, main, aux, ends])


main = main_for(KinematicsNode, NODE_NAME, _specs_with_geometry_file)

if __name__ == "__main__":
    main()
