"""The set-up's precompile step (``python -m iapf_bringup.precompile``) compiles every numba kernel signature that
the planners' runs use, so no run compiles one lazily (a lazily compiled layout once stalled the first guided
dense-clutter run after set-up for 0.7 s)."""
import sys

import pytest

from iapf_bringup import precompile
from iapf_bringup.headless import grid_overrides, run_headless
from iapf_bringup.evaluation.worlds import load_world

PACKAGES = ("iapf_common", "iapf_planner", "sim_world", "uwb_lidar_sim", "hybrid_leg_kinematics", "iapf_bringup")


def kernel_signatures() -> dict[str, int]:
    """Compiled signatures per numba kernel of the project's imported modules."""
    kernels = {}
    for name, module in list(sys.modules.items()):
        if name.split(".")[0] in PACKAGES:
            for attribute, value in vars(module).items():
                if hasattr(value, "signatures") and hasattr(value, "py_func"):  # a numba dispatcher
                    kernels[f"{value.py_func.__module__}.{value.py_func.__name__}"] = len(value.signatures)
    return kernels


@pytest.fixture(scope="module")
def precompiled():
    assert precompile.main() == 0
    return kernel_signatures()


@pytest.mark.parametrize("world, planner", [("dense_3", "iapf_guided"), ("dense_163", "iapf_guided"),
                                            ("dense_moving_3", "iapf_guided"), ("crowd_1", "iapf_guided_map"),
                                            ("maze_8", "iapf"), ("u_trap_5_3", "apf"), ("clutter_2", "dwa")])
def test_no_run_compiles_a_kernel_the_precompile_step_did_not(precompiled, world, planner):
    scenario = load_world(world)
    overrides = grid_overrides(scenario) if planner.startswith("iapf_guided") else {}
    before = kernel_signatures()
    run_headless(scenario, planner, overrides, timeout_s=4.0)
    compiled = {name: count for name, count in kernel_signatures().items()
                if count > before.get(name, 0) and count > precompiled.get(name, 0)}
    assert compiled == {}
