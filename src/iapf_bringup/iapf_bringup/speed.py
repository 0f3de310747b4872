"""Speed measurements shared by ``benchmark_suite`` (its results page) and ``benchmarks/``: the IK cost of both
legs per control step and the real-time factor of the in-process node graph, each in one call, and the cost per
call of a function.
"""
from __future__ import annotations

import time

import numpy as np

from hybrid_leg_kinematics.gait import GaitParams, SteppingGait
from hybrid_leg_kinematics.geometry import RobotGeometry
from hybrid_leg_kinematics.parallel_leg_ik import ParallelLegIk
from hybrid_leg_kinematics.params import PARAMETERS as KINEMATICS_PARAMETERS
from hybrid_leg_kinematics.params import RULES as KINEMATICS_RULES
from iapf_common.dds import DomainClaim, isolate_this_process
from iapf_common.parameters import validate

CONTROL_PERIOD_S = 0.1
"""The planner's and the kinematics node's control period (paper: 0.1 s sampling time)."""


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
    """One episode of ``scenario`` through every node on one executor (:func:`iapf_bringup.inprocess.run_in_process`)
    on a ROS domain claimed for the run; its :class:`~iapf_bringup.inprocess.InProcessRun`."""
    from iapf_bringup.inprocess import run_in_process  # rclpy only for this measurement

    claim = DomainClaim()
    try:
        isolate_this_process(claim.domain_id)
        return run_in_process(scenario, wall_timeout_s=wall_timeout_s)
    finally:
        claim.release()
