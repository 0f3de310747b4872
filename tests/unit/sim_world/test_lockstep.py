"""sim_world's lockstep pacer (pure): the start hold, the sensing and planning waits, timeouts, misses."""
import pytest

from iapf_common.schedule import PeriodicSchedule
from sim_world.lockstep import PLANNING, SENSING, START, LockstepPacer, SensorTick

STEP_NS = 50_000_000


def started(timeout_s=2.0, step_topics=("/scan",)):
    """A pacer past its start hold, with the sensors lidar and uwb known (both reported t = 0)."""
    pacer = LockstepPacer(0.1, timeout_s, step_topics, start_nodes=["lidar", "uwb", "planner"], start_settle_s=0.0)
    pacer.sensor_nodes(["/lidar", "/uwb"])
    for node in ("/lidar", "/uwb"):
        pacer.sensor_tick(SensorTick(node, 0, (), {"/scan": 1}))
    assert pacer.start_due(["/lidar", "/uwb", "/planner"], True, {"/scan": 1}, 0.0)
    return pacer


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
    pacer.sensor_nodes(["/lidar_sim"])
    assert not pacer.start_due(["/lidar_sim", "/iapf_planner"], True, {}, 0.0)  # the lidar has not reported t = 0
    assert pacer.waiting_for(["/lidar_sim"]) == ["iapf_planner", "lidar_sim"]
    pacer.sensor_tick(SensorTick("/lidar_sim", 0, (), {"/scan": 0}))
    assert not pacer.start_due(["/lidar_sim"], True, {"/scan": 1}, 0.1)  # the planner is not up
    assert not pacer.start_due(["/lidar_sim", "/iapf_planner"], True, {"/scan": 1}, 0.2)  # /scan not matched to it
    assert not pacer.start_due(["/lidar_sim", "/iapf_planner"], False, {"/scan": 0}, 0.3)  # ours not matched
    assert not pacer.start_due(["/lidar_sim", "/iapf_planner"], True, {"/scan": 0}, 0.4)  # ready...
    assert not pacer.start_due(["/lidar_sim", "/iapf_planner"], True, {"/scan": 0}, 1.3)  # ... not for 1 s yet
    assert pacer.start_due(["/lidar_sim", "/iapf_planner"], True, {"/scan": 0}, 1.5)
    assert pacer.phase == PLANNING and pacer.step_due(0.0)  # no planner step at t = 0: the first step follows


def test_the_clock_of_a_step_waits_for_every_sensor_to_report_it():
    pacer = started()
    pacer.world_published(STEP_NS, ["/odom"], wall_s=10.0)
    assert pacer.phase == SENSING and not pacer.clock_due(10.0)
    pacer.sensor_tick(SensorTick("/lidar", STEP_NS))
    assert not pacer.clock_due(10.1)
    pacer.sensor_tick(SensorTick("/uwb", STEP_NS, ("/uwb/tag0/pose",)))
    assert pacer.clock_due(10.2) and not pacer.notes


def test_at_a_step_without_a_sample_due_the_clock_goes_out_at_once():
    """A sensor that says its period is waited for only at the steps it samples (counted as it counts)."""
    pacer = LockstepPacer(0.1, 2.0, start_nodes=[], start_settle_s=0.0)
    pacer.sensor_nodes(["/lidar"])
    pacer.sensor_tick(SensorTick("/lidar", 0, (), {}, period_ns=166_666_666))  # 6 Hz
    assert pacer.start_due([], True, {}, 0.0)
    waited = []
    for step in range(1, 21):
        pacer.world_published(step * STEP_NS, ["/odom"], wall_s=0.0)
        if not pacer.clock_due(0.0):
            waited.append(step * STEP_NS)
            pacer.sensor_tick(SensorTick("/lidar", step * STEP_NS, ("/scan",), {}, 166_666_666))
            assert pacer.clock_due(0.0)
        pacer.clock_published(0.0)
        pacer.planner_status(step * STEP_NS, {})
        pacer.drive_command()
        assert pacer.step_due(0.0)
    assert waited == [200_000_000, 350_000_000, 500_000_000, 700_000_000, 850_000_000, 1_000_000_000]


def test_a_silent_sensor_is_waited_for_until_the_timeout_then_not_until_it_reports_again():
    pacer = started(timeout_s=2.0)
    pacer.world_published(STEP_NS, ["/odom"], wall_s=10.0)
    pacer.sensor_tick(SensorTick("/uwb", STEP_NS))
    assert not pacer.clock_due(11.9)
    assert pacer.clock_due(12.0) and "no tick report from lidar" in pacer.notes[-1]
    pacer.clock_published(12.0)
    assert pacer.step_due(12.0)  # t = 0.05 s is no control instant
    pacer.world_published(2 * STEP_NS, ["/odom"], wall_s=12.1)
    pacer.sensor_tick(SensorTick("/uwb", 2 * STEP_NS))
    assert pacer.clock_due(12.1)  # the lidar is not waited for any more
    pacer.clock_published(12.1)
    pacer.world_published(3 * STEP_NS, ["/odom"], wall_s=12.2)
    pacer.sensor_tick(SensorTick("/lidar", 3 * STEP_NS))  # it reports again: waited for again
    pacer.world_published(4 * STEP_NS, ["/odom"], wall_s=12.3)
    pacer.sensor_tick(SensorTick("/uwb", 4 * STEP_NS))
    assert not pacer.clock_due(12.3)


def test_the_next_step_waits_for_the_planners_status_and_a_drive_command_at_its_steps():
    pacer = started()
    for step, planner_steps in ((1, False), (2, True), (3, False), (4, True)):  # control instants every 0.1 s
        pacer.world_published(step * STEP_NS, ["/odom"], wall_s=0.0)
        for node in ("/lidar", "/uwb"):
            pacer.sensor_tick(SensorTick(node, step * STEP_NS))
        assert pacer.clock_due(0.0)
        pacer.clock_published(0.0)
        assert pacer.step_due(0.0) is not planner_steps
        if planner_steps:
            pacer.drive_command()
            assert not pacer.step_due(0.0)
            pacer.planner_status(step * STEP_NS, {"/odom": step * STEP_NS})
            assert pacer.step_due(0.0)
    assert pacer.misses == 0


def test_a_scan_at_a_step_makes_it_a_planner_step():
    pacer = started()
    pacer.world_published(STEP_NS, ["/odom"], wall_s=0.0)
    pacer.sensor_tick(SensorTick("/lidar", STEP_NS, ("/scan",)))
    pacer.sensor_tick(SensorTick("/uwb", STEP_NS))
    assert pacer.clock_due(0.0)
    pacer.clock_published(0.0)
    assert not pacer.step_due(0.0)
    pacer.planner_status(STEP_NS, {"/scan": STEP_NS, "/odom": STEP_NS})
    pacer.drive_command()
    assert pacer.step_due(0.0) and pacer.misses == 0


def test_a_planner_step_on_an_older_sample_than_the_one_published_is_a_miss():
    pacer = started()
    pacer.world_published(STEP_NS, ["/odom"], wall_s=0.0)
    pacer.sensor_tick(SensorTick("/lidar", STEP_NS, ("/scan",)))
    pacer.sensor_tick(SensorTick("/uwb", STEP_NS))
    pacer.clock_due(0.0)
    pacer.clock_published(0.0)
    pacer.planner_status(STEP_NS, {"/scan": None, "/odom": STEP_NS, "/map": None})
    assert pacer.misses == 1
    assert pacer.notes == ["lockstep miss at t=0.05 s: the planner stepped on /scan of none, not of 0.05 s"]


def test_a_planner_that_does_not_answer_is_waited_for_until_the_timeout():
    pacer = started(timeout_s=0.5)
    pacer.world_published(2 * STEP_NS, ["/odom"], wall_s=0.0)
    for node in ("/lidar", "/uwb"):
        pacer.sensor_tick(SensorTick(node, 2 * STEP_NS))
    pacer.clock_due(0.0)
    pacer.clock_published(0.0)
    pacer.planner_status(STEP_NS, {})  # an older step's status does not answer this one
    assert not pacer.step_due(0.49)
    assert pacer.step_due(0.5) and pacer.notes == [
        "no planner status for the tick at t=0.10 s within 0.5 s wall; stepping on"]
    assert pacer.step_due(0.6) and len(pacer.notes) == 1


@pytest.mark.parametrize("phase_call", ["clock_due", "step_due"])
def test_nothing_is_due_before_the_start(phase_call):
    pacer = LockstepPacer(0.1, 2.0, start_nodes=["planner"])
    assert not getattr(pacer, phase_call)(100.0)
