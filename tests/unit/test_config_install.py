"""Each file of the checkout's config/ tree is installed by exactly one package, the one whose code looks it
up (iapf_common.paths): read from every setup.py's ``data_files`` (no build needed)."""
import runpy
from pathlib import Path

import pytest
import setuptools

ROOT = Path(__file__).resolve().parents[2]
PACKAGES = sorted(path.parent.name for path in (ROOT / "src").glob("*/package.xml"))
NODE_FILES = {"iapf_planner": ["iapf_planner"], "sim_world": ["sim_world"],
              "uwb_lidar_sim": ["lidar_sim", "uwb_sim"],
              "hybrid_leg_kinematics": ["hybrid_leg_kinematics", "robot_geometry"],
              "iapf_bringup": ["bag_recorder", "rerun_bridge"]}


def installed_config(package: str, monkeypatch) -> dict[str, str]:
    """``config``-relative path -> share destination of every config file the package's setup.py installs."""
    captured = {}
    monkeypatch.setattr(setuptools, "setup", lambda **kwargs: captured.update(kwargs))
    monkeypatch.chdir(ROOT / "src" / package)
    runpy.run_path("setup.py")
    return {str((ROOT / "src" / package / source).resolve().relative_to(ROOT / "config")): destination
            for destination, sources in captured["data_files"] for source in sources
            if (ROOT / "src" / package / source).resolve().is_relative_to(ROOT / "config")}


def test_every_config_file_is_installed_once_into_its_packages_share(monkeypatch):
    owners = {}
    for package in PACKAGES:
        for name, destination in installed_config(package, monkeypatch).items():
            assert destination == str(Path(f"share/{package}/config") / Path(name).parent), name
            owners.setdefault(name, []).append(package)
    source = sorted(str(path.relative_to(ROOT / "config")) for path in (ROOT / "config").rglob("*.yaml"))
    assert sorted(owners) == source
    assert {name: found for name, found in owners.items() if len(found) > 1} == {}


@pytest.mark.parametrize("package", sorted(NODE_FILES))
def test_each_package_installs_its_nodes_parameter_files(package, monkeypatch):
    assert {f"{node}.yaml" for node in NODE_FILES[package]} <= set(installed_config(package, monkeypatch))
