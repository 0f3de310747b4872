"""Managed (lifecycle) nodes, as Nav2's servers are: :class:`ManagedNode` on ``rclpy.lifecycle``.

A node is constructed unconfigured: it only has its name and the standard lifecycle services
(``~/change_state``, ``~/get_state``, ... of ``lifecycle_msgs``). Its transitions call four hooks:

* ``configure``: validate the parameters and allocate (publishers, subscriptions, services, the models);
  a bad parameter fails the transition (the node stays unconfigured) with the
  :class:`~iapf_common.parameters.ParameterError` kept in :attr:`ManagedNode.failure`;
* ``activate``: start the output (timers; callbacks that publish check :attr:`ManagedNode.active`);
* ``deactivate``: stop the output (a node driving the robot publishes a stop first);
* ``cleanup`` (and shutdown): release what configure allocated.

What a hook creates (publishers, subscriptions, services, timers, clients) is destroyed by its counterpart:
configure's by cleanup, activate's by deactivate. Parameters are declared once, at the first configure, and
stay declared (Nav2 declares them in the constructor): a later configure validates their current values.

:func:`start` drives configure and activate (the launcher in-process, and every node's entry point at
start-up unless ``-p autostart:=false``, as Nav2's lifecycle manager does with ``autostart``) and raises the
hook's error when a transition fails.
"""
from __future__ import annotations

from typing import Any, Callable, Iterable, Mapping, Optional

from rclpy.client import Client
from rclpy.lifecycle import LifecycleNode, LifecycleState, TransitionCallbackReturn
from rclpy.publisher import Publisher
from rclpy.service import Service
from rclpy.subscription import Subscription
from rclpy.timer import Timer

from iapf_common.cli import one_line
from iapf_common.node_parameters import declare_and_validate
from iapf_common.parameters import ParameterError, ParameterSpec, Rule

AUTOSTART_PARAMETER = "autostart"
"""``-p autostart:=false`` leaves a node unconfigured at start-up, for a lifecycle manager to drive."""


class TransitionError(RuntimeError):
    """A transition that :func:`start` drove did not succeed, with no error of the node's hooks to show."""


class ManagedNode(LifecycleNode):
    """A lifecycle node whose transitions run the hooks :meth:`configure`, :meth:`activate`,
    :meth:`deactivate` and :meth:`cleanup` (subclasses override them); ``kwargs`` go to rclpy's Node."""

    def __init__(self, node_name: str, **kwargs):
        super().__init__(node_name, **kwargs)
        self.active = False
        self.failure: Optional[Exception] = None
        """The error of the last failed transition, None after a successful one."""
        self.report_failures = True
        """Log a failed transition's error (:func:`start` raises it instead)."""
        self._values: Optional[dict[str, Any]] = None
        self._allocated: dict[str, list] = {"configure": [], "activate": []}

    # Hooks ------------------------------------------------------------------------------------------------

    def configure(self) -> None:
        """Validate the parameters and allocate; raise ParameterError on a bad parameter."""

    def activate(self) -> None:
        """Start the output."""

    def deactivate(self) -> None:
        """Stop the output (called while still active, so a last stop command can be published)."""

    def cleanup(self) -> None:
        """Release what :meth:`configure` kept besides ROS entities (models, pipelines)."""

    def parameter_values(self, specs: Iterable[ParameterSpec], rules: Iterable[Rule] = (),
                         resolve: Optional[Callable[[Mapping[str, Any]], Mapping[str, Any]]] = None
                         ) -> dict[str, Any]:
        """The validated parameter values (:func:`~iapf_common.node_parameters.declare_and_validate` at the
        first configure; the live dict it keeps up to date afterwards)."""
        if self._values is None:
            self._values = declare_and_validate(self, specs, rules, resolve)
        return self._values

    # Transitions ------------------------------------------------------------------------------------------

    def on_configure(self, state: LifecycleState) -> TransitionCallbackReturn:
        return self._run("configure", self.configure, on_failure=self._release_configured)

    def on_activate(self, state: LifecycleState) -> TransitionCallbackReturn:
        result = self._run("activate", self.activate, on_failure=self._release_activated)
        self.active = result == TransitionCallbackReturn.SUCCESS
        return result

    def on_deactivate(self, state: LifecycleState) -> TransitionCallbackReturn:
        result = self._run(None, self.deactivate)
        self.active = False
        self._release_activated()
        return result

    def on_cleanup(self, state: LifecycleState) -> TransitionCallbackReturn:
        result = self._run(None, self.cleanup)
        self._release_configured()
        return result

    def on_shutdown(self, state: LifecycleState) -> TransitionCallbackReturn:
        if self.active:
            self.on_deactivate(state)
        if self._allocated["configure"]:
            self.on_cleanup(state)
        return TransitionCallbackReturn.SUCCESS

    def _run(self, phase: Optional[str], hook: Callable[[], None],
             on_failure: Callable[[], None] = lambda: None) -> TransitionCallbackReturn:
        """Run ``hook``; remember what it created (``phase``) to release later; a failure is kept in
        :attr:`failure` (ParameterError: FAILURE, the transition is refused; anything else: ERROR)."""
        before = set(self._entities())
        try:
            hook()
        except Exception as error:  # noqa: BLE001 - rclpy would swallow it: keep it for start() and the log
            self.failure = error
        else:
            self.failure = None
        finally:
            if phase is not None:
                self._allocated[phase] = [entity for entity in self._entities() if entity not in before]
        if self.failure is None:
            return TransitionCallbackReturn.SUCCESS
        on_failure()
        if self.report_failures:
            self.get_logger().error(f"{hook.__name__} failed: {one_line(str(self.failure))}")
        return (TransitionCallbackReturn.FAILURE if isinstance(self.failure, ParameterError)
                else TransitionCallbackReturn.ERROR)

    def _entities(self) -> list:
        return [*self.publishers, *self.subscriptions, *self.services, *self.clients, *self.timers]

    def _release_configured(self) -> None:
        self._release("configure")

    def _release_activated(self) -> None:
        self._release("activate")

    def _release(self, phase: str) -> None:
        destroy = ((Publisher, self.destroy_publisher), (Subscription, self.destroy_subscription),
                   (Service, self.destroy_service), (Client, self.destroy_client), (Timer, self.destroy_timer))
        for entity in self._allocated[phase]:
            next(method for kind, method in destroy if isinstance(entity, kind))(entity)
        self._allocated[phase] = []


def start(node: ManagedNode) -> ManagedNode:
    """Configure and activate ``node`` and return it; raise the error of a failed transition (a ParameterError
    for a bad parameter, as a plain node raised it from its constructor)."""
    node.report_failures = False
    try:
        for name, transition in (("configure", node.trigger_configure), ("activate", node.trigger_activate)):
            if transition() != TransitionCallbackReturn.SUCCESS:
                raise node.failure if node.failure is not None else TransitionError(f"{name} failed")
    finally:
        node.report_failures = True
    return node


def autostart(node: Any, overrides: Mapping[str, Any]) -> bool:
    """Whether the entry point starts ``node``: a managed node unless ``autostart`` is given false."""
    parameter = overrides.get(AUTOSTART_PARAMETER)
    return isinstance(node, ManagedNode) and (parameter is None or bool(parameter.value))
