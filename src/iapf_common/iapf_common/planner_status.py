"""The planner's status as typed fields: its mode, the faults holding the robot and why a goal failed.

A leaf (no rclpy, nothing of the project). The planner publishes these on ``/iapf/status`` as diagnostic
key/values (``mode``, ``fault_codes``: the codes space-separated, ``failure``: empty unless the goal failed)
beside the human-readable ``status`` and ``faults``; sim_world and the tests read the typed fields, never the
wording.
"""
from __future__ import annotations

from dataclasses import dataclass
from enum import StrEnum
from typing import Mapping, NamedTuple, Optional


class PlannerMode(StrEnum):
    """What the planner is doing at a step."""

    GOAL = "goal"                          # driving to the goal (APF / IAPF; DWA: the best admissible twist)
    VIRTUAL_SINGLE = "virtual_single"      # IAPF: to a virtual target around a single-obstacle local minimum
    VIRTUAL_TRAP = "virtual_trap"          # IAPF: to a virtual target out of a trap
    BRAKING = "braking"                    # DWA: no admissible twist, full deceleration
    REACHED = "reached"                    # within the goal tolerance
    RECOVERY = "recovery"                  # backing off (progress checker)
    HOLD = "hold"                          # zero twist: a fault (``fault_codes``)
    WAITING_FOR_GOAL = "waiting_for_goal"  # zero twist: no goal yet
    FAILED = "failed"                      # zero twist: the goal failed (``failure``)


class FaultCode(StrEnum):
    """An input problem that holds the robot (``<input>_<problem>``)."""

    NO_SCAN = "no_scan"
    SCAN_STALE = "scan_stale"
    SCAN_FROM_FUTURE = "scan_from_future"
    SCAN_REJECTED = "scan_rejected"
    NO_POSE = "no_pose"
    POSE_STALE = "pose_stale"
    POSE_FROM_FUTURE = "pose_from_future"
    NO_ODOM = "no_odom"
    ODOM_STALE = "odom_stale"
    ODOM_FROM_FUTURE = "odom_from_future"
    CLOCK_JUMPED_BACK = "clock_jumped_back"


class GoalFailure(StrEnum):
    """Why the planner declared the goal failed."""

    GOAL_BLOCKED = "goal_blocked"          # scan points within the robot radius of the goal
    GOAL_UNREACHABLE = "goal_unreachable"  # no approach within the approach time allowance
    NO_PROGRESS = "no_progress"            # no movement after the allowed recoveries


class Fault(NamedTuple):
    """A fault: its code and the human-readable message."""

    code: FaultCode
    message: str


@dataclass(frozen=True)
class PlannerStatusFields:
    """The typed fields of one planner status."""

    mode: PlannerMode
    fault_codes: tuple[FaultCode, ...] = ()
    failure: Optional[GoalFailure] = None

    def key_values(self) -> dict[str, str]:
        """The diagnostic key/values carrying the fields."""
        return {"mode": str(self.mode), "fault_codes": " ".join(self.fault_codes),
                "failure": "" if self.failure is None else str(self.failure)}

    @classmethod
    def from_key_values(cls, values: Mapping[str, str]) -> PlannerStatusFields:
        """The fields from a status's key/values (ValueError when one is missing or not a known value)."""
        try:
            mode, codes, failure = values["mode"], values["fault_codes"], values["failure"]
        except KeyError as error:
            raise ValueError(f"planner status without the {error} field") from error
        return cls(PlannerMode(mode), tuple(FaultCode(code) for code in codes.split()),
                   GoalFailure(failure) if failure else None)
