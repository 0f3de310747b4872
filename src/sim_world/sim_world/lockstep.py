"""sim_world's lockstep: when a step's ``/clock`` may go out and when the next step may be taken.

Pure (no rclpy): the node feeds it what it sees (its own publications, the sensors' tick reports, the
planner's status, drive commands, the ROS graph) with the wall time, and asks two questions. Each sim step
``t`` goes through two waits, so that every node computes on exactly the data of ``t``, however the processes
are scheduled:

1. **sensing**: sim_world has published the world at ``t`` (``/sim/ground_truth``, ``/odom``, ``/goal_pose``)
   but not yet the clock. Each simulated sensor samples the world on that ground truth if a sample is due
   (:class:`iapf_common.schedule.PeriodicSchedule`), publishes it, and reports the tick on
   ``/sim/sensor_ticks`` with the topics it published and its period. The clock of ``t`` goes out when every
   sensor with a sample due at ``t`` (counted as the sensor counts) has reported ``t``, so the sensor data of
   ``t`` were all published before the clock reached ``t``; at a step where no sample is due it goes out at
   once.
2. **planning**: the clock of ``t`` is out. If the planner steps at ``t`` (a control instant, or a sample on
   a ``step_topics`` topic such as ``/scan`` came at ``t``) the next step waits for its ``/iapf/status``
   stamped ``t`` and a drive command; the status lists the stamps of the inputs it stepped on, and a stamp
   older than the latest published one is counted as a **miss** (the one race left: a sample that reached the
   planner only after the clock did).

Either wait ends after ``timeout_s`` of wall time (a dead or starved node): a sensor that missed it is not
waited for until it reports again, a planner that missed it is waited for again at its next step.

Before the first step the world is held at t = 0 (**start**): the nodes named in ``start_nodes`` must be in
the ROS graph, every sensor must have reported t = 0 with each of its sample publishers matched to every
subscriber sim_world can see, and sim_world's own publishers must be matched, for :data:`START_SETTLE_S`;
meanwhile the node republishes t = 0. So no node starts late into a moving world, and a late start does not
change the run.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Iterable, Mapping, Optional, Sequence

from iapf_common.schedule import PeriodicSchedule

START, SENSING, PLANNING = "start", "sensing", "planning"
START_SETTLE_S = 1.0
"""Wall seconds the start conditions must hold before the world leaves t = 0: two discovery periods of the
recorder (0.5 s), so a recording holds the run from its first step."""


@dataclass(frozen=True)
class SensorTick:
    """A sensor's report of one sim step: it sampled (or had nothing due at) the ground truth of ``t_ns``,
    published ``published`` topics, its publishers are matched with ``subscribers[topic]`` readers, and it
    samples every ``period_ns`` (None: not said)."""

    node: str
    t_ns: int
    published: tuple[str, ...] = ()
    subscribers: Mapping[str, int] = field(default_factory=dict)
    period_ns: Optional[int] = None


class LockstepPacer:
    """The two waits of each step and the start hold (module docstring); ``notes`` collects what to log."""

    def __init__(self, control_period_s: float, timeout_s: float, step_topics: Sequence[str] = ("/scan",),
                 start_nodes: Sequence[str] = (), start_settle_s: float = START_SETTLE_S):
        self.timeout_s = timeout_s
        self.start_settle_s = start_settle_s
        self._ready_since_s: Optional[float] = None
        self.step_topics = frozenset(step_topics)
        self.start_nodes = frozenset(name.strip("/") for name in start_nodes)
        self._control = PeriodicSchedule(control_period_s)
        self.phase = START
        self.t_ns = 0
        self.misses = 0
        self.notes: list[str] = []
        self._wait_started_s: Optional[float] = None
        self._reported: dict[str, int] = {}          # sensor node -> latest reported t_ns (-1: never)
        self._schedules: dict[str, PeriodicSchedule] = {}  # sensor node -> its sampling instants, as it counts them
        self._due: set[str] = set()                  # sensors with a sample due at the current step
        self._subscribers: dict[str, Mapping[str, int]] = {}
        self._ignored: set[str] = set()              # timed out: not waited for until they report again
        self._published: dict[str, int] = {}         # topic -> latest stamp published (sim_world's and sensors')
        self._tick_topics: set[str] = set()
        self._planner_due = False
        self._status_seen = False
        self._command_seen = False

    # What the node saw --------------------------------------------------------------------------------------

    def sensor_nodes(self, names: Iterable[str]) -> None:
        """The nodes publishing sensor tick reports now: each is waited for from now on."""
        for name in names:
            self._reported.setdefault(name.strip("/"), -1)

    def sensor_tick(self, tick: SensorTick) -> None:
        node = tick.node.strip("/")
        if tick.period_ns and node not in self._schedules:
            self._schedules[node] = schedule = PeriodicSchedule(tick.period_ns * 1e-9)
            schedule.due(tick.t_ns)  # where the sensor's own count stands after this step
        self._reported[node] = max(self._reported.get(node, -1), tick.t_ns)
        self._subscribers[node] = dict(tick.subscribers)
        self._ignored.discard(node)
        for topic in tick.published:
            self._published[topic] = max(self._published.get(topic, -1), tick.t_ns)
        if tick.t_ns == self.t_ns:
            self._tick_topics.update(tick.published)

    def world_published(self, t_ns: int, topics: Iterable[str], wall_s: float) -> None:
        """sim_world stepped to ``t_ns`` and published ``topics`` (not the clock): the sensing wait begins, for
        the sensors with a sample due now (and those whose period is not known yet)."""
        self.t_ns, self.phase, self._wait_started_s = t_ns, SENSING, wall_s
        self._due = {node for node in self._reported
                     if node not in self._schedules or self._schedules[node].due(t_ns)}
        self._tick_topics = set(topics)
        for topic in self._tick_topics:
            self._published[topic] = t_ns

    def clock_published(self, wall_s: float) -> None:
        """The clock of the current step is out: the planning wait begins."""
        self.phase, self._wait_started_s = PLANNING, wall_s
        self._planner_due = self._control.due(self.t_ns) or bool(self._tick_topics & self.step_topics)
        self._status_seen = self._command_seen = False

    def planner_status(self, t_ns: int, input_stamps_ns: Mapping[str, Optional[int]]) -> None:
        """The planner stepped at ``t_ns`` on inputs with these stamps (None: none received on that topic)."""
        if self.phase != PLANNING or t_ns < self.t_ns:
            return
        self._status_seen = True
        stale = {topic: stamp for topic, stamp in input_stamps_ns.items()
                 if topic in self._published and stamp != self._published[topic]}
        if stale:
            self.misses += 1
            self.notes.append(f"lockstep miss at t={t_ns * 1e-9:.2f} s: the planner stepped on " + ", ".join(
                f"{topic} of {_seconds(stamp)}, not of {_seconds(self._published[topic])}"
                for topic, stamp in sorted(stale.items(), key=lambda item: item[0])))

    def drive_command(self) -> None:
        if self.phase == PLANNING:
            self._command_seen = True

    # Decisions ----------------------------------------------------------------------------------------------

    def start_due(self, present_nodes: Iterable[str], own_publishers_matched: bool,
                  visible_subscribers: Mapping[str, int], wall_s: float) -> bool:
        """Whether the start hold at t = 0 ends now (then the first step may be taken): everything is ready
        and has been for ``start_settle_s`` (nodes that find topics by polling, as a recorder does, subscribe
        meanwhile)."""
        if self.phase != START:
            return False
        missing = self.start_nodes - {name.strip("/") for name in present_nodes}
        ready = not missing and own_publishers_matched and all(
            t_ns >= 0 and all(count >= visible_subscribers.get(topic, 0)
                              for topic, count in self._subscribers.get(node, {}).items())
            for node, t_ns in self._reported.items())
        if not ready:
            self._ready_since_s = None
            return False
        self._ready_since_s = wall_s if self._ready_since_s is None else self._ready_since_s
        if wall_s - self._ready_since_s < self.start_settle_s:
            return False
        self.phase, self._planner_due = PLANNING, False
        return True

    def waiting_for(self, present_nodes: Iterable[str]) -> list[str]:
        """During the start hold: the start nodes not in the graph yet and the sensors not reported yet."""
        present = {name.strip("/") for name in present_nodes}
        return sorted(self.start_nodes - present) + sorted(n for n, t in self._reported.items() if t < 0)

    def clock_due(self, wall_s: float) -> bool:
        """Sensing: every sensor waited for has reported the current step (or the wait timed out)."""
        if self.phase != SENSING:
            return False
        lagging = sorted(node for node, t_ns in self._reported.items()
                         if t_ns < self.t_ns and node in self._due and node not in self._ignored)
        if lagging and not self._timed_out(wall_s):
            return False
        if lagging:
            self._ignored.update(lagging)
            self.notes.append(f"no tick report from {', '.join(lagging)} at t={self.t_ns * 1e-9:.2f} s within "
                              f"{self.timeout_s} s wall; not waiting for it until it reports again")
        return True

    def step_due(self, wall_s: float) -> bool:
        """Planning: the planner, if it steps now, has answered with its status and a drive command (or the
        wait timed out)."""
        if self.phase != PLANNING:
            return False
        if not self._planner_due or (self._status_seen and self._command_seen):
            return True
        if not self._timed_out(wall_s):
            return False
        self.notes.append(f"no {'drive command' if self._status_seen else 'planner status'} for the tick at "
                          f"t={self.t_ns * 1e-9:.2f} s within {self.timeout_s} s wall; stepping on")
        self._planner_due = False
        return True

    def sample_topics(self) -> set[str]:
        """Every topic a sensor has reported a sample publisher for."""
        return {topic for subscribers in self._subscribers.values() for topic in subscribers}

    @property
    def holding_clock(self) -> bool:
        """The clock of the current step is out and the step waits (the node repeats the clock meanwhile:
        rclpy's /clock subscriptions are best effort)."""
        return self.phase == PLANNING

    def _timed_out(self, wall_s: float) -> bool:
        return self._wait_started_s is not None and wall_s - self._wait_started_s >= self.timeout_s


def _seconds(t_ns: Optional[int]) -> str:
    return "none" if t_ns is None or t_ns < 0 else f"{t_ns * 1e-9:.2f} s"
