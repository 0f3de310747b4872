"""The planner, sensor and kinematics nodes are managed nodes: each is walked through configure -> activate ->
deactivate -> cleanup in-process on a private Context (iapf_common.lifecycle).

Unconfigured, a node has no publisher of its own; configure allocates them, activate starts the output,
deactivate stops it (the planner publishes a zero Twist, the kinematics node the joint command of a zero
twist), cleanup releases what configure allocated, and a bad parameter fails configure with its
ParameterError, leaving the node unconfigured. Sim time with no ``/clock``: no timer fires, so every message
seen comes from a transition or an input.
"""
import time

import pytest
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import Twist
from lifecycle_msgs.msg import State, Transition
from lifecycle_msgs.srv import ChangeState, GetState
from nav_msgs.msg import Odometry
from rclpy.lifecycle import TransitionCallbackReturn
from rclpy.node import Node
from rclpy.parameter import Parameter
from sensor_msgs.msg import JointState

from iapf_common.lifecycle import ManagedNode, autostart, start
from iapf_common.parameters import ParameterError
from hybrid_leg_kinematics.kinematics_node import KinematicsNode
from iapf_planner.planner_node import PlannerNode
from uwb_lidar_sim.lidar_node import LidarSimNode
from uwb_lidar_sim.uwb_node import UwbSimNode

pytestmark = pytest.mark.ros

SUCCESS, FAILURE = TransitionCallbackReturn.SUCCESS, TransitionCallbackReturn.FAILURE
SCENARIO = "experiment_arena"
NODES = {
    "iapf_planner": (PlannerNode, {}, "/cmd_vel"),
    "hybrid_leg_kinematics": (KinematicsNode, {}, "/joint_commands"),
    "lidar_sim": (LidarSimNode, {"scenario": SCENARIO}, "/scan"),
    "uwb_sim": (UwbSimNode, {"scenario": SCENARIO}, "/uwb/tag0/pose"),
}


def make(ros_context, name, **overrides):
    node_type, defaults, _ = NODES[name]
    values = {"use_sim_time": True, **defaults, **overrides}
    return node_type(context=ros_context, parameter_overrides=[Parameter(k, value=v) for k, v in values.items()])


def own_topics(node) -> set[str]:
    return {publisher.topic_name for publisher in node.publishers}


def spin_until(executor, condition, what, timeout_s=20.0):
    deadline = time.monotonic() + timeout_s
    while not condition():
        assert time.monotonic() < deadline, f"{what}: not in time"
        executor.spin_once(timeout_sec=0.01)


@pytest.mark.parametrize("name", sorted(NODES))
def test_configure_activate_deactivate_cleanup(ros_context, executor, name):
    node = make(ros_context, name)
    output_topic = NODES[name][2]
    assert output_topic not in own_topics(node) and not node.active
    assert node.trigger_configure() == SUCCESS
    assert output_topic in own_topics(node) and not node.active
    assert node.trigger_activate() == SUCCESS and node.active
    assert node.trigger_deactivate() == SUCCESS and not node.active
    assert node.trigger_cleanup() == SUCCESS
    assert output_topic not in own_topics(node) and not list(node.timers)
    # Parameters stay declared across cleanup (as in Nav2): a second configure validates them again.
    assert node.trigger_configure() == SUCCESS and node.trigger_activate() == SUCCESS and node.active
    assert node.trigger_shutdown() == SUCCESS and output_topic not in own_topics(node)
    node.destroy_node()


@pytest.mark.parametrize("name, message_type", [("iapf_planner", Twist), ("hybrid_leg_kinematics", JointState)])
def test_deactivate_publishes_a_stop_first(ros_context, executor, name, message_type):
    node = start(make(ros_context, name))
    probe = Node("lifecycle_probe", context=ros_context)
    received = []
    probe.create_subscription(message_type, NODES[name][2], received.append, 10)
    executor.add_node(node)
    executor.add_node(probe)
    publisher = next(p for p in node.publishers if p.topic_name == NODES[name][2])
    spin_until(executor, lambda: publisher.get_subscription_count() >= 1, "probe matched")
    assert node.trigger_deactivate() == SUCCESS
    spin_until(executor, lambda: received, "stop command")
    stop = received[-1]
    if message_type is Twist:
        assert (stop.linear.x, stop.linear.y, stop.angular.z) == (0.0, 0.0, 0.0)
    else:
        assert len(stop.velocity) == len(stop.name) > 0 and all(v == 0.0 for v in stop.velocity)
    assert len(received) == 1


def ground_truth(t_s: float) -> Odometry:
    message = Odometry()
    message.header.stamp.sec, message.header.frame_id = int(t_s), "map"
    message.pose.pose.position.x, message.pose.pose.position.y = 1.0, 1.0
    message.pose.pose.orientation.w = 1.0
    return message


@pytest.mark.parametrize("name", ["lidar_sim", "uwb_sim"])
def test_an_inactive_sensor_ignores_the_ground_truth(ros_context, executor, name):
    node = start(make(ros_context, name))
    probe = Node("lifecycle_probe", context=ros_context)
    reported = []
    probe.create_subscription(DiagnosticArray, "/sim/sensor_ticks",
                              lambda message: reported.append(message.header.stamp.sec), 10)
    truth = probe.create_publisher(Odometry, "/sim/ground_truth", 10)
    executor.add_node(node)
    executor.add_node(probe)
    spin_until(executor, lambda: truth.get_subscription_count() >= 1 and probe.count_publishers(
        "/sim/sensor_ticks") >= 1, "sensor matched")
    delivered = []
    subscription = next(sub for sub in node.subscriptions if sub.topic_name == "/sim/ground_truth")
    callback = subscription.callback
    subscription.callback = lambda message: (delivered.append(message.header.stamp.sec), callback(message))
    assert node.trigger_deactivate() == SUCCESS
    truth.publish(ground_truth(1.0))
    spin_until(executor, lambda: delivered == [1], "ground truth delivered while inactive")
    assert node.trigger_activate() == SUCCESS
    truth.publish(ground_truth(2.0))
    # Delivered in order: once the second step's report is in, the first (while inactive) was ignored.
    spin_until(executor, lambda: 2 in reported, "report of the active step")
    assert reported == [2]


@pytest.mark.parametrize("name, overrides, reason", [
    ("iapf_planner", {"S_m": 3.0, "rho0_m": 2.0}, "S_m"),
    ("lidar_sim", {"range_min_m": 6.0, "range_max_m": 5.0}, "range_min_m .* must be smaller than range_max_m"),
    ("uwb_sim", {"scenario": "no_such_world"}, "scenario: .*no_such_world"),
    ("hybrid_leg_kinematics", {"body_height_m": 9.0}, "body_height_m"),
])
def test_a_bad_parameter_fails_configure(ros_context, name, overrides, reason):
    node = make(ros_context, name, **overrides)
    assert node.trigger_configure() == FAILURE and isinstance(node.failure, ParameterError)
    assert NODES[name][2] not in own_topics(node) and not node.active
    with pytest.raises(ParameterError, match=reason):
        start(node)
    node.destroy_node()


def test_the_entry_point_starts_a_managed_node_unless_autostart_is_false(ros_context):
    node = make(ros_context, "lidar_sim")
    plain = Node("plain", context=ros_context)
    assert isinstance(node, ManagedNode) and autostart(node, {}) and not autostart(plain, {})
    assert not autostart(node, {"autostart": Parameter("autostart", value=False)})
    assert autostart(node, {"autostart": Parameter("autostart", value=True)})
    node.destroy_node()
    plain.destroy_node()


def test_the_standard_lifecycle_services_drive_the_transitions(ros_context, executor):
    """What a lifecycle manager (or ``-p autostart:=false`` and ``ros2 lifecycle set``) does."""
    node = make(ros_context, "iapf_planner")
    manager = Node("lifecycle_manager", context=ros_context)
    executor.add_node(node)
    executor.add_node(manager)
    change = manager.create_client(ChangeState, "/iapf_planner/change_state")
    get_state = manager.create_client(GetState, "/iapf_planner/get_state")
    spin_until(executor, lambda: change.service_is_ready() and get_state.service_is_ready(), "services")

    def call(client, request):
        future = client.call_async(request)
        spin_until(executor, future.done, "service answer")
        return future.result()

    for transition, label in ((Transition.TRANSITION_CONFIGURE, "inactive"),
                              (Transition.TRANSITION_ACTIVATE, "active")):
        assert call(change, ChangeState.Request(transition=Transition(id=transition))).success
        assert call(get_state, GetState.Request()).current_state.label == label
    assert node.active and "/cmd_vel" in own_topics(node)
    assert call(get_state, GetState.Request()).current_state.id == State.PRIMARY_STATE_ACTIVE
