"""Every console script answers ``--help`` with its usage (a node: its ROS parameters with defaults, ranges and
descriptions) and exits 0 without starting anything: no bag, no .rrd, no node in the ROS graph."""
import ast
import re
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest

from hybrid_leg_kinematics.kinematics_node import _specs_with_geometry_file
from iapf_bringup.bags.recorder import RECORDER_PARAMETERS
from iapf_bringup.bags.rerun_bridge import BRIDGE_PARAMETERS
from iapf_planner.params import PLANNER_PARAMETERS
from sim_world.params import SIM_WORLD_PARAMETERS
from uwb_lidar_sim.params import LIDAR_PARAMETERS, UWB_PARAMETERS

pytestmark = pytest.mark.integration

ROOT = Path(__file__).resolve().parents[2]
NODE_PARAMETERS = {"iapf_planner": PLANNER_PARAMETERS, "sim_world": SIM_WORLD_PARAMETERS,
                   "lidar_sim": LIDAR_PARAMETERS, "uwb_sim": UWB_PARAMETERS,
                   "hybrid_leg_kinematics": _specs_with_geometry_file(), "bag_recorder": RECORDER_PARAMETERS,
                   "rerun_bridge": BRIDGE_PARAMETERS}


def console_scripts() -> list[str]:
    """The ``console_scripts`` names of every package's setup.py."""
    names = []
    for setup in sorted(ROOT.glob("src/*/setup.py")):
        for node in ast.walk(ast.parse(setup.read_text())):
            if isinstance(node, ast.Constant) and isinstance(node.value, str) and re.match(r"^\w+ = [\w.]+:\w+$",
                                                                                          node.value):
                names.append(node.value.split(" = ")[0])
    return names


def test_every_console_script_of_the_packages_is_covered():
    scripts = console_scripts()
    assert set(NODE_PARAMETERS) <= set(scripts) and len(scripts) >= 16, scripts


def ask_for_help(script: str, cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run([str(Path(sys.executable).parent / script), "--help"], cwd=cwd, capture_output=True,
                          text=True, timeout=120)


def test_help_prints_usage_and_parameters_and_starts_nothing(tmp_path):
    scripts = console_scripts()
    folders = {script: tmp_path / script for script in scripts}
    for folder in folders.values():
        folder.mkdir()
    with ThreadPoolExecutor(max_workers=2) as pool:
        results = dict(zip(scripts, pool.map(lambda s: ask_for_help(s, folders[s]), scripts)))
    for script, result in results.items():
        assert result.returncode == 0, (script, result.stderr[-2000:])
        assert result.stdout.startswith("usage:") and script in result.stdout.splitlines()[0], (script, result.stdout)
        assert "Traceback" not in result.stderr, (script, result.stderr)
        assert list(folders[script].iterdir()) == [], (script, "wrote", list(folders[script].iterdir()))
        assert "[INFO]" not in result.stdout + result.stderr, (script, "a node started")
    for script, specs in NODE_PARAMETERS.items():
        text = results[script].stdout
        assert "ROS parameters" in text, script
        for spec in specs:
            assert f"  {spec.name} = {spec.default!r}" in text, (script, spec.name)
            assert spec.description.split()[0] in text, (script, spec.name)
    assert "[0.0, 1000.0]" in results["sim_world"].stdout  # real_time_factor's range
    assert "one of ['apf', 'iapf']" in results["iapf_planner"].stdout
