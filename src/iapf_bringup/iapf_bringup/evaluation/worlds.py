"""Named worlds of the evaluation tools: scenario files under config/scenarios/ and seeded generated worlds
``<generator>_<seed>`` (:data:`GENERATORS`, from :mod:`sim_world.random_worlds`), the named sets of the paper
and the arena (:data:`PAPER_SCENARIOS`, :data:`ARENA_SCENARIOS`, labels :data:`SET_LABELS`), and the benchmark
families with their training and held-out seed splits (:data:`FAMILIES`).

``random_<seed>`` is the evaluation's seeded random world (a 150 s budget: >= 3.7x the time a straight 20 m
crossing takes, so a stalled run costs 1500 steps, not 3000); :func:`solvable_random_seeds` keeps those a disc
of radius S can cross (:data:`SOLVABLE_INFLATION_M`). The random worlds and the suite's original random sets
run at the paper experiment's 0.5 m/s (Section 6.3, :data:`RANDOM_SPEED_MPS`), as does the crossing-traffic
family (issue 12: a 0.5 m/s robot among pedestrians up to 1.8 times as fast). The dense-clutter families
(issue 11) run at the top speed of their robot description (the compact robot, 2 m/s): the planner regulates
its own speed there.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Callable

from iapf_common.cli import UsageError
from iapf_common.paths import config_file
from iapf_common.suggest import did_you_mean
from sim_world.random_worlds import (CROSSING_BANDS, DENSE_MOVING_BANDS, corridor_scenario, crossing_scenario,
                                     crossing_split, crowd_scenario, dead_end_scenario, dense_clutter_scenario,
                                     dense_clutter_split, dense_moving_scenario, maze_scenario, random_scenario)
from sim_world.scenario import Scenario, load_scenario, scenario_names
from sim_world.world import free_space_connected

RANDOM_SPEED_MPS = 0.5
_NESTED = {"trap_count": 1, "trap_nesting": 2, "trap_width_m": 3.0, "trap_depth_m": 2.5, "trap_nest_gap_m": 2.0,
           "clutter_per_100m2": 2.0, "pedestrian_count": 0, "arena_walls": True, "timeout_s": 150.0}
GENERATORS: dict[str, Callable[[int], Scenario]] = {
    "random": lambda seed: random_scenario({"timeout_s": 150.0, "seed": seed}),
    "clutter": lambda seed: random_scenario({"seed": seed, "trap_count": 0, "pedestrian_count": 0,
                                             "clutter_per_100m2": 6.0, "timeout_s": 150.0}),
    "trap_u": lambda seed: random_scenario({"seed": seed, "trap_count": 1, "trap_curved": False,
                                            "clutter_per_100m2": 1.0, "pedestrian_count": 0, "timeout_s": 150.0}),
    "trap_c": lambda seed: random_scenario({"seed": seed, "trap_count": 1, "trap_curved": True,
                                            "clutter_per_100m2": 1.0, "pedestrian_count": 0, "timeout_s": 150.0}),
    "corridor": lambda seed: corridor_scenario({"seed": seed}),
    "corridor_empty": lambda seed: corridor_scenario({"seed": seed, "bend_count": 0, "clutter_count": 0}),
    "crowd": lambda seed: crowd_scenario({"seed": seed}),
    "maze": lambda seed: maze_scenario({"seed": seed}),
    "nested_u": lambda seed: random_scenario({**_NESTED, "seed": seed, "trap_curved": False}),
    "nested_c": lambda seed: random_scenario({**_NESTED, "seed": seed, "trap_curved": True}),
    "dead_end": lambda seed: dead_end_scenario({"seed": seed}),
    "dense": lambda seed: dense_clutter_scenario({"seed": seed}),
    "dense_moving": lambda seed: dense_moving_scenario({"seed": seed, **DENSE_MOVING_BANDS["slow"]}),
    "dense_moving_fast": lambda seed: dense_moving_scenario({"seed": seed, **DENSE_MOVING_BANDS["fast"]}),
    "crossing_slow": lambda seed: crossing_scenario({"seed": seed, **CROSSING_BANDS["slow"]}),
    "crossing_fast": lambda seed: crossing_scenario({"seed": seed, **CROSSING_BANDS["fast"]}),
}
TOP_SPEED_GENERATORS = ("dense", "dense_moving", "dense_moving_fast")
"""Generators whose worlds run at the robot description's top speed (the others at :data:`RANDOM_SPEED_MPS`)."""
SPLITS = ("training", "held_out")
PAPER_SCENARIOS = ("collision_5_1", "goal_unreachable_5_2", "collinear_5_3", "u_trap_5_3", "dynamic_5_4")
ARENA_SCENARIOS = ("experiment_arena",) + tuple(f"arena_variant_{i:02d}" for i in range(1, 11))
SET_LABELS = {"paper": "paper scenarios (Sec. 5)", "arena": "arena + 10 variants (Sec. 6.4)",
              "clutter": "random clutter", "traps": "random U/C traps", "corridor": "corridors",
              "crowd": "crowds (moving pedestrians)", "maze": "mazes (5 x 5 cells of 3 m)",
              "nested": "nested U/C traps in clutter", "dead_end": "dead-end corridors"}
"""Labels of the named sets: the paper's and the arena's scenarios and the benchmark suite's random sets."""
SOLVABLE_INFLATION_M = 1.0
"""A random world is kept when a disc of radius S (Table 1: 1 m) joins start and goal through static free
space: a path keeping the minimum safe collision distance from every surface exists."""


@dataclass(frozen=True)
class Family:
    """A benchmark family: its generator, a label, and its seeds per split."""

    generator: str
    label: str
    seeds: Callable[[str], tuple[int, ...]]

    def worlds(self, split: str, limit: int | None = None) -> list[str]:
        """World names of ``split`` (the first ``limit`` of them)."""
        return [f"{self.generator}_{seed}" for seed in self.seeds(split)[:limit]]


FAMILIES = {
    "dense": Family("dense", "dense clutter (compact robot, 2 m/s)", dense_clutter_split),
    "dense_moving": Family("dense_moving", "dense clutter + moving cylinders, slow", dense_clutter_split),
    "dense_moving_fast": Family("dense_moving_fast", "dense clutter + moving cylinders, fast", dense_clutter_split),
    "crossing_slow": Family("crossing_slow", "crossing traffic, slow (0.2-0.5 m/s)", crossing_split),
    "crossing_fast": Family("crossing_fast", "crossing traffic, fast (0.3-0.9 m/s)", crossing_split),
}
"""Issue 11's dense-clutter family (with moving cylinders added: issue 12) and issue 12's crossing traffic.
Defaults are chosen on the ``training`` seeds and reported on the disjoint ``held_out`` seeds."""


def is_generated(name: str) -> bool:
    """``name`` is ``<generator>_<seed>`` of :data:`GENERATORS`."""
    prefix, _, seed = name.rpartition("_")
    return prefix in GENERATORS and seed.isdigit()


def load_world(name: str) -> Scenario:
    """A world by name: ``<generator>_<seed>`` of :data:`GENERATORS` (at :data:`RANDOM_SPEED_MPS` unless in
    :data:`TOP_SPEED_GENERATORS`), else a scenario file under config/scenarios/ (UsageError with a "did you
    mean" for an unknown name, ScenarioError for a bad file)."""
    if is_generated(name):
        prefix, _, seed = name.rpartition("_")
        scenario = dataclasses.replace(GENERATORS[prefix](int(seed)), name=name)
        if prefix in TOP_SPEED_GENERATORS:
            return scenario
        return dataclasses.replace(scenario, planner_overrides={**scenario.planner_overrides,
                                                                 "robot_speed_mps": RANDOM_SPEED_MPS})
    try:
        return load_scenario(config_file(f"scenarios/{name}.yaml", "sim_world"))
    except FileNotFoundError as error:
        known = scenario_names() + [f"{generator}_0" for generator in GENERATORS]
        raise UsageError(f"{name}: no such world{did_you_mean(name, known)} (a scenario under config/scenarios/ "
                         f"or <generator>_<seed>, generators: {', '.join(GENERATORS)})") from error


def solvable(scenario: Scenario) -> bool:
    """Start and goal joined through static free space inflated by :data:`SOLVABLE_INFLATION_M`."""
    return free_space_connected(scenario.world, scenario.robot.start_pose[:2], scenario.world.goal_position(0.0),
                                SOLVABLE_INFLATION_M)


def solvable_random_seeds(count: int, first_seed: int = 0) -> tuple[list[int], int]:
    """Seeds ``first_seed .. first_seed + count - 1`` whose worlds ``random_<seed>`` are :func:`solvable`, and
    how many were dropped."""
    kept = [seed for seed in range(first_seed, first_seed + count) if solvable(load_world(f"random_{seed}"))]
    return kept, count - len(kept)


def add_split_arguments(parser) -> None:
    """The ``--split`` and ``--limit`` options of the tools that run :data:`FAMILIES` (argparse ``parser``)."""
    parser.add_argument("--split", default="held_out", help="the families' seed split: training or held_out "
                                                            "(default held_out)")
    parser.add_argument("--limit", type=int, default=None, metavar="N", help="the first N worlds of each family")


def family_sets(families: list[str], split: str, limit: int | None = None) -> dict[str, list[str]]:
    """World names per family of ``families`` in ``split``; UsageError for an unknown family or split."""
    if split not in SPLITS:
        raise UsageError(f"--split {split}: no such split{did_you_mean(split, SPLITS)} (one of {', '.join(SPLITS)})")
    for family in families:
        if family not in FAMILIES:
            raise UsageError(f"--families {family}: no such family{did_you_mean(family, FAMILIES)} "
                             f"(one of {', '.join(FAMILIES)})")
    return {family: FAMILIES[family].worlds(split, limit) for family in families}
