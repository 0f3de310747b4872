"""The layer rules of .importlinter hold, and `lint-imports` fails when an import breaks one (no ROS needed).

The second test plants one forbidden import in a copy of the sources (put ahead of the installed packages on
PYTHONPATH) and expects the contract it breaks to be reported.
"""
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
CONFIG = ROOT / ".importlinter"
PACKAGES = sorted(path.parent.name for path in (ROOT / "src").glob("*/package.xml"))


def lint_imports(cwd: Path, pythonpath: str = "") -> subprocess.CompletedProcess:
    """Run the linter on the contracts of .importlinter (one line per contract: no wrapping)."""
    executable = shutil.which("lint-imports") or str(Path(sys.executable).parent / "lint-imports")
    env = {**os.environ, "COLUMNS": "1000", **({"PYTHONPATH": pythonpath} if pythonpath else {})}
    return subprocess.run([executable, "--config", str(CONFIG), "--no-cache"], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=120)


def broken_contracts(output: str) -> list[str]:
    return re.findall(r"^(.*\S)\s+BROKEN\b", output, re.M)


def test_every_package_is_a_root_package_of_the_contracts():
    roots = re.search(r"root_packages\s*=\s*((?:\n\s+\S+)+)", CONFIG.read_text()).group(1).split()
    assert sorted(roots) == PACKAGES


def test_the_sources_keep_every_contract():
    result = lint_imports(ROOT)
    assert result.returncode == 0, result.stdout[-4000:] + result.stderr[-2000:]
    assert "0 broken" in result.stdout


@pytest.mark.parametrize("module, planted, contract", [
    ("iapf_common/iapf_common/frames.py", "import iapf_planner.potential.fields", "Packages are layered"),
    ("sim_world/sim_world/world.py", "import iapf_bringup.headless", "Packages are layered"),
    ("iapf_planner/iapf_planner/potential/fields.py", "import sim_world.geometry", "The planner depends on iapf_common only"),
    ("hybrid_leg_kinematics/hybrid_leg_kinematics/geometry.py", "import hybrid_leg_kinematics.gait",
     "No import cycles"),
    ("hybrid_leg_kinematics/hybrid_leg_kinematics/params.py", "import hybrid_leg_kinematics.geometry",
     "Parameter schemas"),
    ("iapf_planner/iapf_planner/potential/fields.py", "import rclpy", "Only adapters import rclpy"),
    ("uwb_lidar_sim/uwb_lidar_sim/lidar_model.py", "from geometry_msgs.msg import Point",
     "Only adapters import rclpy"),
    ("iapf_planner/iapf_planner/potential/planner.py", "import iapf_common.node_main", "Cores never import adapters"),
])
def test_a_planted_import_breaks_its_contract(tmp_path, module, planted, contract):
    sources = tmp_path / "src"
    shutil.copytree(ROOT / "src", sources, ignore=shutil.ignore_patterns("__pycache__", "*.egg-info"))
    target = sources / module
    target.write_text(target.read_text() + f"\n{planted}\n")
    result = lint_imports(tmp_path, os.pathsep.join(str(sources / package) for package in PACKAGES))
    assert result.returncode == 1, result.stdout[-4000:] + result.stderr[-2000:]
    assert any(name.startswith(contract) for name in broken_contracts(result.stdout)), result.stdout[-4000:]
