"""A ROS user's `colcon build` of the workspace installs every package, its scripts and its own config files,
and the nodes and tools find their files in the install (no checkout config/ on the path)."""
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
PACKAGES = sorted(p.parent.name for p in (ROOT / "src").glob("*/package.xml"))
SCRIPTS = {
    "iapf_planner": ["iapf_planner"],
    "sim_world": ["sim_world"],
    "uwb_lidar_sim": ["lidar_sim", "uwb_sim"],
    "hybrid_leg_kinematics": ["hybrid_leg_kinematics"],
    "iapf_bringup": ["launch_graph", "demo", "bag_recorder", "bag_play", "rerun_bridge", "bag_to_rrd"],
}


@pytest.fixture(scope="module")
def colcon_install(tmp_path_factory):
    colcon = shutil.which("colcon") or str(Path(sys.executable).parent / "colcon")
    base = tmp_path_factory.mktemp("colcon")
    result = subprocess.run(
        [colcon, "--log-base", str(base / "log"), "build", "--base-paths", str(ROOT / "src"),
         "--build-base", str(base / "build"), "--install-base", str(base / "install")],
        cwd=base, capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-3000:]
    return base / "install", result.stdout


def test_colcon_finds_every_package_as_ament_python(colcon_install):
    _, stdout = colcon_install
    assert f"Summary: {len(PACKAGES)} packages finished" in stdout
    assert set(PACKAGES) >= {"iapf_planner", "sim_world", "uwb_lidar_sim", "hybrid_leg_kinematics"}


@pytest.mark.parametrize("package", PACKAGES)
def test_package_is_installed_with_index_marker_and_scripts(colcon_install, package):
    install, _ = colcon_install
    prefix = install / package
    assert (prefix / "share" / package / "package.xml").is_file()
    assert (prefix / "share" / "ament_index" / "resource_index" / "packages" / package).is_file()
    for script in SCRIPTS.get(package, []):
        assert (prefix / "lib" / package / script).is_file(), f"missing lib/{package}/{script}"


def test_config_tree_is_installed_package_by_package(colcon_install):
    install, _ = colcon_install
    installed = sorted(str(path.relative_to(install / package / "share" / package / "config"))
                       for package in PACKAGES
                       for path in (install / package / "share" / package / "config").rglob("*.yaml"))
    assert installed == sorted(str(path.relative_to(ROOT / "config")) for path in (ROOT / "config").rglob("*.yaml"))
    assert (install / "iapf_planner" / "share" / "iapf_planner" / "config" / "iapf_planner.yaml").is_file()
    assert not (install / "iapf_common" / "share" / "iapf_common" / "config" / "iapf_planner.yaml").exists()


def installed_env(install: Path) -> dict[str, str]:
    """The environment ``install/setup.sh`` gives: the install's packages first, its prefixes indexed."""
    site = [str(path) for path in sorted(install.glob("*/lib/python*/site-packages"))]
    prefixes = [str(install / package) for package in PACKAGES]
    return {**os.environ, "PYTHONPATH": os.pathsep.join(site), "AMENT_PREFIX_PATH": os.pathsep.join(prefixes)}


LOOKUPS = """
import iapf_common.paths
from hybrid_leg_kinematics.configuration import load_robot_geometry
from iapf_bringup.launch.graph import graph
from iapf_bringup.headless import load_config
from sim_world.scenario import load_scenario, resolve_scenario_path, scenario_names
assert "site-packages" in iapf_common.paths.__file__, iapf_common.paths.__file__
nodes = graph("experiment_arena", record_dir="bags", rerun_rrd="run.rrd")
for node in nodes:
    assert node.params_file.is_file(), node.params_file
    print(node.params_file)
assert "experiment_arena" in scenario_names()
load_config(load_scenario(resolve_scenario_path("experiment_arena")), {"profile": "paper"})
load_robot_geometry()
"""


def test_nodes_and_tools_find_their_files_in_the_install(colcon_install, tmp_path):
    install, _ = colcon_install
    result = subprocess.run([sys.executable, "-c", LOOKUPS], cwd=tmp_path, env=installed_env(install),
                            capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stderr[-3000:]
    found = result.stdout.split()
    assert len(found) == 7 and all("/share/" in path for path in found)
    assert str(install / "uwb_lidar_sim" / "share" / "uwb_lidar_sim" / "config" / "lidar_sim.yaml") in found


@pytest.mark.parametrize("package, script, node", [("iapf_planner", "iapf_planner", "iapf_planner"),
                                                   ("uwb_lidar_sim", "uwb_sim", "uwb_sim"),
                                                   ("iapf_bringup", "bag_recorder", "bag_recorder")])
def test_installed_node_help_names_its_packages_params_file(colcon_install, tmp_path, package, script, node):
    install, _ = colcon_install
    result = subprocess.run([str(install / package / "lib" / package / script), "--help"], cwd=tmp_path,
                            env=installed_env(install), capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr[-3000:]
    assert f"run values: {install / package / 'share' / package / 'config' / f'{node}.yaml'}" in result.stdout
