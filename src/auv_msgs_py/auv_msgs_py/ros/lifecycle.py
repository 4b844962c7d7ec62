"""The graph's nodes as ROS 2 managed nodes (lifecycle nodes, as Nav2's are), and how one is brought up.

A ManagedNode (rclpy.lifecycle.LifecycleNode) has the standard states and services
(`~/change_state`, `~/get_state`, `~/get_available_states`, `~/get_available_transitions`,
`~/get_transition_graph`, and the `~/transition_event` topic), so that `ros2 lifecycle` or a user's
own lifecycle manager can drive it. What each transition does here:

- constructed: **unconfigured**. Nothing is declared, built or published but what every ROS node
  and the lifecycle have of their own (`/rosout`, `/parameter_events`, `~/transition_event`).
- **configure** (`configure()` of the node): declares its parameters (at the first configure; ROS
  parameters that are read-only cannot be undeclared, so they stay declared, and a configure after a
  cleanup reads them again), reads and checks them with its core's readers, builds its core and creates
  its publishers (lifecycle publishers: they publish only while the node is active), subscriptions and
  timers. A refused parameter (the readers' ConfigError; rclpy's ParameterException: a value out of its
  declared range or of another type) fails the transition: the node logs the reason at ERROR, which
  names the parameter as the readers do, keeps it in `configure_error`, destroys what the configure had
  created, returns FAILURE and is unconfigured again. Any other exception is a bug: logged with its
  traceback and kept in `transition_exception`, the transition's result ERROR.
- **activate**: its publishers publish, its callbacks wrapped with `when_active` run, and the node's
  `activate()` says what it announces on becoming active (the plant its state, guidance its mission).
- **deactivate**: the node's `deactivate()` stops its output safely (the MPC's: auv_mpc.mpc_node), then
  its gated callbacks do nothing and its publishers publish nothing.
- **cleanup** (from inactive) and **shutdown** (from any state; from active it deactivates first):
  `release()` drops the node's core, and every publisher, subscription and timer the configure created
  is destroyed.

`bring_up(node)` configures and activates a node, raising what the configure refused, as the node's
constructor did before it was a managed node: the launcher (auv_sim.graph.bringup), the node
executables (auv_msgs_py.ros.node_support.run_node) and a test that makes a node call it. Given
UNCONFIGURED_ARGUMENT (`--unconfigured`; `auv-sil run --unconfigured` passes it to every node, the
in-process graph leaves its nodes unconfigured alike) a node is left unconfigured for a lifecycle
manager to drive.
"""

import traceback

from rclpy.exceptions import ParameterException
from rclpy.lifecycle import LifecycleNode, LifecyclePublisher, TransitionCallbackReturn

from auv_msgs_py.core.params import ConfigError
from auv_msgs_py.ros.topics import VEHICLE_NAMESPACE, in_namespace

# The node executables' argument (and the launcher's convention) that leaves a node unconfigured.
UNCONFIGURED_ARGUMENT = "--unconfigured"
SUCCESS, FAILURE, ERROR = TransitionCallbackReturn.SUCCESS, TransitionCallbackReturn.FAILURE, \
    TransitionCallbackReturn.ERROR


class ManagedNode(LifecycleNode):
    """A lifecycle node whose configure builds everything and whose cleanup destroys it (module docstring).

    A node implements `configure()` (raising ConfigError for a refused parameter) and, where it has
    something to do there, `activate()`, `deactivate()` and `release()`.
    """

    def __init__(self, node_name, namespace=VEHICLE_NAMESPACE, **kwargs):
        # The vehicle's namespace unless told otherwise (a `__ns` remapping in the ROS arguments overrides this too).
        super().__init__(node_name, namespace=namespace, **kwargs)
        self._active = False
        self._configured_entities = None        # what existed before the configure, while configured
        self.configure_error = None             # why the last configure was refused (names the parameter)
        self.transition_exception = None        # the bug that made the last transition an ERROR

    @property
    def active(self):
        """Whether the node is in its active state (its publishers publish, its gated callbacks run)."""
        return self._active

    def configure(self):
        """Declare and read the parameters, build the core, create the publishers, subscriptions and timers."""
        raise NotImplementedError

    def activate(self):
        """What the node announces on becoming active (its publishers publish already)."""

    def deactivate(self):
        """Stop the node's output safely (its publishers still publish)."""

    def release(self):
        """Drop what configure built besides the entities (which are destroyed for it)."""

    def topic_name(self, topic):
        """`topic` (a name of auv_msgs_py.ros.topics, the default namespace's) as this node has it: in its namespace.
        The full name its diagnostics, logs and graph queries use."""
        return in_namespace(topic, self.get_namespace())

    def when_active(self, callback):
        """`callback` for a subscription or timer, run only while the node is active."""
        def gated(*args):
            if self._active:
                return callback(*args)
            return None
        return gated

    def on_configure(self, state):
        self._configured_entities = self._entities()
        try:
            self.configure()
        except (ConfigError, ParameterException) as exc:
            self.configure_error = str(exc)
            self.get_logger().error(f"configure refused: {exc}")
            self._destroy_entities()
            return FAILURE
        except Exception as exc:
            self._destroy_entities()
            return self._bug(exc)
        self.configure_error = None
        return super().on_configure(state)

    def on_activate(self, state):
        result = super().on_activate(state)     # the lifecycle publishers publish from here on
        self._active = True
        return self._guarded(self.activate, result)

    def on_deactivate(self, state):
        result = self._guarded(self.deactivate)
        self._active = False
        super().on_deactivate(state)
        return result

    def on_cleanup(self, state):
        return self._guarded(self._release_all)

    def on_shutdown(self, state):
        if self._active:
            self.on_deactivate(state)
        return self._guarded(self._release_all)

    def on_error(self, state):
        """After a transition's bug: everything released, unconfigured again."""
        self._active = False
        self._guarded(self._release_all)
        return SUCCESS

    def _guarded(self, action, result=SUCCESS):
        try:
            action()
        except Exception as exc:
            return self._bug(exc)
        return result

    def _bug(self, exc):
        self.transition_exception = exc
        self.get_logger().error("".join(traceback.format_exception(exc)))
        return ERROR

    def _release_all(self):
        if self._configured_entities is not None:
            self.release()
            self._destroy_entities()

    def _entities(self):
        return {"publishers": set(self.publishers), "subscriptions": set(self.subscriptions),
                "timers": set(self.timers)}

    def _destroy_entities(self):
        """Destroy every publisher, subscription and timer created since the configure began."""
        before, self._configured_entities = self._configured_entities, None
        for publisher in set(self.publishers) - before["publishers"]:
            if isinstance(publisher, LifecyclePublisher):
                self.destroy_lifecycle_publisher(publisher)
            else:
                self.destroy_publisher(publisher)
        for subscription in set(self.subscriptions) - before["subscriptions"]:
            self.destroy_subscription(subscription)
        for timer in set(self.timers) - before["timers"]:
            self.destroy_timer(timer)


def bring_up(node):
    """Configure and activate `node` (a ManagedNode); returns it.

    Raises
    ------
    ConfigError
        What its configure refused (naming the parameter), as its constructor raised it before.
    Exception
        A transition's bug, as it was raised.
    """
    if node.trigger_configure() != SUCCESS:
        _raise_refusal(node, "configure")
    if node.trigger_activate() != SUCCESS:
        _raise_refusal(node, "activate")
    return node


def _raise_refusal(node, transition):
    if node.transition_exception is not None:
        raise node.transition_exception
    raise ConfigError(node.configure_error or f"{node.get_fully_qualified_name()}: {transition} failed")


def shut_down(node):
    """The shutdown transition of a ManagedNode that is not finalized yet (a node process ending)."""
    if isinstance(node, ManagedNode) and node._state_machine.current_state[1] != "finalized":
        node.trigger_shutdown()
