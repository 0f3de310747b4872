"""Node-test fixtures: waiting for a simulated sensor's report of a sim step (instead of spinning for a while)."""
import time

import pytest


class SensorReports:
    """The ``/sim/sensor_ticks`` reports seen on a private node; :meth:`wait` spins until a step's report and
    the samples it names have arrived."""

    def __init__(self, ros_context, executor):
        from diagnostic_msgs.msg import DiagnosticArray
        from rclpy.node import Node

        self.executor = executor
        self.node = Node("sensor_reports", context=ros_context)
        self.published: dict[int, set[str]] = {}
        self.node.create_subscription(DiagnosticArray, "/sim/sensor_ticks", self._on_report, 100)
        executor.add_node(self.node)

    def _on_report(self, message) -> None:
        values = {kv.key: kv.value for kv in message.status[0].values}
        stamp = message.header.stamp
        self.published[stamp.sec * 1_000_000_000 + stamp.nanosec] = set(values["published"].split())

    def matched(self, publisher_count=1) -> bool:
        return self.node.count_publishers("/sim/sensor_ticks") >= publisher_count

    def wait(self, t_ns: int, received: dict, timeout_s: float = 20.0) -> set[str]:
        """Spin until the report of ``t_ns`` and, for each topic it names that ``received`` (topic -> list of
        messages) tracks, a message stamped ``t_ns`` have arrived; the topics published at the step."""
        def stamped(message):
            return message.header.stamp.sec * 1_000_000_000 + message.header.stamp.nanosec == t_ns

        def arrived():
            topics = self.published.get(t_ns)
            return topics is not None and all(any(stamped(m) for m in received[topic])
                                               for topic in topics if topic in received)

        deadline = time.monotonic() + timeout_s
        while not arrived():
            assert time.monotonic() < deadline, f"no sensor report of t = {t_ns * 1e-9} s in time"
            self.executor.spin_once(timeout_sec=0.01)
        return self.published[t_ns]


@pytest.fixture
def sensor_reports(ros_context, executor):
    return SensorReports(ros_context, executor)
