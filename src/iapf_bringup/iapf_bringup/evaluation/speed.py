"""Speed measurements shared by ``benchmark_suite`` (its results page) and ``benchmarks/``: the IK cost of both
legs per control step and the real-time factor of the in-process node graph, each in one call, and the cost per
call of a function; and the suite's whole speed section in one go (:func:`measure_speed`: planner step costs,
headless batch throughput with 1 and 2 workers, IK cost, in-process graph).
"""
from __future__ import annotations

import dataclasses
import time
from typing import Sequence

import numpy as np

from hybrid_leg_kinematics.gait import GaitParams, SteppingGait
from hybrid_leg_kinematics.geometry import RobotGeometry
from hybrid_leg_kinematics.parallel_leg_ik import ParallelLegIk
from hybrid_leg_kinematics.params import PARAMETERS as KINEMATICS_PARAMETERS
from hybrid_leg_kinematics.configuration import RULES as KINEMATICS_RULES
from iapf_common.dds import DomainClaim, isolate_this_process
from iapf_common.parameters import validate
from iapf_planner.baselines.dwa import DwaLimits, DwaParams, DwaPlanner
from iapf_planner.params import default_params
from iapf_planner.potential.planner import Planner, PlannerInput

from iapf_bringup.evaluation.engine import open_engine
from iapf_bringup.evaluation.harness import Episode, run_episodes

CONTROL_PERIOD_S = 0.1
"""The planner's and the kinematics node's control period (paper: 0.1 s sampling time)."""
STEP_PLANNERS = ("apf", "iapf", "dwa")
"""Local planners timed alone (IAPF + guidance steps the IAPF; the guidance's own cost is measured in the
episodes, column ``guidance_pct``)."""
THROUGHPUT_WORLDS = ("corridor_0", "corridor_1", "crowd_0", "crowd_1", "clutter_0", "clutter_1")
THROUGHPUT_SIM_S = 30.0
WARM_UP_SIM_S = 2.0
GRAPH_SCENARIO = "u_trap_5_3"


def microseconds_per_call(function, arguments, passes: int = 5) -> float:
    """Mean time per call (us) of ``function(*argument)`` over ``arguments``, the fastest of ``passes`` passes
    (robust to a shared machine)."""
    best_s = float("inf")
    for _ in range(passes):
        start = time.perf_counter()
        for argument in arguments:
            function(*argument)
        best_s = min(best_s, time.perf_counter() - start)
    return 1e6 * best_s / len(arguments)


def ik_step_times_s(steps: int = 600) -> np.ndarray:
    """Wall time (s) of one closed-loop Pinocchio IK of both legs per step of the foot-mode gait (warm-started,
    0.1 m/s forward, 0.1 rad/s turn), for ``steps`` control steps. Raises if any solve fails."""
    values = validate(KINEMATICS_PARAMETERS, {}, KINEMATICS_RULES)
    geometry = RobotGeometry.from_values(values)
    ik = ParallelLegIk(geometry, values["ik.tolerance"], values["ik.max_iterations"])
    gait = SteppingGait(GaitParams.from_values(values), {leg: g.home_pose for leg, g in geometry.legs.items()})
    times = []
    for k in range(steps):
        targets = gait.step(k * CONTROL_PERIOD_S, 0.1, 0.1)
        contact_z = {leg: targets.lift_m[leg] - values["body_height_m"] for leg in geometry.legs}
        began = time.perf_counter()
        results = ik.solve(targets.arch_poses, contact_z)
        times.append(time.perf_counter() - began)
        failed = [r.message for r in results.values() if not r.ok]
        if failed:
            raise RuntimeError(f"IK failed at step {k}: {failed}")
    return np.array(times)


def in_process_graph_run(scenario: str = "u_trap_5_3", wall_timeout_s: float = 600.0):
    """One episode of ``scenario`` through every node on one executor (:func:`iapf_bringup.launch.inprocess.run_in_process`)
    on a ROS domain claimed for the run; its :class:`~iapf_bringup.launch.inprocess.InProcessRun`."""
    from iapf_bringup.launch.inprocess import run_in_process  # rclpy only for this measurement

    claim = DomainClaim()
    try:
        isolate_this_process(claim.domain_id)
        return run_in_process(scenario, wall_timeout_s=wall_timeout_s)
    finally:
        claim.release()


def ring_points(count: int, rng: np.random.Generator) -> np.ndarray:
    """A lidar-like ring of walls 1.2-2.4 m around the origin (as benchmarks/bench_planner.py)."""
    angles = np.linspace(-np.pi, np.pi, count, endpoint=False)
    ranges = 1.8 + 0.6 * np.sin(3.0 * angles) + rng.normal(0.0, 0.01, count)
    return np.column_stack([ranges * np.cos(angles), ranges * np.sin(angles)])


def _step_planner(planner: str):
    params = default_params(algorithm="iapf" if planner == "dwa" else planner)
    if planner == "dwa":
        return DwaPlanner(DwaParams.from_values({}), DwaLimits.from_planner_params(params))
    return Planner(params)


def step_costs_ms(point_counts: Sequence[int] = (360, 1440), steps: int = 200) -> dict[int, dict[str, float]]:
    """Median wall time (ms) of one step of each of :data:`STEP_PLANNERS` on a ring of ``count`` points, per
    count."""
    rng = np.random.default_rng(0)
    costs = {}
    for count in point_counts:
        points = ring_points(count, rng)
        costs[count] = {}
        for planner in STEP_PLANNERS:
            stepper, times = _step_planner(planner), []
            for k in range(steps):
                inputs = PlannerInput(0.1 * k, np.zeros(2), 0.0, np.array([0.2, 0.0]), np.zeros(2),
                                      np.array([20.0, 1.0]), np.zeros(2), np.zeros(2), points,
                                      np.zeros_like(points), np.zeros_like(points))
                began = time.perf_counter()
                stepper.step(inputs)
                times.append(time.perf_counter() - began)
            costs[count][planner] = 1e3 * float(np.median(times))
    return costs


def throughput_worlds_per_min(jobs: int, names: Sequence[str] = THROUGHPUT_WORLDS) -> float:
    """Worlds per wall minute: each of ``names`` run for :data:`THROUGHPUT_SIM_S` sim seconds with IAPF, on
    ``jobs`` workers (1: this process, more: a Dask LocalCluster). Not counted: the cluster's start-up and its
    workers' warm-up (imports, the kernels' cache), a short episode of two worlds per worker first; counted,
    they were worth more than the six worlds themselves, and 2 workers measured 0.45x of 1."""
    episodes = [Episode(name, "iapf", timeout_s=THROUGHPUT_SIM_S) for name in names]
    warm_up = [Episode(name, "iapf", timeout_s=WARM_UP_SIM_S) for name in names[:2 * jobs]]
    with open_engine(jobs) as engine:
        run_episodes(warm_up, engine, progress=False, label="warm-up")
        began = time.perf_counter()
        run_episodes(episodes, engine, progress=False, label="throughput")
        return 60.0 * len(names) / (time.perf_counter() - began)


@dataclasses.dataclass
class SpeedFigures:
    """The speed measurements of one suite run (see :func:`measure_speed`)."""

    costs: dict[int, dict[str, float]]
    throughput: dict[int, float]
    throughput_worlds: int
    ik_times_s: np.ndarray
    graph_scenario: str
    graph_sim_s: float
    graph_wall_s: float
    graph_outcome: str


def measure_speed(quick: bool) -> SpeedFigures:
    """Planner step costs, batch throughput, IK cost and the in-process graph's real-time factor, in one go."""
    costs = step_costs_ms(steps=50 if quick else 200)
    names = THROUGHPUT_WORLDS[:2] if quick else THROUGHPUT_WORLDS
    throughput = {jobs: throughput_worlds_per_min(jobs, names) for jobs in (1, 2)}
    ik_times_s = ik_step_times_s(100 if quick else 600)
    graph = in_process_graph_run(GRAPH_SCENARIO)
    outcome = graph.summary["outcome"] if graph.summary else "wall timeout"
    return SpeedFigures(costs, throughput, len(names), ik_times_s, GRAPH_SCENARIO, graph.sim_time_s,
                        graph.wall_time_s, outcome)
