"""Shared fixtures: every test session talks DDS on localhost only, in a ROS domain of its own."""
import os

import pytest

from iapf_common.dds import DomainClaim, isolate_this_process

_CLAIM = DomainClaim()
isolate_this_process(_CLAIM.domain_id)


def pytest_collection_finish(session):
    """A test module that sets its own ROS_DOMAIN_ID at import would move every later test onto it (and onto
    any parallel run's): refuse to run instead."""
    domain_id = os.environ.get("ROS_DOMAIN_ID")
    if domain_id != str(_CLAIM.domain_id):
        raise pytest.UsageError(f"ROS_DOMAIN_ID changed during collection ({_CLAIM.domain_id} -> {domain_id}): "
                                "tests must use the session's claimed domain (tests/conftest.py)")


@pytest.fixture
def ros_context():
    """A private, initialised rclpy Context, shut down and destroyed after the test."""
    import rclpy
    from rclpy.context import Context

    context = Context()
    rclpy.init(context=context, domain_id=int(os.environ["ROS_DOMAIN_ID"]))
    yield context
    context.try_shutdown()
    context.destroy()


@pytest.fixture
def executor(ros_context):
    """A SingleThreadedExecutor on the private context. Its nodes are destroyed after the test: a node left
    alive keeps its publishers in the DDS graph, and a later test's subscriber would receive their latched
    (transient local) messages."""
    from rclpy.executors import SingleThreadedExecutor

    executor = SingleThreadedExecutor(context=ros_context)
    yield executor
    for node in executor.get_nodes():
        node.destroy_node()  # a second destroy of a node the test destroyed itself is harmless
    executor.shutdown()
