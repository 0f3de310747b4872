"""Named worlds and benchmark families (iapf_bringup.evaluation.worlds): speeds, splits, and clear errors."""
import pytest

from iapf_common.cli import UsageError
from iapf_bringup.headless import load_config
from iapf_bringup.evaluation.worlds import FAMILIES, RANDOM_SPEED_MPS, family_sets, is_generated, load_world


def cruise_mps(name):
    return load_config(load_world(name)).planner["robot_speed_mps"]


def test_dense_runs_at_the_robots_top_speed_and_the_other_generated_worlds_at_the_experiments():
    dense = load_world("dense_3")
    assert dense.robot_description == "compact" and cruise_mps("dense_3") == pytest.approx(2.0)
    assert cruise_mps("crossing_fast_3") == pytest.approx(RANDOM_SPEED_MPS)
    assert cruise_mps("corridor_0") == pytest.approx(RANDOM_SPEED_MPS)


def test_family_splits_are_disjoint_and_named_by_generator():
    training = family_sets(["crossing_slow"], "training", limit=5)["crossing_slow"]
    held_out = family_sets(["crossing_slow"], "held_out", limit=5)["crossing_slow"]
    assert len(training) == len(held_out) == 5 and not set(training) & set(held_out)
    assert all(is_generated(name) and name.startswith("crossing_slow_") for name in training + held_out)
    assert set(FAMILIES) >= {"dense", "crossing_slow", "crossing_fast", "dense_moving"}


@pytest.mark.parametrize("call, match", [(lambda: family_sets(["dens"], "training"), "did you mean 'dense'"),
                                         (lambda: family_sets(["dense"], "heldout"), "did you mean 'held_out'"),
                                         (lambda: load_world("u_trap_53"), "did you mean 'u_trap_5_3'")])
def test_unknown_names_get_one_clear_error(call, match):
    with pytest.raises(UsageError, match=match):
        call()
