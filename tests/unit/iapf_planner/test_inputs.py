"""The planner's input queue: whatever order the messages arrive in, the pipeline is fed in one order, so a
step depends only on which messages came before it (what makes graph runs and bag re-runs repeatable)."""
import math
import random
from types import SimpleNamespace

import numpy as np

from iapf_common.parameters import validate
from iapf_planner.inputs import CONVERTERS, InputQueue, stamps_s
from iapf_planner.params import PLANNER_PARAMETERS, PLANNER_RULES, PlannerParams
from iapf_planner.pipeline import NavigationPipeline


def stamp(t_s):
    nanoseconds = int(round(t_s * 1e9))
    return SimpleNamespace(sec=nanoseconds // 1_000_000_000, nanosec=nanoseconds % 1_000_000_000)


def header(t_s):
    return SimpleNamespace(stamp=stamp(t_s))


def odometry(t_s, x_m):  # the fields of nav_msgs/Odometry the planner reads, as a bag decoder gives them
    pose = SimpleNamespace(position=SimpleNamespace(x=x_m, y=0.0), orientation=SimpleNamespace(x=0.0, y=0.0, z=0.0,
                                                                                             w=1.0))
    return SimpleNamespace(header=header(t_s), pose=SimpleNamespace(pose=pose),
                           twist=SimpleNamespace(twist=SimpleNamespace(linear=SimpleNamespace(x=0.2))))


def fix(t_s, x_m, y_m=0.0):
    covariance = np.diag([0.01, 0.01, 1e6, 1e6, 1e6, 1e6]).ravel().tolist()
    return SimpleNamespace(header=header(t_s), pose=SimpleNamespace(
        pose=SimpleNamespace(position=SimpleNamespace(x=x_m, y=y_m)), covariance=covariance))


def goal(t_s, x_m):
    return SimpleNamespace(header=header(t_s), pose=SimpleNamespace(position=SimpleNamespace(x=x_m, y=1.0)))


def scan(t_s, wall_m):
    angles = np.radians(np.arange(360) - 180.0)
    ranges = np.where(np.abs(angles) < 0.3, wall_m / np.cos(angles), np.inf)
    return SimpleNamespace(header=header(t_s), ranges=ranges.tolist(), angle_min=-math.pi,
                           angle_increment=math.radians(1.0), angle_max=math.pi - math.radians(1.0),
                           range_min=0.15, range_max=5.0)


def messages():
    """(kind, message) of 1 s of a graph run: odometry every 0.05 s, Tag0/Tag1 and goal every 0.1 s, scans at
    the lidar's 6 Hz; the robot moves +x at 0.2 m/s toward a wall."""
    items = []
    for step in range(21):
        t_s = 0.05 * step
        items.append(("odom", odometry(t_s, 0.2 * t_s)))
        if step % 2 == 0:
            noise_m = 0.05 * (-1) ** (step // 2)  # a noisy fix: the fusion's result depends on the feeding order
            items += [("tag0", fix(t_s, 0.2 * t_s + noise_m, -noise_m)), ("tag1", fix(t_s, 3.0, 2.0 - 0.3 * t_s)),
                      ("goal", goal(t_s, 5.0))]
        if step in (4, 7, 10, 14, 17, 20):
            items.append(("scan", scan(t_s, 3.0 - 0.2 * t_s)))
    return items


def run(items, step_times):
    """Feed ``items`` through a queue, stepping at ``step_times`` on everything stamped up to each."""
    pipeline = NavigationPipeline(PlannerParams.from_values(validate(PLANNER_PARAMETERS, {}, PLANNER_RULES)))
    queue, commands, fed = InputQueue(), [], 0
    readings = [CONVERTERS[kind](message) for kind, message in items]
    for t_s in step_times:
        due = [r for r in readings[fed:] if r.t_s <= t_s + 1e-9]
        for reading in due:
            queue.add(reading)
        fed += len(due)
        queue.apply(pipeline)
        result = pipeline.step(t_s)
        commands.append((result.cmd_v_mps, result.cmd_omega_radps,
                         *(() if result.robot_xy is None else result.robot_xy)))
    return commands, dict(queue.stamps_ns)


def test_the_pipeline_is_fed_in_one_order_whatever_the_arrival_order_within_a_step():
    items = messages()
    steps = [0.1 * k for k in range(1, 11)] + [0.35, 0.85]
    steps.sort()
    reference, stamps = run(items, steps)
    assert any(v > 0.0 for v, *_ in reference)  # it drives: the comparison is not between two holds
    for seed in range(5):
        by_step = {}
        for kind, message in items:  # shuffle within the messages each step takes, as the executor may
            t_s = message.header.stamp.sec + message.header.stamp.nanosec * 1e-9
            by_step.setdefault(min(s for s in steps if s >= t_s - 1e-9), []).append((kind, message))
        shuffled = []
        for _, group in sorted(by_step.items()):
            random.Random(seed).shuffle(group)
            shuffled += group
        assert run(shuffled, steps) == (reference, stamps)


def test_sim_worlds_repeated_start_changes_nothing_and_the_stamps_name_the_latest_of_each_topic():
    items = messages()
    steps = [0.1 * k for k in range(1, 11)]
    start = [item for item in items[:4] if item[0] in ("odom", "goal")]
    repeated = start * 4 + items  # sim_world repeats its t = 0 (odometry, goal) while it waits for the graph
    assert run(repeated, steps)[0] == run(items, steps)[0]
    _, stamps = run(items, steps)
    topics = {"odom": "/odom", "tag0": "/uwb/tag0/pose", "goal": "/goal_pose", "tag1": "/uwb/tag1/pose",
              "scan": "/scan"}
    assert stamps_s(stamps, topics) == {"/odom": 1.0, "/uwb/tag0/pose": 1.0, "/goal_pose": 1.0, "/uwb/tag1/pose": 1.0,
                                        "/scan": 1.0}
