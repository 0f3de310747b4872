"""Record the real graph, then re-run its planner on the recorded inputs: deterministically offline
(``bag_replan``) and live (the bag's sensor topics played into a fresh planner node in the run's lockstep).

One short run (6 m past a column, a pedestrian carrying UWB Tag1 off the path) through the real nodes with
the recorder; the bag is checked with an independent reader (``mcap_ros2``). The offline re-run feeds the
recorded inputs in stamp order through the planner's own queue and pipeline at the recorded steps: every
command comes out bit for bit as recorded, and the re-run is bit-identical to itself; a planner with another
speed does not repeat them and the summary says it is not the inputs; an input missing from the bag is named.
The live replay publishes, for each recorded planner step, the inputs stamped up to it and then ``/clock``,
and waits for the live planner's status (``bag_play --lockstep /iapf/status``): no wall-time luck, so the
live planner repeats every recorded command exactly, on a busy machine too. The bag also converts to a
``.rrd`` holding the planner's entities on the sim-time timeline.
"""
import threading
import time
from collections import defaultdict
from pathlib import Path

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import Twist
from mcap_ros2.reader import read_ros2_messages
from rclpy.node import Node
from rerun.chunk import RrdReader

from iapf_bringup.bags.bag_replan import planner_values, read_recording, replan, summary
from iapf_bringup.bags.bag_to_rrd import convert
from iapf_bringup.launch.graph import NodeLaunch
from iapf_bringup.launch.inprocess import run_in_process
from iapf_bringup.bags.player import BagPlayer, PlaybackOptions
from iapf_bringup.bags.rerun_mapping import TIMELINE
from iapf_common.planner_status import FaultCode, PlannerStatusFields

pytestmark = [pytest.mark.ros, pytest.mark.integration]

SCENARIO = """
name: record_replay_short
dt_s: 0.1
timeout_s: 40.0
robot:
  start: [0.0, 0.0, 0.0]
world:
  bounds: {x_m: [-3.0, 10.0], y_m: [-5.0, 5.0]}
  static_obstacles:
    - {type: circle, center: [3.0, 0.7], radius_m: 0.3}
  moving_obstacles:
    - name: pedestrian
      radius_m: 0.3
      position: [4.5, -3.5]
      motion: {type: back_and_forth, to: [6.5, -3.5], speed_mps: 0.3}
  goal:
    position: [6.0, 0.0]
"""
SPEED_MPS = 0.5
STEP_S = 0.05  # config/sim_world.yaml step_s: the recorder's clock moves in these steps
GRAPH_TOPICS = ["/clock", "/scan", "/odom", "/uwb/tag0/pose", "/uwb/tag1/pose", "/goal_pose", "/cmd_vel",
                "/joint_commands", "/sim/ground_truth"]
REPLAYED_TOPICS = ["/clock", "/scan", "/odom", "/uwb/tag0/pose", "/uwb/tag1/pose", "/goal_pose"]
INPUT_TOPICS = REPLAYED_TOPICS[1:]
REPLAY_RATE = 3.0


@pytest.fixture(scope="module")
def recording(tmp_path_factory):
    """(bag directory, InProcessRun) of one recorded episode."""
    folder = tmp_path_factory.mktemp("record_replay")
    scenario = folder / "record_replay_short.yaml"
    scenario.write_text(SCENARIO)
    run = run_in_process(str(scenario), record_dir=str(folder / "bags"), bag_name="run",
                         planner_overrides={"robot_speed_mps": SPEED_MPS}, wall_timeout_s=300.0)
    assert run.summary is not None and run.summary["outcome"] == "goal_reached", run.summary
    assert run.summary["lockstep_misses"] == 0, run.summary
    return folder / "bags" / "run", run


def bag_messages(bag_dir: Path, topics=None):
    """(topic, log_time_ns, message) in file order, read by mcap_ros2 from the bag's own definitions."""
    for file in sorted(bag_dir.glob("*.mcap")):
        for item in read_ros2_messages(str(file), topics=topics):
            yield item.channel.topic, item.log_time_ns, item.ros_msg


def stamp_ns(stamp) -> int:
    return stamp.sec * 1_000_000_000 + stamp.nanosec


def mode_of(status_array) -> str:
    return next(pair.value for pair in status_array.status[0].values if pair.key == "mode")


def test_bag_holds_the_graph_topics_logged_at_sim_time(recording):
    bag_dir, run = recording
    log_times, topics, clock_offsets_ns = [], set(), []
    for topic, log_time_ns, message in bag_messages(bag_dir):
        topics.add(topic)
        log_times.append(log_time_ns)
        if topic == "/clock":
            clock_offsets_ns.append(log_time_ns - stamp_ns(message.clock))
    assert set(GRAPH_TOPICS) <= topics, sorted(set(GRAPH_TOPICS) - topics)
    assert all(b >= a for a, b in zip(log_times, log_times[1:])), "log times go back"
    # The recorder logs at its own sim clock: a /clock message is logged at its stamp, or one step later when
    # the recorder's clock had already taken the next tick before the raw /clock callback ran.
    assert all(0 <= offset <= STEP_S * 1e9 + 1 for offset in clock_offsets_ns)
    assert sum(offset == 0 for offset in clock_offsets_ns) >= 0.5 * len(clock_offsets_ns)
    # The last message within the two steps sim_world may run ahead of the planner (1e-6: float time sums).
    assert log_times[-1] * 1e-9 == pytest.approx(run.sim_time_s, abs=2 * STEP_S + 1e-6)


def recorded_commands(bag_dir: Path):
    """[(log_time_ns, v_mps, omega_radps)] of the recorded /cmd_vel and the recorded mode sequence."""
    commands, modes = [], []
    for topic, log_time_ns, message in bag_messages(bag_dir, ["/cmd_vel", "/iapf/status"]):
        if topic == "/cmd_vel":
            commands.append((log_time_ns, message.linear.x, message.angular.z))
        else:
            modes.append(mode_of(message))
    return commands, modes


def test_the_offline_re_run_repeats_every_recorded_command_bit_for_bit_and_itself(recording):
    bag_dir, _ = recording
    values = planner_values(read_recording(bag_dir), overrides={"robot_speed_mps": SPEED_MPS})
    first, second = (replan(read_recording(bag_dir), values) for _ in range(2))
    assert len(first.times_s) > 100 and first.identical.all(), summary(first)
    assert first.cmd_vel_matches  # what the statuses name is what went out on /cmd_vel
    assert np.array_equal(first.replanned, second.replanned) and np.array_equal(first.times_s, second.times_s)
    assert not any(first.stale_topics)
    assert "0 differ" in summary(first)


def test_a_re_run_with_another_speed_differs_and_the_summary_says_it_is_not_the_inputs(recording):
    bag_dir, _ = recording
    recorded = read_recording(bag_dir)
    result = replan(recorded, planner_values(recorded, overrides={"robot_speed_mps": 0.3}))
    assert result.identical.mean() < 0.3
    text = summary(result)
    assert "the parameters or the code are not the recording's" in text and "stepped on another" not in text


def test_an_input_the_bag_lacks_is_named_with_where_the_re_run_first_differs(recording):
    """A scan removed from the recording (as a recorder that lost it would leave it): the recorded planner's
    status says which scan it stepped on, the re-run had an older one; the summary names /scan and the step."""
    bag_dir, _ = recording
    recorded = read_recording(bag_dir)
    scans = [r for r in recorded.readings if r.kind == "scan"]
    lost = scans[len(scans) // 2]
    recorded.readings.remove(lost)
    result = replan(recorded, planner_values(recorded, overrides={"robot_speed_mps": SPEED_MPS}))
    stale = [(t, topics["/scan"]) for t, topics in zip(result.times_s, result.stale_topics) if "/scan" in topics]
    assert stale and stale[0][0] == pytest.approx(lost.t_s) and stale[0][1][0] == lost.t_ns
    assert not result.identical.all() and result.identical[:np.flatnonzero(result.times_s >= lost.t_s)[0]].all()
    assert f"/scan: at {len(stale)} steps the recorded planner stepped on another sample" in summary(result)


def replay_into_planner(ros_context, executor, bag_dir: Path, planner_overrides: dict, lockstep: bool = True,
                        loop_until=None):
    """Replay the bag's inputs into a new live planner: in the run's lockstep (``bag_play --lockstep
    /iapf/status``), or as ``ros2 bag play`` would with the recorded /clock (``--loop`` until
    ``loop_until(planner)`` holds, when given); its [(t_ns, v, omega)], modes and statuses.

    The planner publishes /cmd_vel then /iapf/status (stamped with the step's sim time) at each step, so the
    n-th command belongs to the n-th status.
    """
    launch = NodeLaunch("iapf_planner", "iapf_planner.planner_node", "iapf_planner.planner_node:PlannerNode",
                        {"algorithm": "iapf", "robot_speed_mps": SPEED_MPS, **planner_overrides})
    planner = launch.build(ros_context)
    listener = Node("replay_listener", context=ros_context)
    twists, statuses = [], []
    listener.create_subscription(Twist, "/cmd_vel", twists.append, 1000)
    listener.create_subscription(DiagnosticArray, "/iapf/status", statuses.append, 1000)
    player_node = Node("bag_player", context=ros_context)
    options = (PlaybackOptions(topics=INPUT_TOPICS, lockstep_topic="/iapf/status") if lockstep else
               PlaybackOptions(rate=REPLAY_RATE, topics=REPLAYED_TOPICS, loop=loop_until is not None))
    player = BagPlayer(player_node, str(bag_dir), options)
    for node in (planner, listener, player_node):
        executor.add_node(node)
    stop = threading.Event()
    spinner = threading.Thread(target=lambda: [executor.spin_once(timeout_sec=0.01)
                                               for _ in iter(stop.is_set, True)])
    spinner.start()
    try:
        deadline = time.monotonic() + 20.0
        while any(player_node.count_subscribers(topic) == 0 for topic in INPUT_TOPICS + ["/clock"]):
            assert time.monotonic() < deadline, "the planner did not subscribe"
            time.sleep(0.02)
        report = player.play(should_stop=lambda: loop_until is not None and loop_until(planner))
        answered = report.clock_ticks if lockstep else 1  # in the lockstep the planner answered every tick
        deadline = time.monotonic() + 20.0
        while (len(twists) != len(statuses) or len(statuses) < answered) and time.monotonic() < deadline:
            time.sleep(0.02)
    finally:
        stop.set()
        spinner.join()
        for node in (planner, listener, player_node):
            executor.remove_node(node)
            node.destroy_node()
    assert not report.truncated
    if lockstep:
        assert len(twists) == len(statuses)
    else:  # a step still in flight when a looped replay was stopped: its twist may have come, its status not
        del twists[len(statuses):]
    commands = [(stamp_ns(status.header.stamp), twist.linear.x, twist.angular.z)
                for twist, status in zip(twists, statuses)]
    return commands, [mode_of(status) for status in statuses], statuses


def test_replayed_sensor_data_makes_a_live_planner_repeat_the_recorded_commands(recording, ros_context, executor):
    """In the run's lockstep the live planner gets, at each recorded step, exactly the inputs of that step,
    whatever the load: every command comes out as recorded (bit for bit), with the same modes."""
    bag_dir, _ = recording
    recorded, recorded_modes = recorded_commands(bag_dir)
    replayed, replayed_modes, _ = replay_into_planner(ros_context, executor, bag_dir, {})
    assert len(recorded) > 100
    assert [command[1:] for command in replayed] == [command[1:] for command in recorded]
    assert replayed_modes == recorded_modes and "goal" in recorded_modes


def test_replay_into_a_planner_with_another_speed_does_not_match(recording, ros_context, executor):
    bag_dir, _ = recording
    recorded, _ = recorded_commands(bag_dir)
    replayed, _, _ = replay_into_planner(ros_context, executor, bag_dir, {"robot_speed_mps": 0.3})
    assert len(replayed) == len(recorded)
    assert np.mean([a[1:] == b[1:] for a, b in zip(replayed, recorded)]) < 0.3


def test_a_looped_replay_turns_the_clock_back_and_the_planner_holds_then_drives_again(recording, ros_context,
                                                                                     executor):
    """``--loop``: the clock jumps back to the bag's start; the planner clears its history, commands zero until
    fresh data arrives in the new timeline, then drives again, without crashing."""
    bag_dir, _ = recording

    def second_pass_under_way(planner):
        return planner.pipeline.clock_jumps >= 1 and planner.last_step_t_s > 5.0

    commands, _, statuses = replay_into_planner(ros_context, executor, bag_dir, {}, lockstep=False,
                                                loop_until=second_pass_under_way)
    stamps_s = np.array([stamp_ns(status.header.stamp) for status in statuses]) * 1e-9
    jump = int(np.flatnonzero(np.diff(stamps_s) < 0)[0]) + 1
    values = {kv.key: kv.value for kv in statuses[jump].status[0].values}
    assert FaultCode.CLOCK_JUMPED_BACK in PlannerStatusFields.from_key_values(values).fault_codes
    assert values["clock_jumps"] == "1"
    assert commands[jump][1:] == (0.0, 0.0)
    assert max(v for _, v, _ in commands[jump:]) > 0.3  # driving again in the second pass


def test_bag_converts_to_rrd_with_the_planner_entities_on_sim_time(recording, tmp_path):
    bag_dir, run = recording
    report = convert(bag_dir, tmp_path / "run.rrd")
    assert report.logged > 1000 and not report.truncated
    rows, timelines = defaultdict(int), defaultdict(set)
    for chunk in RrdReader(report.rrd_path).stream():
        rows[chunk.entity_path] += chunk.num_rows
        timelines[chunk.entity_path].update(chunk.timeline_names)
    steps = run.sim_time_s / 0.1  # the planner's control period
    for entity in ("/world/forces/total", "/world/virtual_target", "/plots/v", "/plots/mode"):
        assert rows[entity] >= 0.9 * steps, (entity, rows[entity], steps)
        assert TIMELINE in timelines[entity], entity
    assert rows["/world/potential"] >= 2
