"""Long work shows progress as evaluate does: a tqdm bar on a terminal, none when piped or with --no-progress.

launch_graph's bar shows the sim time and the true distance to the goal; bag_play and bag_to_rrd count the
messages. The terminal is a pseudo-terminal made with ``script``."""
import io
import shlex
import subprocess
import sys
from pathlib import Path

import pytest
from rclpy.serialization import serialize_message
from sensor_msgs.msg import LaserScan

from iapf_bringup.launch.graph_probe import TruthSample
from iapf_bringup.launch.launch_graph import Progress
from iapf_bringup.bags.recorder import BagWriter
from sim_world.scenario import load_scenario, resolve_scenario_path

pytestmark = pytest.mark.integration

BIN = Path(sys.executable).parent


def test_launch_graphs_bar_shows_sim_time_and_the_distance_to_the_goal():
    scenario = load_scenario(resolve_scenario_path("u_trap_5_3"))  # goal at (13, 0), timeout 400 s
    sample = TruthSample(t_s=12.5, x_m=10.0, y_m=4.0, v_mps=0.2, omega_radps=0.0, wall_s=0.0)
    output = io.StringIO()
    shown = Progress(scenario, lambda: sample, enabled=True, file=output)
    shown.update()
    shown.close()
    assert "episode: 12.5/400 sim s" in output.getvalue() and "goal 5.00 m" in output.getvalue()
    assert Progress(scenario, lambda: sample, enabled=None, file=io.StringIO()).bar.disable  # not a terminal


@pytest.fixture
def bag(tmp_path):
    writer = BagWriter(tmp_path / "bag")
    for i in range(50):
        writer.write("/scan", "sensor_msgs/msg/LaserScan", serialize_message(LaserScan(ranges=[1.0] * 4)),
                     1_000_000_000 + i * 10_000_000)
    writer.close()
    return tmp_path / "bag"


def on_a_terminal(command: list[str], cwd) -> str:
    """What ``command`` writes to a pseudo-terminal (stdout and stderr both go there)."""
    sized = f"stty cols 120 rows 40; {shlex.join(command)}"  # script's terminal is 0 x 0, too small for a bar
    result = subprocess.run(["script", "-qec", sized, "/dev/null"], cwd=cwd, capture_output=True, text=True,
                            timeout=120)
    assert result.returncode == 0, result.stdout[-2000:]
    return result.stdout


@pytest.mark.parametrize("tool, args", [("bag_to_rrd", ["-o", "out.rrd"]), ("bag_play", ["--rate", "10"])])
def test_bag_tools_show_progress_on_a_terminal_and_not_when_piped(tmp_path, bag, tool, args):
    command = [str(BIN / tool), str(bag), *args]
    shown = on_a_terminal(command, tmp_path)
    assert f"{tool}: " in shown and "50" in shown and "msg/s" in shown, shown[-2000:]
    piped = subprocess.run(command, cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert piped.returncode == 0 and "msg/s" not in piped.stderr, piped.stderr
    quiet = on_a_terminal(command + ["--no-progress"], tmp_path)
    assert "msg/s" not in quiet, quiet[-2000:]
