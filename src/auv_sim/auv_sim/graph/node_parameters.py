"""The scenario's parameters as the graph's nodes declare them: overrides for the in-process
nodes, a ROS 2 parameter file (`--params-file`) for the node processes; and which nodes a scenario's
graph has, with their remappings."""

from pathlib import Path

import yaml

from auv_msgs_py.ros.parameters import flatten, nest, ros_value
from auv_msgs_py.ros.topics import (
    CONTROL_ODOM,
    CURRENT,
    DIAGNOSTICS,
    DISTURBANCE,
    DISTURBANCE_ESTIMATE,
    DVL,
    GROUND_TRUTH,
    IMU,
    MISSION_STATUS,
    ODOM,
    POSITION_FIX,
    PRESSURE,
    REFERENCE,
    THRUST_APPLIED,
    THRUST_CMD,
    WRENCH_APPLIED,
    WRENCH_CMD,
    relative,
)
from auv_sim.recording.run_assembler import RunAssembler
from auv_sim.sil.scenario import Scenario

# The streams whose every sample the launcher's monitor and recorder must have: their writers wait for their
# readers before a node answers its first sample (auv_msgs_py.ros.node_support.ReaderGate).
GATED_STREAMS = (ODOM, GROUND_TRUTH, WRENCH_APPLIED, THRUST_APPLIED, DISTURBANCE, CURRENT, REFERENCE, MISSION_STATUS,
                 WRENCH_CMD, THRUST_CMD, DISTURBANCE_ESTIMATE, DIAGNOSTICS, IMU, DVL, PRESSURE, POSITION_FIX)
NEWEST_SAMPLE_TOPICS = (ODOM, MISSION_STATUS)   # auv_sim.graph.monitor.NewestSample's readers of the streams
SENSOR_TOPICS = (IMU, DVL, PRESSURE, POSITION_FIX)


def ros_parameters(scenario: Scenario):
    """The scenario's parameters as the nodes declare them (auv_msgs_py.ros.parameters.ros_value).

    Every value is already within its declared range: load_scenario checked each against the
    schema the nodes' descriptors come from, so no node process refuses its parameters (one that
    did would only die and be respawned)."""
    return {name: ros_value(name, value) for name, value in flatten(scenario.parameters).items()}


def graph_nodes(navigation):
    """The graph's node executables, each with its remappings ([(from, to)] topic names relative to the vehicle's
    namespace, so that they hold in any).

    With navigation (navigation.enabled) the navigation node joins the chain and guidance plans from
    the state the MPC node makes of its estimates (/auv/control/odom; auv_mpc.mpc_node), not from the
    plant's odometry: the plain loop's order (auv_sim.sil.simulation)."""
    if not navigation:
        return {"plant_node": [], "guidance_node": [], "mpc_node": []}
    return {"plant_node": [], "navigation_node": [], "guidance_node": [(relative(ODOM), relative(CONTROL_ODOM))],
            "mpc_node": []}


def odometry_listeners(navigation, recorded):
    """How many subscribe to /auv/odom in a graph: guidance and the MPC (not with navigation: they plan
    on the navigation's estimates), the launcher's monitor and newest-sample reader, and the recorder."""
    return (0 if navigation else 2) + 2 + (1 if recorded else 0)


def expected_readers(navigation, recorded, thrusters, monitored=True, telemetry=False):
    """`sil.expected_readers` of a graph run by `auv-sil run`: for each of GATED_STREAMS, the readers on it of
    the graph's nodes, of the launcher's monitor and newest-sample reader (`monitored`; sil.launch.py has
    none), and of the recorder, as 'TOPIC=COUNT ...' (topics nobody reads left out).

    In the graph, guidance and the MPC read the odometry (not with navigation: they plan on the navigation's
    estimates, odometry_listeners), the MPC the reference, the plant the mission's progress and the command
    (the thruster setpoints of a vehicle with `thrusters`, else the wrench), the navigation node the sensors,
    and with the thrusters' report (`telemetry`, controller.thruster_telemetry) the MPC the thrusts delivered."""
    readers = dict.fromkeys(GATED_STREAMS, 1 if recorded else 0)
    in_graph = {ODOM: 0 if navigation else 2, REFERENCE: 1, MISSION_STATUS: 1,
                THRUST_CMD if thrusters else WRENCH_CMD: 1, **dict.fromkeys(SENSOR_TOPICS, 1 if navigation else 0),
                THRUST_APPLIED: 1 if telemetry else 0}
    for topic in GATED_STREAMS:
        launcher = (topic in RunAssembler.topics) + (topic in NEWEST_SAMPLE_TOPICS) if monitored else 0
        readers[topic] += in_graph.get(topic, 0) + launcher
    return " ".join(f"{topic}={count}" for topic, count in readers.items() if count)


def write_parameter_file(parameters, path):
    """Parameters as a ROS 2 parameter file for `--params-file` (every node reads it)."""
    Path(path).write_text(yaml.safe_dump({"/**": {"ros__parameters": nest(parameters)}}, sort_keys=False))
