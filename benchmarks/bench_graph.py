"""Full node graph speed: real-time factor in-process and as processes, and scan-to-Twist latency.

    python benchmarks/bench_graph.py [--scenario u_trap_5_3]

1. In-process: every node on one executor (iapf_bringup.launch.inprocess), as fast as lockstep allows.
2. Processes: one process per node (iapf_bringup.launch.launch_graph), as fast as lockstep allows; reported with
   start-up and shutdown included, and over the run alone (from the planner's first /iapf/status to its last:
   until the planner's first step sim_world runs at real time, so start-up weighs on a short episode).
3. Latency: the process graph paced at real time (real_time_factor 1); a probe node on the same ROS domain
   takes the wall time of each /scan it receives and of the first /iapf/status whose ``scan_stamp_s`` is that
   scan's stamp (the planner publishes the Twist just before that status, so this bounds the scan-to-Twist
   latency from above), reported as a fraction of the scan period. Without the lockstep the scan reaches the
   planner after its clock tick and is stepped at once (the planner's own reaction, as on a robot); with it
   the planner steps at the tick sim_world publishes once every sensor has reported the step (the lockstep's
   round trip; sim time does not move meanwhile).
Real-time factor = simulated seconds / wall seconds of the episode (start-up excluded for in-process).
"""
from __future__ import annotations

import argparse
import os
import threading
import time

import numpy as np
import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import LaserScan

from iapf_bringup.launch import launch_graph
from iapf_bringup.launch.inprocess import run_in_process
from iapf_common.dds import DomainClaim, isolate_this_process


def stamp_s(stamp) -> float:
    """Seconds of a builtin_interfaces/Time, computed as the planner does (its status prints the same digits)."""
    return (stamp.sec * 1_000_000_000 + stamp.nanosec) * 1e-9


class GraphProbe(Node):
    """Wall arrival time of each /scan and of the first planner status stepped on it; wall and sim time of the
    first and the last /iapf/status."""

    def __init__(self, context):
        super().__init__("graph_probe", context=context)
        self.scan_arrivals_s: dict[str, float] = {}  # scan stamp (as the status prints it) -> wall arrival
        self.latencies_s = []
        self.scan_period_s = None
        self.first_status: tuple[float, float] | None = None
        self.last_status: tuple[float, float] | None = None
        self.create_subscription(LaserScan, "/scan", self._on_scan, qos_profile_sensor_data)
        self.create_subscription(DiagnosticArray, "/iapf/status", self._on_status, 10)

    def _on_status(self, message: DiagnosticArray) -> None:
        now_s = time.perf_counter()
        self.last_status = (now_s, stamp_s(message.header.stamp))
        self.first_status = self.first_status or self.last_status
        values = {kv.key: kv.value for status in message.status for kv in status.values}
        arrival_s = self.scan_arrivals_s.pop(values.get("scan_stamp_s"), None)
        if arrival_s is not None:
            self.latencies_s.append(now_s - arrival_s)

    def run_real_time_factor(self) -> float:
        """Sim seconds per wall second from the planner's first status to its last."""
        (wall_0, sim_0), (wall_1, sim_1) = self.first_status, self.last_status
        return (sim_1 - sim_0) / (wall_1 - wall_0)

    def _on_scan(self, message: LaserScan) -> None:
        self.scan_arrivals_s[f"{stamp_s(message.header.stamp):.9f}"] = time.perf_counter()
        self.scan_period_s = message.scan_time


def probed_process_run(scenario: str, domain_id: int, real_time_factor: float,
                       sim_overrides: dict | None = None) -> tuple[GraphProbe, dict]:
    """The process graph of ``scenario`` with a :class:`GraphProbe` on its domain; the probe and the summary."""
    context = Context()
    rclpy.init(context=context, domain_id=domain_id)
    probe = GraphProbe(context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(probe)
    spinning = threading.Event()
    spinning.set()

    def spin():
        while spinning.is_set():
            executor.spin_once(timeout_sec=0.05)

    thread = threading.Thread(target=spin, daemon=True)
    thread.start()
    try:
        summary = launch_graph.run(scenario, record_dir=None, real_time_factor=real_time_factor, wall_timeout_s=900,
                                   sink=open(os.devnull, "w"), domain_id=domain_id, sim_overrides=sim_overrides)
    finally:
        spinning.clear()
        thread.join()
        probe.destroy_node()
        context.try_shutdown()
    return probe, summary


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--scenario", default="u_trap_5_3")
    parser.add_argument("--latency-scenario", default="collinear_5_3")
    args = parser.parse_args()
    claim = DomainClaim()
    isolate_this_process(claim.domain_id)

    run = run_in_process(args.scenario, wall_timeout_s=600)
    print(f"in-process graph, {args.scenario}: {run.sim_time_s:.1f} sim s in {run.wall_time_s:.1f} wall s "
          f"-> real-time factor {run.real_time_factor:.1f}x (outcome {run.summary['outcome']})")

    started = time.monotonic()
    probe, summary = probed_process_run(args.scenario, claim.domain_id, real_time_factor=0.0)
    wall_s = time.monotonic() - started
    print(f"process graph,   {args.scenario}: {summary['sim_time_s']:.1f} sim s in {wall_s:.1f} wall s "
          f"(start-up and shutdown included) -> real-time factor {summary['sim_time_s'] / wall_s:.1f}x; "
          f"from the planner's first step to its last {probe.run_real_time_factor():.1f}x "
          f"(outcome {summary['outcome']})")

    for lockstep in (False, True):
        probe, summary = probed_process_run(args.latency_scenario, claim.domain_id, real_time_factor=1.0,
                                            sim_overrides={"lockstep": lockstep})
        latencies, scan_period_s = np.array(probe.latencies_s), probe.scan_period_s
        print(f"scan-to-Twist latency, process graph at real time, lockstep {'on' if lockstep else 'off'}, "
              f"{args.latency_scenario} ({len(latencies)} scans): median {np.median(latencies) * 1e3:.2f} ms, "
              f"p95 {np.percentile(latencies, 95) * 1e3:.2f} ms = {np.median(latencies) / scan_period_s:.1%} / "
              f"{np.percentile(latencies, 95) / scan_period_s:.1%} of the {scan_period_s * 1e3:.0f} ms scan period")
    claim.release()


if __name__ == "__main__":
    main()
