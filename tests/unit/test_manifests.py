"""Every package.xml declares what its package imports, and nothing it does not (no ROS needed).

The imports are read with ``ast`` (module and function level) and reduced to their top-level module; in the
package's code a ``pkg/msg/Type`` string literal counts as an import of ``pkg`` (generic subscribers). Each
module maps to a manifest key: a third-party module through :data:`ROSDEP_KEYS` (its rosdep key), a ROS or
iapf package by its own name; the standard library (``sys.stdlib_module_names``) is ignored. The package's
code must be covered by ``exec_depend``; its tests (``tests/unit/<package>/`` and the ``tests/node/`` files
named after one of its console-script modules) by ``exec_depend`` + ``test_depend``. Modules with no rosdep
key (:data:`PYPI_ONLY`) come from requirements.txt instead.
"""
from __future__ import annotations

import ast
import re
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
PACKAGES = sorted(path.parent.name for path in (ROOT / "src").glob("*/package.xml"))

ROSDEP_KEYS = {
    "numpy": "python3-numpy",
    "scipy": "python3-scipy",
    "yaml": "python3-yaml",
    "numba": "python3-numba",
    "matplotlib": "python3-matplotlib",
    "tqdm": "python3-tqdm",
    "pytest": "python3-pytest",
    "pinocchio": "pinocchio",
    "distributed": "python3-distributed",
    "dask": "python3-dask",
}
"""Third-party import name -> rosdep key; any other non-stdlib module is a ROS package of the same name."""

PYPI_ONLY = {"mcap": "mcap", "mcap_ros2": "mcap-ros2-support", "rerun": "rerun-sdk", "optuna": "optuna"}
"""Import name -> PyPI distribution, for modules no rosdep key provides (pinned in requirements.txt)."""


MESSAGE_TYPE_NAME = re.compile(r"^([a-z][a-z0-9_]*)/(?:msg|srv|action)/[A-Z][A-Za-z0-9]*$")
"""A ``pkg/msg/Type`` string: generic subscribers import its package at run time (iapf_common.messages)."""


def imported_modules(files, by_name: bool = True) -> set[str]:
    """Top-level names of the absolute imports in ``files`` and (``by_name``) the packages of the message type
    names they hold."""
    modules = set()
    for path in files:
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if by_name and isinstance(node, ast.Constant) and isinstance(node.value, str) \
                    and MESSAGE_TYPE_NAME.match(node.value):
                modules.add(node.value.partition("/")[0])
            elif isinstance(node, ast.Import):
                modules.update(alias.name.partition(".")[0] for alias in node.names)
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                modules.add(node.module.partition(".")[0])
    return modules - set(sys.stdlib_module_names)


def manifest_keys(modules: set[str], package: str) -> set[str]:
    """The manifest keys ``modules`` need (the package itself and PyPI-only modules excluded)."""
    return {ROSDEP_KEYS.get(module, module) for module in modules - {package} - set(PYPI_ONLY)}


def declared(package: str, tag: str) -> set[str]:
    root = ET.parse(ROOT / "src" / package / "package.xml").getroot()
    return {element.text.strip() for element in root.iter(tag)}


def source_files(package: str) -> list[Path]:
    return sorted((ROOT / "src" / package / package).rglob("*.py"))


def entry_modules(package: str) -> set[str]:
    """The modules of the package's ``console_scripts`` (its nodes and tools), read from setup.py."""
    text = (ROOT / "src" / package / "setup.py").read_text()
    return set(re.findall(r"=\s*([\w.]+):main", text))


def package_tests(package: str) -> list[Path]:
    """The package's unit tests and its node tests: ``tests/node/test_<module>*.py`` for each console-script
    module (``_node`` dropped: ``test_planner_guidance.py`` tests ``planner_node``)."""
    stems = {module.rpartition(".")[2].removesuffix("_node") for module in entry_modules(package)}
    node_tests = [path for path in sorted((ROOT / "tests" / "node").glob("test_*.py"))
                  if any(path.stem.removeprefix("test_").startswith(stem) for stem in stems)]
    return sorted((ROOT / "tests" / "unit" / package).rglob("*.py")) + node_tests


@pytest.mark.parametrize("package", PACKAGES)
def test_exec_depends_match_the_code(package):
    needed = manifest_keys(imported_modules(source_files(package)), package)
    exec_depends = declared(package, "exec_depend")
    assert not needed - exec_depends, f"{package}/package.xml: add <exec_depend> {sorted(needed - exec_depends)}"
    assert not exec_depends - needed, f"{package}/package.xml: unused <exec_depend> {sorted(exec_depends - needed)}"


@pytest.mark.parametrize("package", PACKAGES)
def test_test_depends_match_the_tests(package):
    exec_depends = declared(package, "exec_depend")
    # Tests name made-up message types to check refusals: only their imports count.
    needed = manifest_keys(imported_modules(package_tests(package), by_name=False), package) - exec_depends
    test_depends = declared(package, "test_depend")
    assert not needed - test_depends, f"{package}/package.xml: add <test_depend> {sorted(needed - test_depends)}"
    assert not test_depends - needed, f"{package}/package.xml: unused <test_depend> {sorted(test_depends - needed)}"


def test_pypi_only_modules_are_pinned_in_requirements():
    used = set().union(*(imported_modules(source_files(package)) for package in PACKAGES)) & set(PYPI_ONLY)
    pinned = set(re.findall(r"^([A-Za-z0-9_.-]+)(?:\[[^\]]*\])?==", (ROOT / "requirements.txt").read_text(), re.M))
    assert used, "the PyPI-only table lists modules no package imports"
    assert {PYPI_ONLY[module] for module in used} <= pinned


def test_the_check_sees_function_level_dotted_and_by_name_imports(tmp_path):
    module = tmp_path / "sample.py"
    module.write_text("import os\nimport numpy.linalg\n\ndef f():\n    from geometry_msgs.msg import Twist\n"
                      "    from . import sibling\n    from sample.sub import x\n"
                      "    return 'nav_msgs/msg/Odometry', 'a/b', 'see sensor_msgs/msg/LaserScan'\n")
    assert imported_modules([module]) == {"numpy", "geometry_msgs", "sample", "nav_msgs"}
    assert manifest_keys(imported_modules([module]), "sample") == {"python3-numpy", "geometry_msgs", "nav_msgs"}
