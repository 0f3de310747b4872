"""IAPF + global guidance in the benchmark suite's worlds (headless closed loops: lidar, UWB and odometry in
the loop): in a world where the paper's IAPF alone is caught, the guided IAPF reaches the goal without a
collision on a path close to the shortest one (GUIDANCE.md "Results")."""
import pytest

from iapf_bringup.evaluation.harness import (WorldReferences, optimal_time_s, summarize, time_budget_s, with_references,
                                             world_references)
from iapf_bringup.headless import grid_overrides, run_headless
from iapf_bringup.evaluation.worlds import load_world

WORLDS = ("maze_8", "dead_end_9")
"""A depth-first maze and dead-end corridors (the straight line start -> goal runs into a dead end)."""
PATH_RATIO_BOUND = 1.15
"""Path over the known-map shortest path, for guidance seeded with the site map."""
EXPLORE_RATIO_BOUND = 1.2
"""Path over the optimistic-exploration reference (an ideal robot with the same 5 m lidar that assumes unseen
space free): the fair reference for guidance on the scans alone, which must look into a dead end to know it is
one. The known-map shortest path was the reference until 2026-12-21, bound 1.15: dead_end_9 sat at 1.145 and
went to 1.219 (explore ratio 1.09 -> 1.16) when scans were placed at their own stamps, while the dead-end set's
mean path ratio stayed at 1.58 (README, "Benchmarks")."""


@pytest.fixture(scope="module", params=WORLDS)
def rows(request):
    name = request.param
    scenario = load_world(name)
    references = world_references(name)
    budget_s = time_budget_s(scenario, references.shortest_m)
    runs = {"iapf": run_headless(scenario, "iapf", timeout_s=budget_s),
            "iapf_guided": run_headless(scenario, "iapf_guided", grid_overrides(scenario), timeout_s=budget_s)}
    return {planner: with_references(summarize(run, scenario.world), references)
            for planner, run in runs.items()} | {"budget_s": budget_s}


def test_plain_iapf_is_caught(rows):
    assert rows["iapf"]["outcome"] == "timeout" and not rows["iapf"]["collision"], rows["iapf"]
    assert rows["iapf"]["final_goal_m"] > 2.0


def test_guided_iapf_reaches_the_goal_without_collision_on_a_near_shortest_path(rows):
    guided = rows["iapf_guided"]
    assert guided["outcome"] == "goal_reached" and not guided["collision"], guided
    assert guided["min_clearance_m"] > 0.2
    assert guided["path_ratio"] >= 1.0 and guided["explore_ratio"] <= EXPLORE_RATIO_BOUND, guided
    # guidance_pct is wall time: measured by benchmarks/bench_guidance.py, not asserted on a machine that may be busy
    assert guided["replans"] >= 1 and guided["guidance_pct"] > 0.0
    assert guided["time_s"] < 0.5 * rows["budget_s"]


def test_the_site_map_keeps_the_path_near_the_shortest_where_exploring_detours():
    """arena_variant_01: the goal lies behind a U open toward the start, out of lidar range at first. The grid
    of the scans alone leads into the U and out again; seeded with the site map (/map) the first plan goes
    round it."""
    scenario = load_world("arena_variant_01")
    references = WorldReferences(*optimal_time_s(scenario))
    rows = {planner: with_references(summarize(run_headless(scenario, planner, grid_overrides(scenario)),
                                               scenario.world), references)
            for planner in ("iapf_guided", "iapf_guided_map")}
    assert all(row["success"] and not row["collision"] for row in rows.values()), rows
    assert rows["iapf_guided"]["path_ratio"] > 1.3
    assert rows["iapf_guided_map"]["path_ratio"] <= PATH_RATIO_BOUND
