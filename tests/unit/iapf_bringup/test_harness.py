"""The episode harness of evaluate and benchmark_suite: engines, episode rows, reference columns, tables."""
import math

import pytest

from iapf_common.cli import UsageError
from iapf_bringup.evaluation import report
from iapf_bringup.evaluation.engine import in_this_process, open_engine, parallel_map
from iapf_bringup.evaluation.evaluate import load_named
from iapf_bringup.evaluation.harness import (Episode, EpisodeLog, WorldReferences, run_episodes, tracks_of,
                                             with_references)


def reversed_engine(function, tasks):
    """An engine that finishes the tasks last to first."""
    for index in reversed(range(len(tasks))):
        yield index, function(tasks[index])


def same_row(a, b):
    """Rows equal, NaN equal to NaN."""
    return a.keys() == b.keys() and all(a[k] == b[k] or (a[k] != a[k] and b[k] != b[k]) for k in a)


def test_parallel_map_returns_the_outputs_in_input_order_whatever_order_they_finish_in():
    assert parallel_map(str, [3, 1, 2], reversed_engine) == ["3", "1", "2"]
    with open_engine(1) as engine:
        assert engine is in_this_process


def test_an_episode_log_resumes_a_run_without_redoing_its_finished_episodes(tmp_path):
    log = tmp_path / "episodes.jsonl"
    episodes = [Episode("corridor_empty_0", "iapf", timeout_s=2.0), Episode("corridor_empty_0", "apf", timeout_s=2.0)]
    first = run_episodes(episodes[:1], log=log)
    with log.open("a") as torn:  # an interrupted run's half-written line
        torn.write('{"episode": {"world": "corridor_empty_0", "planner": "ap')
    ran = []

    def counting_engine(function, tasks):
        ran.extend(tasks)
        yield from in_this_process(function, tasks)

    resumed = run_episodes(episodes, counting_engine, log=log)
    assert ran == episodes[1:]
    assert same_row(resumed[0].row, first[0].row)
    assert (resumed[0].track.poses == first[0].track.poses).all()
    assert [o.episode for o in resumed] == episodes
    assert set(EpisodeLog(log).finished()) == {EpisodeLog.key(e) for e in episodes}


def test_an_episode_gives_one_row_and_its_track():
    episodes = [Episode("corridor_empty_0", "iapf", timeout_s=3.0), Episode("corridor_empty_0", "dwa", timeout_s=3.0)]
    outputs = run_episodes(episodes, progress=False)
    assert [(o.row["world"], o.row["planner"]) for o in outputs] == [("corridor_empty_0", "iapf"),
                                                                     ("corridor_empty_0", "dwa")]
    for output in outputs:
        row, track = output.row, output.track
        assert row["outcome"] == "timeout" and row["timeout"] and not row["success"]
        assert row["duration_s"] == pytest.approx(3.0) and math.isnan(row["time_s"])
        assert row["contact"] == "" and math.isnan(row["guidance_pct"])
        assert row["min_surface_m"] == pytest.approx(row["min_clearance_m"] + 0.5)  # the 0.5 m robot radius
        assert len(track.poses) == len(track.goals_xy) == len(track.times_s) == 31
    assert set(tracks_of(outputs)) == {("corridor_empty_0", "iapf"), ("corridor_empty_0", "dwa")}


def test_reference_columns_score_a_success_and_zero_a_failure():
    references = WorldReferences(shortest_m=10.0, optimal_time_s=10.0, explore_m=12.5)
    success = with_references({"success": True, "path_length_m": 12.5, "time_s": 40.0}, references)
    assert success["barn"] == pytest.approx(10.0 / 40.0)
    assert success["path_ratio"] == pytest.approx(1.25) and success["explore_ratio"] == pytest.approx(1.0)
    fast = with_references({"success": True, "path_length_m": 10.0, "time_s": 5.0}, references)
    assert fast["barn"] == pytest.approx(0.5)  # AT clipped to 2 OT
    failure = with_references({"success": False, "path_length_m": 3.0, "time_s": math.nan}, references)
    assert failure["barn"] == 0.0 and math.isnan(failure["path_ratio"]) and math.isnan(failure["explore_ratio"])
    assert not WorldReferences(math.inf, math.inf, math.inf).solvable and references.solvable


def test_evaluate_names_its_option_for_an_unknown_scenario():
    with pytest.raises(UsageError, match=r"^--scenarios u_trap: no such scenario \(did you mean 'u_trap_5_3'\?\)"):
        load_named("u_trap")
    assert load_named("random_3").timeout_s == 150.0


def test_tables_show_nan_as_a_dash_and_evaluate_shows_booleans_as_yes_no():
    row = {"world": "w", "planner": "iapf", "outcome": "timeout", "success": False, "collision": True,
           "min_clearance_m": -0.01, "min_surface_m": 0.49, "path_length_m": 3.0, "time_s": math.nan,
           "duration_s": 10.0, "compute_ms_mean": 1.234, "compute_ms_max": 2.0, "oscillations": 4,
           "pose_error_rms_m": 0.1}
    lines = report.results_table([row]).splitlines()
    assert lines[0].startswith("| scenario | algorithm | outcome | success |") and lines[1] == "|" + "---|" * 14
    assert lines[2] == "| w | iapf | timeout | no | yes | -0.01 | 0.49 | 3.00 | - | 10.00 | 1.23 | 2.00 | 4 | 0.10 |"
    assert report.cell(True) == "True" and report.cell(0.12345, 3) == "0.123"
    rates = report.success_rates([{**row, "success": True, "collision": False}, row], ["w"], ["iapf"])
    assert rates == {"iapf": {"episodes": 2, "success": 0.5, "collision": 0.5}}
    assert report.rates_table({"set": rates}).splitlines()[2] == "| set | 2 | 50 % | 50 % |"


def test_evaluate_noise_seeds_run_every_pair_once_per_seed_and_the_table_names_the_seed():
    from iapf_bringup.evaluation.evaluate import run_all

    rows, tracks = run_all(["collision_5_1"], progress=False, algorithms=["iapf"], noise_seeds=[1, 2],
                           planner_overrides={"profile": "paper"})
    assert [row["noise_seed"] for row in rows] == ["config", 1, 2]
    assert len({row["pose_error_rms_m"] for row in rows}) == 3  # three different noise draws
    assert list(tracks) == [("collision_5_1", "iapf")]
    assert report.results_table(rows).splitlines()[0].startswith("| scenario | algorithm | noise_seed | outcome |")
    assert report.success_rates(rows, ["collision_5_1"], ["iapf"])["iapf"]["episodes"] == 3
    assert "noise_seed" not in report.results_table([{k: v for k, v in rows[0].items() if k != "noise_seed"}])
