"""Watch a running graph from outside: the robot's ground truth and the episode end, like ``ros2 topic echo``.

:class:`GroundTruthProbe` is a small rclpy node on a private Context, spun on a thread of its own, that keeps
every ``/sim/ground_truth`` sample (sim time, position, speed) and the episode summary sim_world sends on
``/sim/events`` in a :class:`RunObservation` (with ``planner_status``, also every fault code the planner reported on
``/iapf/status``). Fault tests wait on that observation ("the robot has stopped",
"the episode ended"). Run as a module it prints one JSON line per sample and one for the episode end, so a
test can watch a graph in another network namespace through the probe's stdout
(:func:`follow_probe_output`):

    python -m iapf_bringup.launch.graph_probe --domain-id 7
"""
from __future__ import annotations

import argparse
import json
import math
import sys
import threading
import time
from dataclasses import dataclass
from typing import Callable, Iterable, Optional

from iapf_common.planner_status import FaultCode, PlannerStatusFields

SAMPLES_KEPT = 20000


@dataclass(frozen=True)
class TruthSample:
    """One ground-truth sample: sim time, position (map frame) and body speeds, with the wall time it came."""

    t_s: float
    x_m: float
    y_m: float
    v_mps: float
    omega_radps: float
    wall_s: float


class RunObservation:
    """Thread-safe record of what the probe saw; ``wait_until`` blocks on a condition over it."""

    def __init__(self) -> None:
        self._condition = threading.Condition()
        self.samples: list[TruthSample] = []
        self.summary: Optional[dict] = None
        self.planner_fault_codes: set[FaultCode] = set()

    def add_sample(self, t_s: float, x_m: float, y_m: float, v_mps: float, omega_radps: float) -> None:
        with self._condition:
            self.samples.append(TruthSample(t_s, x_m, y_m, v_mps, omega_radps, time.monotonic()))
            del self.samples[:-SAMPLES_KEPT]
            self._condition.notify_all()

    def add_planner_faults(self, codes: Iterable[FaultCode]) -> None:
        with self._condition:
            self.planner_fault_codes.update(codes)
            self._condition.notify_all()

    def set_summary(self, summary: dict) -> None:
        with self._condition:
            self.summary = summary
            self._condition.notify_all()

    @property
    def latest(self) -> Optional[TruthSample]:
        with self._condition:
            return self.samples[-1] if self.samples else None

    def since_wall(self, wall_s: float) -> list[TruthSample]:
        """The samples that arrived after the monotonic wall time ``wall_s``."""
        with self._condition:
            return [sample for sample in self.samples if sample.wall_s > wall_s]

    def wait_until(self, condition: Callable[["RunObservation"], bool], timeout_s: float) -> bool:
        """Wait until ``condition(self)`` holds (re-checked on every new sample); False on timeout."""
        deadline = time.monotonic() + timeout_s
        with self._condition:
            while not condition(self):
                remaining = deadline - time.monotonic()
                if remaining <= 0.0:
                    return False
                self._condition.wait(min(remaining, 0.5))
            return True

    def stopped_for(self, sim_s: float, speed_tolerance_mps: float = 1e-3) -> bool:
        """The robot's ground-truth speed has been below the tolerance for the last ``sim_s`` of sim time."""
        with self._condition:
            if not self.samples:
                return False
            end_s = self.samples[-1].t_s
            recent = [s for s in self.samples if s.t_s >= end_s - sim_s]
            return (end_s - recent[0].t_s >= sim_s - 1e-9 and
                    all(abs(s.v_mps) < speed_tolerance_mps for s in recent))


def _summary_from_events(message) -> Optional[dict]:
    for status in message.status:
        if status.name == "sim_world/episode":
            return {item.key: json.loads(item.value) for item in status.values}
    return None


class GroundTruthProbe:
    """The probe node on ``domain_id``, spinning on a daemon thread until :meth:`close`; ``planner_status``: also
    collect the planner's fault codes."""

    def __init__(self, domain_id: int, observation: Optional[RunObservation] = None,
                 on_sample: Optional[Callable[[TruthSample], None]] = None, planner_status: bool = False) -> None:
        import rclpy
        from diagnostic_msgs.msg import DiagnosticArray
        from nav_msgs.msg import Odometry
        from rclpy.context import Context
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.qos import QoSProfile, ReliabilityPolicy

        self.observation = observation or RunObservation()
        self._on_sample = on_sample
        self._context = Context()
        rclpy.init(context=self._context, domain_id=domain_id)
        self._node = rclpy.create_node("graph_probe", context=self._context)
        reliable = QoSProfile(depth=50, reliability=ReliabilityPolicy.RELIABLE)
        self._node.create_subscription(Odometry, "/sim/ground_truth", self._on_ground_truth, reliable)
        self._node.create_subscription(DiagnosticArray, "/sim/events", self._on_events, reliable)
        if planner_status:
            self._node.create_subscription(DiagnosticArray, "/iapf/status", self._on_planner_status, reliable)
        self._executor = SingleThreadedExecutor(context=self._context)
        self._executor.add_node(self._node)
        self._thread = threading.Thread(target=self._spin, daemon=True)
        self._thread.start()

    def _spin(self) -> None:
        from rclpy.executors import ExternalShutdownException

        try:
            while self._context.ok():
                self._executor.spin_once(timeout_sec=0.1)
        except ExternalShutdownException:
            pass

    def _on_ground_truth(self, message) -> None:
        stamp = message.header.stamp
        twist = message.twist.twist
        self.observation.add_sample(stamp.sec + stamp.nanosec * 1e-9, message.pose.pose.position.x,
                                    message.pose.pose.position.y, twist.linear.x, twist.angular.z)
        if self._on_sample is not None:
            self._on_sample(self.observation.latest)

    def _on_events(self, message) -> None:
        summary = _summary_from_events(message)
        if summary is not None:
            self.observation.set_summary(summary)

    def _on_planner_status(self, message) -> None:
        if message.status:
            values = {item.key: item.value for item in message.status[0].values}
            self.observation.add_planner_faults(PlannerStatusFields.from_key_values(values).fault_codes)

    def close(self) -> None:
        self._context.try_shutdown()
        self._thread.join(timeout=5.0)
        self._node.destroy_node()

    def __enter__(self) -> "GroundTruthProbe":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def follow_probe_output(lines: Iterable[str], observation: RunObservation) -> None:
    """Feed the JSON lines of a probe process into ``observation`` (other lines, e.g. logs, are ignored)."""
    for line in lines:
        try:
            item = json.loads(line)
        except json.JSONDecodeError:
            continue
        if not isinstance(item, dict):
            continue
        if "episode" in item:
            observation.set_summary(item["episode"])
        elif {"t_s", "x_m", "y_m", "v_mps", "omega_radps"} <= set(item):
            observation.add_sample(item["t_s"], item["x_m"], item["y_m"], item["v_mps"], item["omega_radps"])


def main(argv: Optional[list[str]] = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--domain-id", type=int, required=True)
    args = parser.parse_args(argv)

    def emit(item: dict) -> None:
        sys.stdout.write(json.dumps(item) + "\n")
        sys.stdout.flush()

    def print_sample(sample: TruthSample) -> None:
        emit({"t_s": sample.t_s, "x_m": sample.x_m, "y_m": sample.y_m, "v_mps": sample.v_mps,
              "omega_radps": sample.omega_radps})

    probe = GroundTruthProbe(args.domain_id, on_sample=print_sample)
    try:
        probe.observation.wait_until(lambda seen: seen.summary is not None, math.inf)
        emit({"episode": probe.observation.summary})
    except KeyboardInterrupt:
        pass
    finally:
        probe.close()


if __name__ == "__main__":
    main()
