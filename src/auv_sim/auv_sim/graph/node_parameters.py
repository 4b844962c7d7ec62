"""The scenario's parameters as the graph's nodes declare them: overrides for the in-process
nodes, a ROS 2 parameter file (`--params-file`) for the node processes; and which nodes a scenario's
graph has, with their remappings."""

from pathlib import Path

import yaml

from auv_msgs_py.ros.parameters import flatten, nest, ros_value
from auv_msgs_py.ros.topics import CONTROL_ODOM, ODOM
from auv_sim.sil.scenario import Scenario


def ros_parameters(scenario: Scenario):
    """The scenario's parameters as the nodes declare them (auv_msgs_py.ros.parameters.ros_value).

    Every value is already within its declared range: load_scenario checked each against the
    schema the nodes' descriptors come from, so no node process refuses its parameters (one that
    did would only die and be respawned)."""
    return {name: ros_value(name, value) for name, value in flatten(scenario.parameters).items()}


def graph_nodes(navigation):
    """The graph's node executables, each with its remappings ([(from, to)] topic names).

    With navigation (navigation.enabled) the navigation node joins the chain and guidance plans from
    the state the MPC node makes of its estimates (/auv/control/odom; auv_mpc.mpc_node), not from the
    plant's odometry: the plain loop's order (auv_sim.sil.simulation)."""
    if not navigation:
        return {"plant_node": [], "guidance_node": [], "mpc_node": []}
    return {"plant_node": [], "navigation_node": [], "guidance_node": [(ODOM, CONTROL_ODOM)], "mpc_node": []}


def odometry_listeners(navigation, recorded):
    """How many subscribe to /auv/odom in a graph: guidance and the MPC (not with navigation: they plan
    on the navigation's estimates), the launcher's monitor and newest-sample reader, and the recorder."""
    return (0 if navigation else 2) + 2 + (1 if recorded else 0)


def write_parameter_file(parameters, path):
    """Parameters as a ROS 2 parameter file for `--params-file` (every node reads it)."""
    Path(path).write_text(yaml.safe_dump({"/**": {"ros__parameters": nest(parameters)}}, sort_keys=False))
