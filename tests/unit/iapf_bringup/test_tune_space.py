"""``tune``'s search space and scores (no study run): ``--param`` parsing, the constraints, the best trial."""
import argparse
from types import SimpleNamespace

import pytest

from iapf_bringup.evaluation.tune import Dimension, Score, best_trial, dimension, score


def test_a_param_is_name_low_high_and_optionally_log():
    assert dimension("k_rx=10:1000:log") == Dimension("k_rx", 10.0, 1000.0, log=True)
    assert dimension("guidance.lookahead_m=0.5:3") == Dimension("guidance.lookahead_m", 0.5, 3.0)
    for bad in ("k_rx", "k_rx=1", "k_rx=2:1", "k_rx=a:b", "k_rx=0:1:log", "k_rx=1:2:exp", "=1:2"):
        with pytest.raises(argparse.ArgumentTypeError):
            dimension(bad)


def test_collisions_and_failed_runs_are_the_constraints_and_barn_the_mean():
    rows = [{"barn": 0.5, "success": True, "collision": False}, {"barn": 0.0, "success": False, "collision": True},
            {"barn": 0.0, "success": False, "collision": False}]
    result = score(rows)
    assert result == Score(barn=pytest.approx(1.0 / 6.0), runs=3, successes=1, collisions=1)
    assert result.constraints == {"collisions": 1.0, "failed_runs": 2.0}


def test_the_best_trial_is_feasible_first_then_the_best_score(monkeypatch):
    trials = [SimpleNamespace(number=0, value=0.49, constraints={"collisions": 1.0, "failed_runs": 0.0}),
              SimpleNamespace(number=1, value=0.30, constraints={"collisions": 0.0, "failed_runs": 0.0}),
              SimpleNamespace(number=2, value=0.40, constraints={"collisions": 0.0, "failed_runs": 0.0})]
    monkeypatch.setattr("iapf_bringup.evaluation.tune.completed", lambda study: trials)
    assert best_trial(None).number == 2
    trials[2].constraints = {"collisions": 0.0, "failed_runs": 3.0}
    assert best_trial(None).number == 1
