"""Every node of the graph is a managed node (auv_msgs_py.ros.lifecycle): constructed it is unconfigured
and has nothing of its own; a refused parameter fails its configure naming it, leaving nothing behind;
configured and brought up it has its topics, and cleanup and shutdown destroy them again."""

import pytest
from rclpy.parameter import Parameter

from auv_guidance.guidance_node import GuidanceNode
from auv_guidance.navigation_node import NavigationNode
from auv_mpc.mpc_node import MpcNode
from auv_msgs_py.core.params import ConfigError
from auv_msgs_py.ros.lifecycle import FAILURE, SUCCESS, bring_up
from auv_msgs_py.ros.topics import CLOCK, DIAGNOSTICS, NAVIGATION_ODOM, ODOM, REFERENCE, WRENCH_CMD
from auv_sim.plant_node import PlantNode

# Each node, a topic it publishes once configured, and a value its configure refuses with the name it gives.
NODES = {
    "plant": (PlantNode, CLOCK, ("waves.seed", -1), "waves.seed"),
    "guidance": (GuidanceNode, REFERENCE, ("guidance.law", "pid"), "guidance.law"),
    "mpc": (MpcNode, WRENCH_CMD, ("mpc.horizon", 0), "mpc.horizon"),
    "navigation": (NavigationNode, NAVIGATION_ODOM, ("navigation.imu_rate_hz", -5.0), "navigation.imu_rate_hz"),
}


def own_topics(node):
    """The topics the node publishes or subscribes, but for what every (lifecycle) node has."""
    name, namespace = node.get_name(), node.get_namespace()
    topics = {topic for topic, _ in node.get_publisher_names_and_types_by_node(name, namespace)}
    topics |= {topic for topic, _ in node.get_subscriber_names_and_types_by_node(name, namespace)}
    return topics - {"/rosout", "/parameter_events", f"{node.get_fully_qualified_name()}/transition_event"}


@pytest.mark.parametrize("name", NODES)
def test_a_refused_parameter_fails_the_configure_naming_it_and_leaves_the_node_unconfigured(ros_context, name):
    node_class, _, (parameter, value), named = NODES[name]
    node = node_class(context=ros_context, parameter_overrides=[Parameter(parameter, value=value)])
    try:
        assert node.trigger_configure() == FAILURE
        assert named in node.configure_error and node.transition_exception is None
        assert node._state_machine.current_state[1] == "unconfigured"
        assert own_topics(node) == set() and not list(node.timers)
        with pytest.raises(ConfigError, match=named):
            bring_up(node)
    finally:
        node.destroy_node()


@pytest.mark.parametrize("name", NODES)
def test_configure_makes_the_nodes_topics_and_cleanup_and_shutdown_destroy_them(ros_context, name):
    node_class, topic, _, _ = NODES[name]
    node = node_class(context=ros_context)
    try:
        assert own_topics(node) == set()
        assert node.trigger_configure() == SUCCESS
        assert {topic, DIAGNOSTICS} <= own_topics(node)
        assert node.trigger_cleanup() == SUCCESS
        assert own_topics(node) == set() and not list(node.timers)
        bring_up(node)
        assert node.active and {topic, DIAGNOSTICS} <= own_topics(node)
        assert node.trigger_shutdown() == SUCCESS
        assert own_topics(node) == set() and not list(node.timers) and not node.active
        assert node._state_machine.current_state[1] == "finalized"
    finally:
        node.destroy_node()


def test_the_plant_subscribes_its_command_only_once_configured(ros_context):
    node = PlantNode(context=ros_context)
    try:
        assert WRENCH_CMD not in own_topics(node)
        bring_up(node)
        assert {WRENCH_CMD, ODOM, CLOCK} <= own_topics(node)
    finally:
        node.destroy_node()
