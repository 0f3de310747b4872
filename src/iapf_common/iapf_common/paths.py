"""Where the stack's configuration lives, found the same way by every node and tool.

The checkout keeps one ``config/`` tree; each package installs its own files from it into
``share/<package>/config`` (its node's ``<node>.yaml`` and the data it owns: see its setup.py), so a lookup
names the package that owns the file. Order: ``$IAPF_CONFIG_DIR`` (one directory holding every file); the
source checkout's top-level ``config/`` (editable installs, tests); the installed share directory of
``package`` (colcon or a wheel install, via ament_index).
"""
from __future__ import annotations

import os
from pathlib import Path

_SOURCE_CONFIG = Path(__file__).resolve().parents[3] / "config"


def config_dir(package: str) -> Path:
    """The directory holding ``package``'s parameter files (and, e.g. for sim_world, ``scenarios/``)."""
    override = os.environ.get("IAPF_CONFIG_DIR")
    if override:
        return Path(override)
    if _SOURCE_CONFIG.is_dir():
        return _SOURCE_CONFIG
    from ament_index_python.packages import get_package_share_directory

    return Path(get_package_share_directory(package)) / "config"


def config_file(name: str, package: str) -> Path:
    """Path of ``config/<name>``, a file ``package`` installs; raises FileNotFoundError naming the place
    looked in."""
    path = config_dir(package) / name
    if not path.is_file():
        raise FileNotFoundError(f"no config file {name!r} in {path.parent}")
    return path
