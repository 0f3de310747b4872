"""Write src/iapf_planner/PARAMETERS.md from the parameter declaration (params.py), so the table never drifts.

Usage: ``python -m iapf_planner.param_docs [--check]`` (``--check``: exit 1 when the file is out of date).
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from iapf_common.parameters import parameter_table
from iapf_common.robot import load_robot_values
from iapf_planner.params import PLANNER_PARAMETERS, PLANNER_RULES, planner_values

PATH = Path(__file__).resolve().parents[1] / "PARAMETERS.md"


def document() -> str:
    """The page: the rules, the table for the wheel-foot robot, the derived values for the compact robot."""
    compact = planner_values(load_robot_values("compact"))
    derived = [spec for spec in PLANNER_PARAMETERS if spec.derived is not None]
    rules = "\n".join(f"- {rule.__doc__}" for rule in PLANNER_RULES)
    return (f"# iapf_planner parameters\n\nGenerated from `iapf_planner/params.py` by `python -m "
            f"iapf_planner.param_docs`; do not edit. Defaults are the values for the wheel-foot robot "
            f"(`config/robots/wheel_foot.yaml`); a derived default follows the robot description unless the "
            f"parameter is set (README, \"Parameters from the robot\"); profile `paper` pins Table 1 "
            f"(`config/profiles/paper.yaml`). Live `yes`: `ros2 param set` on the running node is validated and "
            f"applied in place (the pose estimate, tracks, goal and recoveries are kept); `no`: fixed at start-up "
            f"(read-only, a change is refused).\n\n"
            f"{parameter_table(PLANNER_PARAMETERS, planner_values({}))}\n"
            f"## Derived values for the compact robot (`config/robots/compact.yaml`)\n\n"
            f"{parameter_table(derived, compact)}\n"
            f"## Cross-parameter rules\n\n{rules}\n")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m iapf_planner.param_docs", description=__doc__.split("\n")[0])
    parser.add_argument("--check", action="store_true", help="exit 1 when the file is out of date")
    args = parser.parse_args(argv)
    text = document()
    if args.check:
        return 0 if PATH.is_file() and PATH.read_text() == text else 1
    PATH.write_text(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
