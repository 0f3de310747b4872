"""``tune`` on a small family (issue 15): the study finishes, resumes from its SQLite storage (an interrupted
trial's parameters asked again, no finished trial redone), and its written profile validates and runs."""
import pytest

from iapf_bringup.evaluation import tune
from iapf_bringup.evaluation.harness import Episode, run_episodes
from iapf_common.parameters import load_ros_params_file
from iapf_planner.params import planner_values

pytestmark = pytest.mark.integration

SMALL = ["--family", "dense", "--limit", "2", "--held-out-limit", "1", "--parallel", "2", "--no-progress",
         "--param", "k_rx=50:500:log", "--param", "guidance.lookahead_m=0.8:2.5"]


def trials_of(storage):
    import optuna

    return optuna.load_study(study_name="dense_iapf_guided", storage=storage).get_trials(deepcopy=False)


def test_tune_finishes_resumes_and_writes_a_profile_the_planner_and_evaluate_accept(tmp_path, capsys):
    import optuna

    storage = f"sqlite:///{tmp_path / 'study.db'}"
    assert tune.main([*SMALL, "--trials", "2", "--out", str(tmp_path)]) == 0
    first = trials_of(storage)
    assert [t.state for t in first] == [optuna.trial.TrialState.COMPLETE] * 2
    for trial in first:
        assert set(trial.constraints) == {"collisions", "failed_runs"} and 0.0 <= trial.value <= 0.5
        assert trial.user_attrs["runs"] == 2

    interrupted = optuna.load_study(study_name="dense_iapf_guided", storage=storage).ask(
        {"k_rx": optuna.distributions.FloatDistribution(50.0, 500.0, log=True),
         "guidance.lookahead_m": optuna.distributions.FloatDistribution(0.8, 2.5)})  # left RUNNING, as by a kill
    assert tune.main([*SMALL, "--trials", "3", "--out", str(tmp_path)]) == 0
    resumed = trials_of(storage)
    assert [(t.number, t.params) for t in resumed[:2]] == [(t.number, t.params) for t in first]  # not redone
    assert resumed[interrupted.number].state == optuna.trial.TrialState.FAIL
    assert [t.params for t in resumed[interrupted.number + 1:]] == [interrupted.params]  # asked again
    assert sum(t.state == optuna.trial.TrialState.COMPLETE for t in resumed) == 3

    profile = load_ros_params_file(tmp_path / "tuned.yaml", "iapf_planner")
    best = tune.best_trial(optuna.load_study(study_name="dense_iapf_guided", storage=storage))
    assert {k: profile[k] for k in best.params} == pytest.approx(best.params)
    values = planner_values(profile)
    assert values["guidance.enabled"] and values["k_rx"] == pytest.approx(best.params["k_rx"])
    report = (tmp_path / "report.md").read_text()
    assert "held-out, tuned" in report and "held-out, defaults" in report
    assert (tmp_path / "history.png").stat().st_size > 0 and (tmp_path / "importances.png").stat().st_size > 0
    output = run_episodes([Episode("dense_0", "iapf_guided", profile, timeout_s=2.0)])[0]
    assert output.row["duration_s"] == pytest.approx(2.0)


def test_tune_refuses_an_unknown_parameter_before_the_first_trial(tmp_path, capsys):
    assert tune.main([*SMALL, "--param", "k_rxx=1:2", "--trials", "1", "--out", str(tmp_path)]) == 2
    assert "did you mean 'k_rx'" in capsys.readouterr().err
    assert not (tmp_path / "tuned.yaml").exists()
