"""README "Running nodes individually" runs as written to a reached goal.

The section's first ``bash`` block is taken from the README and run as one script from the checkout's root,
each node as the console script a user would type, on the ROS domain ``iapf_env`` claims for the script's
shell: the sensors take their world from the running sim_world, which waits at t = 0 for every node and
ends the script at the episode end.
"""
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = pytest.mark.integration

ROOT = Path(__file__).resolve().parents[2]


def readme_block(section: str) -> str:
    text = (ROOT / "README.md").read_text()
    body = text.split(f"## {section}\n", 1)[1].split("\n## ", 1)[0]
    return re.search(r"```bash\n(.*?)```", body, re.S).group(1)


def test_the_nodes_started_by_hand_as_the_readme_says_reach_the_goal_in_one_world():
    script = readme_block("Running nodes individually")
    for node in ("sim_world", "lidar_sim", "uwb_sim", "iapf_planner", "hybrid_leg_kinematics", "iapf_env"):
        assert node in script, node
    env = {key: value for key, value in os.environ.items() if not key.startswith(("ROS_", "FASTDDS"))}
    env["PATH"] = f"{Path(sys.executable).parent}{os.pathsep}{env['PATH']}"
    result = subprocess.run(["bash", "-c", script], cwd=ROOT, env=env, capture_output=True, text=True, timeout=420)
    output = result.stdout + result.stderr
    assert result.returncode == 0, output[-4000:]
    assert re.search(r'episode ended: .*"outcome": "goal_reached"', output), output[-4000:]
    assert "world from /sim/scenario: scenario 'u_trap_5_3'" in output, output[-4000:]
    assert output.count("world from /sim/scenario") == 2  # lidar_sim and uwb_sim, nothing of their own
