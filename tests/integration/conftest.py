"""Integration-test fixtures: the short scenario several process-graph tests run."""
import pytest

SHORT_RUN = """
name: short_run
description: a 6 m run past one post, for the process-graph tests
timeout_s: 60.0
planner_overrides: {robot_speed_mps: 0.5}
robot: {start: [1.0, 3.0, 0.0]}
world:
  bounds: {x_m: [0.0, 10.0], y_m: [0.0, 6.0]}
  static_obstacles:
    - {type: circle, center: [4.0, 2.2], radius_m: 0.3}
  goal: {position: [7.0, 3.0]}
"""


@pytest.fixture
def short_run():
    """The text of a 6 m run past one post: start (1, 3), goal (7, 3), 0.5 m/s, 60 s timeout."""
    return SHORT_RUN
