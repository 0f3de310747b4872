"""sim_world's lockstep pacer (pure): the start hold, the sensing and planning waits, timeouts, misses, and what
it tells the node to do (publish the clock, resume stepping, republish t = 0); the key/value readers."""
from dataclasses import dataclass, field

import pytest

from iapf_common.schedule import PeriodicSchedule
from sim_world.lockstep import (PLANNING, SENSING, START, WAITING_FOR_MATCHES, LockstepPacer, Pacing, SensorTick,
                                input_stamps_ns, sensor_tick_from_values)

STEP_NS = 50_000_000


@dataclass
class FakeGraph:
    """The ROS graph as the pacer asks it (sim_world.lockstep.LockstepGraph)."""

    tick_nodes: list = field(default_factory=list)
    nodes: list = field(default_factory=list)
    matched: bool = True
    subscribers: dict = field(default_factory=dict)
    inactive: set = field(default_factory=set)

    def tick_publishers(self):
        return self.tick_nodes

    def node_names(self):
        return self.nodes

    def own_publishers_matched(self):
        return self.matched

    def subscriber_count(self, topic):
        return self.subscribers.get(topic, 0)

    def node_active(self, name):
        return name not in self.inactive


def started(timeout_s=2.0, step_topics=("/scan",)):
    """A pacer past its start hold, with the sensors lidar and uwb known (both reported t = 0)."""
    pacer = LockstepPacer(0.1, timeout_s, step_topics, start_nodes=["lidar", "uwb", "planner"], start_settle_s=0.0)
    graph = FakeGraph(["/lidar", "/uwb"], ["/lidar", "/uwb", "/planner"], subscribers={"/scan": 1})
    pacer.on_watchdog(graph, 0.0)
    for node in ("/lidar", "/uwb"):
        pacer.on_sensor_tick(SensorTick(node, 0, (), {"/scan": 1}), 0.0)
    assert pacer.on_watchdog(graph, 0.0).started
    return pacer


def sense(pacer, t_ns, published=None, wall_s=0.0) -> Pacing:
    """Step the world to ``t_ns`` and let lidar and uwb report it (``published``: node -> topics)."""
    pacer.on_world_published(t_ns, ["/odom"], wall_s)
    pacing = Pacing()
    for node in ("/lidar", "/uwb"):
        pacing = pacer.on_sensor_tick(SensorTick(node, t_ns, (published or {}).get(node, ())), wall_s)
    return pacing


def test_periodic_instants_are_counted_from_zero_whenever_the_counting_starts():
    first = PeriodicSchedule(1.0 / 6.0)
    assert not first.due(0)
    due = [step * STEP_NS for step in range(1, 40) if first.due(step * STEP_NS)]
    # the instants k / 6 s (k >= 1) fall on the steps at or after them
    assert due[:6] == [200_000_000, 350_000_000, 500_000_000, 700_000_000, 850_000_000, 1_000_000_000]
    late = PeriodicSchedule(1.0 / 6.0)
    assert late.due(30 * STEP_NS)  # a node starting late samples at its first step, then keeps the same phase
    assert all(late.due(t) == (t in due) for t in range(31 * STEP_NS, 40 * STEP_NS, STEP_NS))
    assert not first.due(5 * STEP_NS) and first.due(8 * STEP_NS)  # a clock gone back counts from there


def test_the_start_waits_for_the_named_nodes_every_sensor_and_matched_publishers_for_a_while():
    pacer = LockstepPacer(0.1, 2.0, start_nodes=["lidar_sim", "iapf_planner"], start_settle_s=1.0)
    assert pacer.phase == START
    graph = FakeGraph(["/lidar_sim"], ["/lidar_sim"])
    pacing = pacer.on_watchdog(graph, 0.0)  # the lidar has not reported t = 0, the planner is not up
    assert pacing == Pacing(republish_start=True, waiting_for=("iapf_planner", "lidar_sim"))
    pacer.on_sensor_tick(SensorTick("/lidar_sim", 0, (), {"/scan": 0}), 0.05)
    graph.subscribers = {"/scan": 1}
    assert pacer.on_watchdog(graph, 0.1).waiting_for == ("iapf_planner",)
    graph.nodes = ["/lidar_sim", "/iapf_planner"]
    assert pacer.on_watchdog(graph, 0.2).waiting_for == (WAITING_FOR_MATCHES,)  # /scan not matched to it
    graph.subscribers, graph.matched = {"/scan": 0}, False
    assert pacer.on_watchdog(graph, 0.3).waiting_for == (WAITING_FOR_MATCHES,)  # ours not matched
    graph.matched = True
    assert not pacer.on_watchdog(graph, 0.4).started  # ready...
    assert not pacer.on_watchdog(graph, 1.3).started  # ... not for 1 s yet
    assert pacer.on_watchdog(graph, 1.5) == Pacing(step_due=True, republish_start=True, started=True)
    assert pacer.phase == PLANNING  # no planner step at t = 0: the first step follows at once


def test_a_managed_node_in_the_graph_holds_the_start_until_it_is_active():
    """A managed planner is in the graph before its configure has subscribed it: the start must wait."""
    pacer = LockstepPacer(0.1, 2.0, start_nodes=["iapf_planner"], start_settle_s=1.0)
    graph = FakeGraph([], ["/iapf_planner"], inactive={"/iapf_planner"})
    assert pacer.on_watchdog(graph, 0.0).waiting_for == ("iapf_planner to be active",)
    assert not pacer.on_watchdog(graph, 5.0).started
    graph.inactive.clear()
    assert not pacer.on_watchdog(graph, 5.1).started  # the settling time counts from now
    assert pacer.on_watchdog(graph, 6.1).started


def test_a_sensor_appearing_in_the_graph_holds_the_start_until_it_reports():
    pacer = LockstepPacer(0.1, 2.0, start_settle_s=0.0)
    assert pacer.on_watchdog(FakeGraph(["/uwb"]), 0.0).waiting_for == ("uwb",)
    pacer.on_sensor_tick(SensorTick("/uwb", 0), 0.1)
    assert pacer.on_watchdog(FakeGraph(["/uwb"]), 0.2).started


def test_the_clock_of_a_step_waits_for_every_sensor_to_report_it():
    pacer = started()
    assert pacer.on_world_published(STEP_NS, ["/odom"], wall_s=10.0) == Pacing()
    assert pacer.phase == SENSING
    assert pacer.on_sensor_tick(SensorTick("/lidar", STEP_NS), 10.1) == Pacing()
    pacing = pacer.on_sensor_tick(SensorTick("/uwb", STEP_NS, ("/uwb/tag0/pose",)), 10.2)
    assert pacing == Pacing(publish_clock=True, step_due=True)  # t = 0.05 s is no control instant


def test_nothing_else_is_due_while_the_clock_is_out_and_a_held_clock_is_repeated():
    pacer = started()
    assert sense(pacer, 2 * STEP_NS) == Pacing(publish_clock=True)  # a control instant: the planner steps
    assert pacer.on_watchdog(FakeGraph(["/lidar", "/uwb"]), 0.1) == Pacing(publish_clock=True)
    assert pacer.on_timer(0.1) == Pacing()  # the node parks its step timer


def test_at_a_step_without_a_sample_due_the_clock_goes_out_at_once():
    """A sensor that says its period is waited for only at the steps it samples (counted as it counts)."""
    pacer = LockstepPacer(0.1, 2.0, start_settle_s=0.0)
    pacer.on_sensor_tick(SensorTick("/lidar", 0, (), {}, period_ns=166_666_666), 0.0)  # 6 Hz
    assert pacer.on_watchdog(FakeGraph(["/lidar"]), 0.0).started
    waited = []
    for step in range(1, 21):
        if not pacer.on_world_published(step * STEP_NS, ["/odom"], 0.0).publish_clock:
            waited.append(step * STEP_NS)
            tick = SensorTick("/lidar", step * STEP_NS, ("/scan",), {}, 166_666_666)
            assert pacer.on_sensor_tick(tick, 0.0).publish_clock
        pacer.on_planner_status(step * STEP_NS, {}, 0.0)
        assert pacer.on_drive_command(0.0).step_due and pacer.on_timer(0.0).step_due
    assert waited == [200_000_000, 350_000_000, 500_000_000, 700_000_000, 850_000_000, 1_000_000_000]


def test_a_silent_sensor_is_waited_for_until_the_timeout_then_not_until_it_reports_again():
    pacer = started(timeout_s=2.0)
    graph = FakeGraph(["/lidar", "/uwb"])
    pacer.on_world_published(STEP_NS, ["/odom"], wall_s=10.0)
    pacer.on_sensor_tick(SensorTick("/uwb", STEP_NS), 10.0)
    assert pacer.on_watchdog(graph, 11.9) == Pacing()
    pacing = pacer.on_watchdog(graph, 12.0)
    assert pacing.publish_clock and pacing.step_due  # t = 0.05 s is no control instant
    assert pacing.notes == ("no tick report from lidar at t=0.05 s within 2.0 s wall; not waiting for it until "
                            "it reports again",)
    assert pacer.timeouts == 1
    pacer.on_world_published(2 * STEP_NS, ["/odom"], wall_s=12.1)
    assert pacer.on_sensor_tick(SensorTick("/uwb", 2 * STEP_NS), 12.1).publish_clock  # the lidar is not waited for
    pacer.on_world_published(3 * STEP_NS, ["/odom"], wall_s=12.2)
    pacer.on_sensor_tick(SensorTick("/lidar", 3 * STEP_NS), 12.2)  # it reports again: waited for again
    pacer.on_world_published(4 * STEP_NS, ["/odom"], wall_s=12.3)
    assert not pacer.on_sensor_tick(SensorTick("/uwb", 4 * STEP_NS), 12.3).publish_clock


def test_the_next_step_waits_for_the_planners_status_and_a_drive_command_at_its_steps():
    pacer = started()
    for step, planner_steps in ((1, False), (2, True), (3, False), (4, True)):  # control instants every 0.1 s
        pacing = sense(pacer, step * STEP_NS)
        assert pacing.publish_clock and pacing.step_due is not planner_steps
        if planner_steps:
            assert not pacer.on_drive_command(0.0).step_due
            assert pacer.on_planner_status(step * STEP_NS, {"/odom": step * STEP_NS}, 0.0).step_due
    assert pacer.misses == 0 and pacer.timeouts == 0


def test_a_scan_at_a_step_makes_it_a_planner_step():
    pacer = started()
    assert not sense(pacer, STEP_NS, {"/lidar": ("/scan",)}).step_due
    assert not pacer.on_planner_status(STEP_NS, {"/scan": STEP_NS, "/odom": STEP_NS}, 0.0).step_due
    assert pacer.on_drive_command(0.0).step_due and pacer.misses == 0


def test_a_planner_step_on_an_older_sample_than_the_one_published_is_a_miss():
    pacer = started()
    sense(pacer, STEP_NS, {"/lidar": ("/scan",)})
    pacing = pacer.on_planner_status(STEP_NS, {"/scan": None, "/odom": STEP_NS, "/map": None}, 0.0)
    assert pacer.misses == 1
    assert pacing.notes == ("lockstep miss at t=0.05 s: the planner stepped on /scan of none, not of 0.05 s",)


def test_a_planner_that_does_not_answer_is_waited_for_until_the_timeout_then_not_until_it_answers_again():
    pacer = started(timeout_s=0.5)
    sense(pacer, 2 * STEP_NS)
    assert not pacer.on_planner_status(STEP_NS, {}, 0.0).step_due  # an older step's status does not answer this one
    pacer.on_drive_command(0.0)
    assert not pacer.on_timer(0.49).step_due
    assert pacer.on_timer(0.5) == Pacing(step_due=True, notes=(
        "no planner status for the tick at t=0.10 s within 0.5 s wall; stepping on, not waiting for it until it "
        "comes again",))
    assert pacer.on_timer(0.6) == Pacing(step_due=True)
    assert pacer.timeouts == 1 and pacer.misses == 0
    sense(pacer, 3 * STEP_NS, wall_s=0.7)
    assert sense(pacer, 4 * STEP_NS, wall_s=0.8).step_due is False  # the drive command is still waited for
    assert pacer.on_drive_command(0.8).step_due  # ... but not the silent planner's status
    pacer.on_planner_status(4 * STEP_NS, {}, 0.9)  # it answers again: waited for from the next step
    sense(pacer, 5 * STEP_NS, wall_s=1.0)
    assert not sense(pacer, 6 * STEP_NS, wall_s=1.1).step_due
    assert not pacer.on_drive_command(1.1).step_due
    assert pacer.on_planner_status(6 * STEP_NS, {}, 1.1).step_due and pacer.timeouts == 1


def test_a_dead_node_costs_one_wait_not_one_per_step():
    pacer = started(timeout_s=0.5)
    sense(pacer, 2 * STEP_NS)
    pacer.on_planner_status(2 * STEP_NS, {}, 0.1)
    assert pacer.on_watchdog(FakeGraph(["/lidar", "/uwb"]), 0.5).notes == (
        "no drive command for the tick at t=0.10 s within 0.5 s wall; stepping on, not waiting for it until it "
        "comes again",)
    sense(pacer, 3 * STEP_NS, wall_s=0.6)
    assert not sense(pacer, 4 * STEP_NS, wall_s=0.7).step_due
    assert pacer.on_planner_status(4 * STEP_NS, {}, 0.7).step_due  # no drive command waited for
    assert pacer.timeouts == 1
    silent = started(timeout_s=0.5)
    sense(silent, 2 * STEP_NS)
    assert silent.on_timer(0.5).notes == ("no planner status nor drive command for the tick at t=0.10 s within 0.5 s "
                                          "wall; stepping on, not waiting for it until it comes again",)
    assert sense(silent, 4 * STEP_NS, wall_s=0.6).step_due and silent.timeouts == 1


def test_nothing_is_due_before_the_start():
    pacer = LockstepPacer(0.1, 2.0, start_nodes=["planner"])
    assert pacer.on_timer(100.0) == Pacing()
    assert pacer.on_drive_command(100.0) == Pacing() and pacer.on_planner_status(0, {}, 100.0) == Pacing()
    assert pacer.on_sensor_tick(SensorTick("/lidar", 0), 100.0) == Pacing()


def test_tick_report_values_are_read_and_malformed_items_left_out():
    values = {"published": "/scan /uwb/tag0/pose", "subscribers": "/scan=2 junk /uwb/tag0/pose=x =3",
              "period_ns": "100000000"}
    assert sensor_tick_from_values("/lidar", 5, values) == SensorTick(
        "/lidar", 5, ("/scan", "/uwb/tag0/pose"), {"/scan": 2}, 100_000_000)
    assert sensor_tick_from_values("/lidar", 5, {"period_ns": "-1"}) == SensorTick("/lidar", 5)


@pytest.mark.parametrize("text, expected", [
    ('{"/scan": 0.15, "/odom": null}', {"/scan": 150_000_000, "/odom": None}),
    ("not json", {}), (None, {})])
def test_the_planners_input_stamps_are_read_in_nanoseconds(text, expected):
    assert input_stamps_ns({} if text is None else {"input_stamps": text}) == expected
