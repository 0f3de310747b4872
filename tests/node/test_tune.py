"""The parameter file ``tune`` writes configures the planner node as written (``--ros-args --params-file``)."""
import pytest

from iapf_bringup.evaluation.tune import params_file_text
from iapf_common.lifecycle import start
from iapf_planner.planner_node import PlannerNode

pytestmark = pytest.mark.ros


def test_a_tuned_params_file_configures_the_planner_node(ros_context, tmp_path):
    path = tmp_path / "tuned.yaml"
    path.write_text(params_file_text({"algorithm": "iapf", "guidance.enabled": True,
                                      "guidance.lookahead_m": 1.25, "k_rx": 77.5}, "fitted by tune"))
    node = start(PlannerNode(context=ros_context, cli_args=["--ros-args", "--params-file", str(path)]))
    try:
        assert node.get_parameter("guidance.enabled").value is True
        assert node.get_parameter("guidance.lookahead_m").value == pytest.approx(1.25)
        assert node.get_parameter("k_rx").value == pytest.approx(77.5)
    finally:
        node.destroy_node()
