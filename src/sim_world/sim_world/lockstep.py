"""sim_world's lockstep: when a step's ``/clock`` may go out and when the next step may be taken.

Pure (no rclpy, no message types): the node tells it each event with the wall time (``on_*``: its own
publication of a step, a sensor's tick report, the planner's status, a drive command, the watchdog's look at the
ROS graph through :class:`LockstepGraph`) and does what the returned :class:`Pacing` says: publish the clock,
resume stepping, republish t = 0, log. Its step timer asks :meth:`LockstepPacer.on_timer`. The node only
converts messages (:func:`sensor_tick_from_values` and :func:`input_stamps_ns` read the key/values of the tick
reports and the planner's status). Each sim step ``t`` goes through two waits, so that every node computes on
exactly the data of ``t``, however the processes are scheduled:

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
waited for until it reports again, nor the planner's status or the drive command until one comes again (so a
dead node costs one wait, and the world goes on at its pace, the robot stopping on its command timeout). Such a step
was not taken in lockstep (the robot kept its previous command, or a sensor's sample came late), so the run can
differ from another of the same scenario: :attr:`LockstepPacer.timeouts` counts them (the episode summary's
``lockstep_timeouts``), as :attr:`LockstepPacer.misses` counts the late samples.

Before the first step the world is held at t = 0 (**start**): the nodes named in ``start_nodes`` must be in
the ROS graph and, if they are managed (lifecycle) nodes, active (configured, so subscribed, and stepping: as
Nav2's lifecycle manager waits for its servers), every sensor must have reported t = 0 with each of its sample publishers matched to every
subscriber sim_world can see, and sim_world's own publishers must be matched, for :data:`START_SETTLE_S`;
meanwhile the node republishes t = 0. So no node starts late into a moving world, and a late start does not
change the run.
"""
from __future__ import annotations

import json
from dataclasses import dataclass, field
from typing import Iterable, Mapping, Optional, Protocol, Sequence

from iapf_common.schedule import PeriodicSchedule

START, SENSING, PLANNING = "start", "sensing", "planning"
PLANNER_STATUS, DRIVE_COMMAND = "planner status", "drive command"
"""The two answers the planning wait waits for."""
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


def sensor_tick_from_values(node: str, t_ns: int, values: Mapping[str, str]) -> SensorTick:
    """A tick report's key/values (``published``: topics space-separated, ``subscribers``: ``topic=count``
    items, ``period_ns``) as a SensorTick; malformed items are left out."""
    subscribers = {}
    for item in values.get("subscribers", "").split():
        topic, _, count = item.rpartition("=")
        if topic and count.isdigit():
            subscribers[topic] = int(count)
    period = values.get("period_ns", "")
    return SensorTick(node, t_ns, tuple(values.get("published", "").split()), subscribers,
                      int(period) if period.isdigit() else None)


def input_stamps_ns(values: Mapping[str, str]) -> dict[str, Optional[int]]:
    """The planner status's ``input_stamps`` (JSON: topic -> stamp in s, or null) in integer nanoseconds
    (empty when missing or malformed)."""
    try:
        stamps = json.loads(values.get("input_stamps", "{}"))
    except json.JSONDecodeError:
        return {}
    return {topic: None if stamp is None else int(round(stamp * 1e9)) for topic, stamp in stamps.items()}


class LockstepGraph(Protocol):
    """What the pacer asks of the ROS graph (the node answers from rclpy's graph queries)."""

    def tick_publishers(self) -> Iterable[str]:
        """The nodes publishing sensor tick reports."""

    def node_names(self) -> Iterable[str]:
        """The fully qualified names of the nodes in the graph."""

    def own_publishers_matched(self) -> bool:
        """Whether sim_world's step publishers are matched with every subscriber it can see."""

    def subscriber_count(self, topic: str) -> int:
        """The subscribers sim_world can see on ``topic``."""

    def node_active(self, name: str) -> bool:
        """Whether the node ``name`` (fully qualified) takes part: a managed node once it reports the state
        active, any other node once it is in the graph."""


WAITING_FOR_MATCHES = "publishers to match their subscribers"


@dataclass(frozen=True)
class Pacing:
    """What the node does after an event, in this order: republish the world at t = 0 with its clock
    (``republish_start``: the start hold), publish the current step's clock (``publish_clock``), restart its
    parked step timer (``step_due``: the next step may be taken), log ``notes`` as warnings; ``started``: the
    start hold just ended; ``waiting_for``: what the start hold still waits for (empty once started)."""

    publish_clock: bool = False
    step_due: bool = False
    republish_start: bool = False
    started: bool = False
    waiting_for: tuple[str, ...] = ()
    notes: tuple[str, ...] = ()


class LockstepPacer:
    """The two waits of each step and the start hold (module docstring)."""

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
        self.timeouts = 0
        self._notes: list[str] = []
        self._wait_started_s: Optional[float] = None
        self._reported: dict[str, int] = {}          # sensor node -> latest reported t_ns (-1: never)
        self._schedules: dict[str, PeriodicSchedule] = {}  # sensor node -> its sampling instants, as it counts them
        self._due: set[str] = set()                  # sensors with a sample due at the current step
        self._subscribers: dict[str, Mapping[str, int]] = {}
        self._silent: set[str] = set()               # sensor nodes, PLANNER_STATUS, DRIVE_COMMAND that timed out:
                                                     # not waited for until they come again
        self._published: dict[str, int] = {}         # topic -> latest stamp published (sim_world's and sensors')
        self._tick_topics: set[str] = set()
        self._planner_due = False
        self._status_seen = False
        self._command_seen = False

    # Events -------------------------------------------------------------------------------------------------

    def on_world_published(self, t_ns: int, topics: Iterable[str], wall_s: float) -> Pacing:
        """sim_world stepped to ``t_ns`` and published ``topics`` (not the clock): the sensing wait begins, for
        the sensors with a sample due now (and those whose period is not known yet)."""
        self.t_ns, self.phase, self._wait_started_s = t_ns, SENSING, wall_s
        self._due = {node for node in self._reported
                     if node not in self._schedules or self._schedules[node].due(t_ns)}
        self._tick_topics = set(topics)
        for topic in self._tick_topics:
            self._published[topic] = t_ns
        return self._advance(wall_s)

    def on_sensor_tick(self, tick: SensorTick, wall_s: float) -> Pacing:
        node = tick.node.strip("/")
        if tick.period_ns and node not in self._schedules:
            self._schedules[node] = schedule = PeriodicSchedule(tick.period_ns * 1e-9)
            schedule.due(tick.t_ns)  # where the sensor's own count stands after this step
        self._reported[node] = max(self._reported.get(node, -1), tick.t_ns)
        self._subscribers[node] = dict(tick.subscribers)
        self._silent.discard(node)
        for topic in tick.published:
            self._published[topic] = max(self._published.get(topic, -1), tick.t_ns)
        if tick.t_ns == self.t_ns:
            self._tick_topics.update(tick.published)
        return self._advance(wall_s)

    def on_planner_status(self, t_ns: int, input_stamps: Mapping[str, Optional[int]], wall_s: float) -> Pacing:
        """The planner stepped at ``t_ns`` on inputs with these stamps (ns; None: none received on that topic)."""
        self._silent.discard(PLANNER_STATUS)
        if self.phase == PLANNING and t_ns >= self.t_ns:
            self._status_seen = True
            stale = {topic: stamp for topic, stamp in input_stamps.items()
                     if topic in self._published and stamp != self._published[topic]}
            if stale:
                self.misses += 1
                self._notes.append(f"lockstep miss at t={t_ns * 1e-9:.2f} s: the planner stepped on " + ", ".join(
                    f"{topic} of {_seconds(stamp)}, not of {_seconds(self._published[topic])}"
                    for topic, stamp in sorted(stale.items(), key=lambda item: item[0])))
        return self._advance(wall_s)

    def on_drive_command(self, wall_s: float) -> Pacing:
        self._silent.discard(DRIVE_COMMAND)
        if self.phase == PLANNING:
            self._command_seen = True
        return self._advance(wall_s)

    def on_watchdog(self, graph: LockstepGraph, wall_s: float) -> Pacing:
        """The node's periodic look: the sensors now publishing tick reports are waited for from now on; the
        start hold is checked; a held clock is repeated (rclpy's /clock subscriptions are best effort); waits
        that timed out end."""
        for name in graph.tick_publishers():
            self._reported.setdefault(name.strip("/"), -1)
        if self.phase == START:
            return self._hold_start(graph, wall_s)
        return self._advance(wall_s, repeat_clock=self.phase == PLANNING)

    def on_timer(self, wall_s: float) -> Pacing:
        """The node's step timer fired: ``step_due`` says whether to step now (else it parks the timer)."""
        return Pacing(step_due=self._step_due(wall_s), notes=self._take_notes())

    # Decisions ----------------------------------------------------------------------------------------------

    def _advance(self, wall_s: float, repeat_clock: bool = False) -> Pacing:
        """The clock goes out once the sensing wait is over; then whether the next step is due."""
        publish_clock = repeat_clock
        if self._clock_due(wall_s):
            publish_clock = True
            self.phase, self._wait_started_s = PLANNING, wall_s
            self._planner_due = self._control.due(self.t_ns) or bool(self._tick_topics & self.step_topics)
            self._status_seen = self._command_seen = False
        return Pacing(publish_clock=publish_clock, step_due=self._step_due(wall_s), notes=self._take_notes())

    def _hold_start(self, graph: LockstepGraph, wall_s: float) -> Pacing:
        """The start hold at t = 0 ends once everything is ready and has been for ``start_settle_s`` (nodes
        that find topics by polling, as a recorder does, subscribe meanwhile); until then t = 0 is republished."""
        matched = graph.own_publishers_matched()
        visible = {topic: graph.subscriber_count(topic)
                   for topic in {topic for subscribers in self._subscribers.values() for topic in subscribers}}
        present = {name.strip("/") for name in graph.node_names()}
        missing = self.start_nodes - present
        inactive = sorted(name for name in self.start_nodes & present if not graph.node_active("/" + name))
        unreported = sorted(node for node, t_ns in self._reported.items() if t_ns < 0)
        ready = not missing and not inactive and not unreported and matched and all(
            all(count >= visible.get(topic, 0) for topic, count in self._subscribers.get(node, {}).items())
            for node in self._reported)
        if not ready:
            self._ready_since_s = None
        else:
            self._ready_since_s = wall_s if self._ready_since_s is None else self._ready_since_s
            if wall_s - self._ready_since_s >= self.start_settle_s:
                self.phase, self._planner_due = PLANNING, False
                pacing = self._advance(wall_s)
                return Pacing(pacing.publish_clock, pacing.step_due, republish_start=True, started=True,
                              notes=pacing.notes)
        waiting = tuple(sorted(missing)) + tuple(f"{name} to be active" for name in inactive) + tuple(unreported)
        return Pacing(republish_start=True, waiting_for=waiting or (WAITING_FOR_MATCHES,), notes=self._take_notes())

    def _clock_due(self, wall_s: float) -> bool:
        """Sensing: every sensor waited for has reported the current step (or the wait timed out)."""
        if self.phase != SENSING:
            return False
        lagging = sorted(node for node, t_ns in self._reported.items()
                         if t_ns < self.t_ns and node in self._due and node not in self._silent)
        if lagging and not self._timed_out(wall_s):
            return False
        if lagging:
            self.timeouts += 1
            self._silent.update(lagging)
            self._notes.append(f"no tick report from {', '.join(lagging)} at t={self.t_ns * 1e-9:.2f} s within "
                               f"{self.timeout_s} s wall; not waiting for it until it reports again")
        return True

    def _step_due(self, wall_s: float) -> bool:
        """Planning: the planner, if it steps now, has answered with its status and a drive command, each unless
        it timed out before and has not come since (or the wait timed out)."""
        if self.phase != PLANNING:
            return False
        awaited = [answer for answer, seen in ((PLANNER_STATUS, self._status_seen),
                                               (DRIVE_COMMAND, self._command_seen))
                   if not seen and answer not in self._silent]
        if not self._planner_due or not awaited:
            return True
        if not self._timed_out(wall_s):
            return False
        self.timeouts += 1
        self._silent.update(awaited)
        self._notes.append(f"no {' nor '.join(awaited)} for the tick at t={self.t_ns * 1e-9:.2f} s within "
                           f"{self.timeout_s} s wall; stepping on, not waiting for it until it comes again")
        self._planner_due = False
        return True

    def _timed_out(self, wall_s: float) -> bool:
        return self._wait_started_s is not None and wall_s - self._wait_started_s >= self.timeout_s

    def _take_notes(self) -> tuple[str, ...]:
        notes, self._notes = tuple(self._notes), []
        return notes


def _seconds(t_ns: Optional[int]) -> str:
    return "none" if t_ns is None or t_ns < 0 else f"{t_ns * 1e-9:.2f} s"
