"""Markdown tables (and the CSV) of the evaluation tools, from the rows of :mod:`iapf_bringup.evaluation.harness`.

``evaluate``'s results table and its success rates per set; ``benchmark_suite``'s summary per set and planner
(:func:`aggregate`), every run, the guidance against its target, the benchmark families and the speed
measurements (:mod:`iapf_bringup.evaluation.speed`). Pages and files: :mod:`iapf_bringup.evaluation.pages`.
"""
from __future__ import annotations

import csv
import math
from pathlib import Path
from typing import Any, Iterable, Sequence

import numpy as np

from iapf_planner.params import default_params

from iapf_bringup.evaluation import speed
from iapf_bringup.headless import GUIDED_PLANNERS, LOCAL_PLANNERS, PLANNER_LABELS
from iapf_bringup.evaluation.worlds import FAMILIES, SET_LABELS


def cell(value: Any, digits: int = 2, yes_no: bool = False) -> str:
    """A table cell: a float with ``digits`` decimals (NaN: ``-``), a bool as yes/no with ``yes_no``, else
    ``str``."""
    if yes_no and isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        return "-" if math.isnan(value) else f"{value:.{digits}f}"
    return str(value)


def markdown_table(header: Sequence[str], body: Iterable[Sequence[str]]) -> str:
    """A markdown table of ``header`` and the rows of cells ``body``."""
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    return "\n".join(lines + ["| " + " | ".join(cells) + " |" for cells in body])


def mean_finite(values: Iterable[float]) -> float:
    """Mean of the finite ``values`` (NaN without one)."""
    values = [value for value in values if math.isfinite(value)]
    return float(np.mean(values)) if values else math.nan


RESULT_COLUMNS = {"scenario": "world", "algorithm": "planner", "noise_seed": "noise_seed", "outcome": "outcome",
                  "success": "success", "collision": "collision", "min_clearance_m": "min_clearance_m",
                  "min_surface_m": "min_surface_m", "path_length_m": "path_length_m", "time_to_goal_s": "time_s",
                  "duration_s": "duration_s", "compute_ms_mean": "compute_ms_mean",
                  "compute_ms_max": "compute_ms_max", "oscillations": "oscillations",
                  "pose_error_rms_m": "pose_error_rms_m"}
"""``evaluate``'s columns (Table 2 style) and the row key each shows; ``noise_seed`` only when the rows carry
one (``evaluate --noise-seeds``)."""


def result_columns(rows: Sequence[dict[str, Any]]) -> dict[str, str]:
    """The :data:`RESULT_COLUMNS` that ``rows`` carry."""
    return {column: key for column, key in RESULT_COLUMNS.items() if key != "noise_seed" or
            any("noise_seed" in row for row in rows)}


def results_table(rows: Sequence[dict[str, Any]]) -> str:
    """``evaluate``'s table: every episode in :func:`result_columns`."""
    columns = result_columns(rows)
    return markdown_table(list(columns), ([cell(row[key], yes_no=True) for key in columns.values()] for row in rows))


def write_csv(rows: Sequence[dict[str, Any]], path: Path) -> None:
    """``evaluate``'s table as CSV."""
    columns = result_columns(rows)
    with path.open("w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(columns))
        writer.writeheader()
        writer.writerows({column: row[key] for column, key in columns.items()} for row in rows)


def success_rates(rows: Sequence[dict[str, Any]], names: Sequence[str],
                  planners: Sequence[str]) -> dict[str, dict[str, float]]:
    """Per planner over the worlds ``names``: success and collision rates (fractions) and the episode count."""
    wanted = set(names)
    rates = {}
    for planner in planners:
        chosen = [row for row in rows if row["planner"] == planner and row["world"] in wanted]
        count = len(chosen)
        rates[planner] = {
            "episodes": count,
            "success": sum(row["success"] for row in chosen) / count if count else math.nan,
            "collision": sum(row["collision"] for row in chosen) / count if count else math.nan,
        }
    return rates


def rates_table(groups: dict[str, dict[str, dict[str, float]]]) -> str:
    """Success and collision rate per set (rows) and planner (column pairs, in the groups' order) of
    :func:`success_rates`."""
    planners = list(next(iter(groups.values()))) if groups else []
    header = ["set", "episodes"] + [f"{PLANNER_LABELS[p]} {rate}" for p in planners for rate in ("success",
                                                                                                  "collision")]
    return markdown_table(header, ([label, str(rates[planners[0]]["episodes"])]
                                   + [f"{100 * rates[p][rate]:.0f} %" for p in planners
                                      for rate in ("success", "collision")]
                                   for label, rates in groups.items()))


def aggregate(rows: Sequence[dict[str, Any]], set_name: str, planner: str) -> dict[str, Any]:
    """Per set and planner: rates over all runs, path length, time and path ratio (mean and largest) over the
    successful runs, the mean and the worst of the per-run minimum clearances, mean oscillations, jerk, BARN
    score and guidance share of the control period over all runs."""
    chosen = [row for row in rows if row["set"] == set_name and row["planner"] == planner]
    won = [row for row in chosen if row["success"]]
    count = len(chosen)

    def rate(key):
        return 100.0 * sum(row[key] for row in chosen) / count if count else math.nan

    clearances = [row["min_clearance_m"] for row in chosen]
    return {
        "runs": count, "success_pct": rate("success"), "collision_pct": rate("collision"),
        "timeout_pct": rate("timeout"), "path_length_m": mean_finite(row["path_length_m"] for row in won),
        "time_s": mean_finite(row["time_s"] for row in won), "min_clearance_mean_m": mean_finite(clearances),
        "min_clearance_worst_m": float(min(clearances)) if clearances else math.nan,
        "oscillations": mean_finite(row["oscillations"] for row in chosen),
        "jerk_rms_mps3": mean_finite(row["jerk_rms_mps3"] for row in chosen),
        "barn": mean_finite(row["barn"] for row in chosen),
        "path_ratio": mean_finite(row["path_ratio"] for row in won),
        "path_ratio_max": max((row["path_ratio"] for row in won), default=math.nan),
        "guidance_pct": mean_finite(row["guidance_pct"] for row in chosen),
    }


SUMMARY_COLUMNS = ("runs", "success_pct", "collision_pct", "timeout_pct", "path_length_m", "time_s",
                   "path_ratio", "path_ratio_max", "min_clearance_mean_m", "min_clearance_worst_m", "oscillations",
                   "jerk_rms_mps3", "barn", "guidance_pct")
RUN_COLUMNS = ("set", "world", "planner", "outcome", "path_length_m", "shortest_m", "path_ratio", "explore_m",
               "explore_ratio", "time_s",
               "optimal_time_s", "min_clearance_m", "oscillations", "jerk_rms_mps3", "command_jerk_rms_mps3", "barn",
               "compute_ms_mean", "guidance_pct", "guidance_ms_max", "replans", "final_goal_m", "no_approach_s",
               "believed_reached", "contact")


def _digits(column: str) -> int:
    return 3 if column == "barn" else 2


def summary_table(rows: Sequence[dict[str, Any]], sets: dict[str, list[str]]) -> str:
    """:func:`aggregate` per set and planner (those with runs)."""
    body = []
    for set_name in sets:
        for planner in LOCAL_PLANNERS:
            stats = aggregate(rows, set_name, planner)
            if stats["runs"]:
                body.append([SET_LABELS[set_name], PLANNER_LABELS[planner]]
                            + [cell(stats[c], _digits(c)) for c in SUMMARY_COLUMNS])
    return markdown_table(["set", "planner", *SUMMARY_COLUMNS], body)


def runs_table(rows: Sequence[dict[str, Any]]) -> str:
    """Every run in :data:`RUN_COLUMNS`."""
    return markdown_table(RUN_COLUMNS, ([cell(row[c], _digits(c)) for c in RUN_COLUMNS] for row in rows))


def approach_margin(rows: Sequence[dict[str, Any]]) -> str:
    """The longest ``no_approach_s`` of a successful run per planner, against the planner's allowance."""
    allowance_s = default_params().approach_time_allowance_s
    parts = []
    for planner in dict.fromkeys(row["planner"] for row in rows):
        won = [row for row in rows if row["planner"] == planner and row["success"]]
        if won:
            worst = max(won, key=lambda row: row["no_approach_s"])
            parts.append(f"{PLANNER_LABELS[planner]} {worst['no_approach_s']:.1f} s ({worst['world']})")
    return (f"Longest time without a 0.5 m approach to the goal in a successful run (the unreachable-goal "
            f"check fails a goal after {allowance_s:.0f} s of it): " + "; ".join(parts) + ".")


GUIDANCE_PATH_RATIO_TARGET = 1.15
"""The issue's target: IAPF + guidance paths at most 15 % longer than the shortest grid path."""
LOCALISATION_MISS_M = 0.5
"""A failed run that ended within this of the goal with the planner in mode ``reached`` stopped at the goal
as its fused pose estimate saw it: a localisation miss (true distance > the scenario's tolerance)."""


def guidance_section(rows: Sequence[dict[str, Any]], sets: dict[str, list[str]]) -> str:
    """IAPF + guidance against the issue's target per set and over all: successes, collisions and localisation
    misses (:data:`LOCALISATION_MISS_M`) of the solvable worlds run, path ratio (mean, largest, share within
    :data:`GUIDANCE_PATH_RATIO_TARGET`), the exploration reference over the shortest path and the path over
    the exploration reference (means), guidance share of the control period (mean) and its largest single
    step (ms)."""
    header = ["planner", "set", "worlds", "success", "collisions", "stopped by the goal, believed reached",
              "path_ratio mean", "path_ratio max", "within 1.15", "explore_ref / shortest mean",
              "explore_ratio mean", "guidance_pct mean", "guidance step max ms", "replans mean"]
    groups = [(SET_LABELS[name], [r for r in rows if r["set"] == name]) for name in sets] + [("all", list(rows))]
    body = []
    for planner in GUIDED_PLANNERS:
        for label, group in groups:
            guided = [r for r in group if r["planner"] == planner]
            if guided:
                body.append(_guidance_cells(PLANNER_LABELS[planner], label, guided))
    return markdown_table(header, body)


def _guidance_cells(planner_label: str, set_label: str, guided: Sequence[dict[str, Any]]) -> list[str]:
    won = [r for r in guided if r["success"]]
    within = sum(r["path_ratio"] <= GUIDANCE_PATH_RATIO_TARGET for r in won)
    localised = sum(not r["success"] and r["believed_reached"] and r["final_goal_m"] < LOCALISATION_MISS_M
                    for r in guided)
    return [planner_label, set_label, str(len(guided)), f"{len(won)} ({100.0 * len(won) / len(guided):.1f} %)",
            str(sum(r["collision"] for r in guided)), str(localised),
            cell(mean_finite(r["path_ratio"] for r in won), 3),
            cell(max((r["path_ratio"] for r in won), default=math.nan), 3), f"{within} of {len(won)}",
            cell(mean_finite(r["explore_m"] / r["shortest_m"] for r in guided), 3),
            cell(mean_finite(r["explore_ratio"] for r in won), 3),
            cell(mean_finite(r["guidance_pct"] for r in guided)),
            cell(max(r["guidance_ms_max"] for r in guided), 1),
            cell(mean_finite(r["replans"] for r in guided), 1)]


CONTACT_KINDS = ("toward", "away", "stopped", "static")


def family_table(rows: Sequence[dict[str, Any]], sets: dict[str, list[str]]) -> str:
    """Per family and planner: runs, success and collision rates, collisions by how the robot met the obstacle
    (:func:`sim_world.metrics.contact_kind`), timeouts, mean BARN score, mean path ratio and time of the
    successes, worst minimum clearance."""
    header = ["family", "planner", "runs", "success %", "collision %", "contacts toward / away / stopped / static",
              "timeout %", "BARN mean", "path_ratio mean", "time_s mean", "min clearance worst m"]
    body = []
    for set_name in sets:
        for planner in LOCAL_PLANNERS:
            chosen = [row for row in rows if row["set"] == set_name and row["planner"] == planner]
            if not chosen:
                continue
            stats = aggregate(rows, set_name, planner)
            contacts = " / ".join(str(sum(row["contact"] == kind for row in chosen)) for kind in CONTACT_KINDS)
            body.append([FAMILIES[set_name].label, PLANNER_LABELS[planner], str(stats["runs"]),
                         cell(stats["success_pct"], 1), cell(stats["collision_pct"], 1), contacts,
                         cell(stats["timeout_pct"], 1), cell(stats["barn"], 3), cell(stats["path_ratio"]),
                         cell(stats["time_s"]), cell(stats["min_clearance_worst_m"])])
    return markdown_table(header, body)


def speed_section(figures: speed.SpeedFigures) -> str:
    """The speed measurements of one suite run: planner step costs and their ratios to APF, batch throughput
    and its speed-up, IK cost, the real-time factors of the in-process graph and of the headless loop."""
    planners, costs, throughput = speed.STEP_PLANNERS, figures.costs, figures.throughput
    parts = [markdown_table(["points"] + [f"{p.upper()} ms" for p in planners]
                            + [f"{p.upper()}/APF" for p in planners[1:]],
                            ([str(count)] + [f"{by_planner[p]:.3f}" for p in planners]
                             + [f"{by_planner[p] / by_planner['apf']:.2f}" for p in planners[1:]]
                             for count, by_planner in costs.items())),
             markdown_table(["workers", "worlds per minute"],
                            ([str(jobs), f"{rate:.1f}"] for jobs, rate in throughput.items()))]
    if 1 in throughput and 2 in throughput:
        parts.append(f"Speed-up with 2 workers: {throughput[2] / throughput[1]:.2f}x.")
    ik_ms, period_ms = 1e3 * figures.ik_times_s, 1e3 * speed.CONTROL_PERIOD_S
    headless_rtf = throughput[1] * speed.THROUGHPUT_SIM_S / 60.0
    parts.append(markdown_table(["what", "measured", "ratio"], [
        [f"IK of both legs per control step (Pinocchio, closed loops, {len(ik_ms)} foot-mode steps)",
         f"mean {ik_ms.mean():.2f} ms, max {ik_ms.max():.2f} ms",
         f"{ik_ms.mean() / period_ms:.1%} / {ik_ms.max() / period_ms:.1%} of the {period_ms:.0f} ms control period"],
        [f"whole node graph in one process, {figures.graph_scenario} ({figures.graph_outcome})",
         f"{figures.graph_sim_s:.1f} sim s in {figures.graph_wall_s:.1f} wall s",
         f"{figures.graph_sim_s / figures.graph_wall_s:.1f}x real time"],
        ["headless closed loop, 1 worker (the throughput run, after its warm-up)",
         f"{speed.THROUGHPUT_SIM_S:.0f} sim s per world, {throughput[1]:.1f} worlds per min",
         f"{headless_rtf:.1f}x real time"]]))
    return "\n\n".join(parts)
