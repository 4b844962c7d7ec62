"""A vehicle described as data (docs/vehicles.md) through the ROS graph: its file is a --params-file for
every node that builds the vehicle, each builds the plain loop's vehicle from it with the plain loop's
readers, and a key no node knows is refused, naming it. The BlueROV2 Heavy's thrusters take their
setpoints from the MPC node (/auv/thrust_cmd), and the lockstep graph flies the plain loop's run bit for
bit, in one process and as processes, the MPC in thruster space and the PID allocated alike."""

import numpy as np
import pytest
import yaml
from rclpy.exceptions import ParameterUninitializedException
from rclpy.parameter import Parameter
from rosbags.highlevel import AnyReader

from auv_mpc.mpc_node import MpcNode
from auv_msgs_py.core.params import ConfigError, load_parameter_file
from auv_msgs_py.core.schema import VEHICLE_DESCRIPTION
from auv_msgs_py.core.vehicle import vehicle_file
from auv_msgs_py.ros.lifecycle import bring_up
from auv_msgs_py.ros.topics import THRUST_APPLIED, THRUST_CMD
from auv_sim.graph.bringup import run_graph
from auv_sim.graph.run_bag import finish_run_bag, open_run_bag
from auv_sim.plant_node import PlantNode
from auv_sim.recording.report import load_run
from auv_sim.sil.metrics import failure_reason, metrics_from_log
from auv_sim.sil.scenario import VEHICLE_FILE, load_scenario, preset_path
from auv_sim.sil.simulation import simulate

T_MAX_S = 20.0                  # 200 samples: the first leg's acceleration, thrusters at their limits
TIMING_KEYS = {"solve_time_ms", "wall_time_s", "real_time_factor"}


def preset_without_vehicle(tmp_path, preset):
    """A preset as a parameter file a node takes: its own keys, without its choice of vehicle file."""
    data = load_parameter_file(preset_path(preset))
    data.pop(VEHICLE_FILE, None)
    path = tmp_path / f"{preset}-parameters.yaml"
    path.write_text(yaml.safe_dump({"/**": {"ros__parameters": data}}))
    return path


def started(node_class, context, *parameter_files, **overrides):
    return bring_up(node_class(context=context, cli_args=["--ros-args", *(a for f in parameter_files
                                                                           for a in ("--params-file", str(f)))],
                               parameter_overrides=[Parameter(n, value=v) for n, v in overrides.items()]))


def test_a_vehicle_file_is_a_params_file_for_the_nodes_that_build_the_vehicle(tmp_path, ros_context):
    """The BlueROV2 Heavy's file and its preset's parameters, as --params-file: the plant and the MPC build
    the vehicle the plain loop builds from the same files (thrusters, linear damping and all)."""
    scenario = load_scenario("bluerov2")
    files = (vehicle_file("bluerov2_heavy"), preset_without_vehicle(tmp_path, "bluerov2"))
    plant, mpc = started(PlantNode, ros_context, *files), started(MpcNode, ros_context, *files)
    try:
        assert plant._world.config.vehicle == scenario.plant.vehicle
        assert mpc._mpc.vehicle.params == scenario.vehicle
        assert scenario.vehicle.actuators is not None and len(scenario.vehicle.actuators.thrusters) == 8
        assert list(plant.get_parameter("vehicle.actuators.thruster_max_forward_n").value) == [50.01] * 8
    finally:
        plant.destroy_node()
        mpc.destroy_node()


def test_the_naminow_d_leaves_the_optional_keys_declared_and_not_set(ros_context):
    """A Naminow-D node declares every key of a vehicle description, typed and described (what `ros2 param
    list` and `describe` show), with no value: its vehicle is the plain loop's, the neutral one."""
    plant = started(PlantNode, ros_context)
    try:
        for name, entry in VEHICLE_DESCRIPTION.items():
            assert plant.has_parameter(name), name
            descriptor, = plant.describe_parameters([name])
            assert descriptor.type == (Parameter.Type.DOUBLE_ARRAY if entry.kind == "vector"
                                       else Parameter.Type.STRING).value, name
            assert descriptor.description.startswith(entry.description), name
            with pytest.raises(ParameterUninitializedException):
                plant.get_parameter(name)
        assert plant._world.config.vehicle == load_scenario("paper").plant.vehicle
    finally:
        plant.destroy_node()


@pytest.mark.parametrize("name", ["vehicle.actuators.thruster_position_m", "mpc.horizn"])
def test_a_node_refuses_a_parameter_no_node_knows_naming_it(ros_context, name):
    """rclpy would drop it silently; the node refuses it, as the plain loop's readers refuse a key nobody reads.
    A key another node takes (the MPC's mpc.horizon, given to the plant) is no error: one file serves all."""
    with pytest.raises(ConfigError, match=f"unknown parameter\\(s\\) {name}"):
        started(PlantNode, ros_context, **{name: [1.0], "mpc.horizon": 12})


def bluerov2(**controller):
    return load_scenario("bluerov2", {"simulation": {"t_max_s": T_MAX_S}, "controller": controller})


def assert_bit_for_bit(graph_log, plain_log):
    """The same samples, bit for bit (states, references, forces, thrusts), and the same metrics but for timing."""
    for name in ("eta", "nu", "reference", "tau", "thrust"):
        flown, expected = np.asarray(getattr(graph_log, name)), np.asarray(getattr(plain_log, name))
        assert flown.shape == expected.shape and np.array_equal(flown, expected), name
    graph_metrics, plain_metrics = metrics_from_log(graph_log), metrics_from_log(plain_log)
    assert {k: v for k, v in graph_metrics.items() if k not in TIMING_KEYS | {"environment"}} == \
        {k: v for k, v in plain_metrics.items() if k not in TIMING_KEYS | {"environment"}}


@pytest.mark.parametrize("controller", ["mpc", "pid"])
def test_the_lockstep_graph_flies_the_bluerov2_as_the_plain_loop_does(domain_id, controller):
    """Nothing of the plain loop is left out for a vehicle described as data: the MPC's thrusts as it planned
    them in thruster space, the PID's tau allocated by the MPC node as the plain loop's plant allocates it
    (every clipped sample counted the same)."""
    scenario = bluerov2(type=controller)
    assert scenario.plain_loop_only() is None
    plain = simulate(scenario)
    graph_log, monitor = run_graph(scenario, domain_id=domain_id)
    assert graph_log.fault is None and not monitor.faults and len(graph_log.eta) == 201
    assert_bit_for_bit(graph_log, plain)
    thrusters = metrics_from_log(plain)["thrusters"]
    assert thrusters["count"] == 8 and thrusters["samples_at_limit"] > 100
    assert (thrusters["allocation_clipped_samples"] > 100) == (controller == "pid")


def test_the_bluerov2_as_processes_flies_the_plain_loop_and_its_bag_says_so(tmp_path, domain_id):
    """The node executables on their --params-file: the same run; the bag holds the setpoints the MPC sent
    (a JointState per sample, the eight thrusters by name, in newtons) and the thrusts delivered, and the
    report made from the bag alone has the run's thruster metrics."""
    scenario = bluerov2()
    plain = simulate(scenario)
    bag = open_run_bag(tmp_path / "bluerov2", scenario)
    graph_log, monitor = run_graph(scenario, processes=True, domain_id=domain_id, bag=bag)
    finish_run_bag(bag, graph_log, failure_reason(graph_log, scenario.mission))
    assert graph_log.fault is None and not monitor.faults
    assert_bit_for_bit(graph_log, plain)
    recorded, _ = load_run(bag.directory)
    assert metrics_from_log(recorded)["thrusters"] == metrics_from_log(plain)["thrusters"]
    with AnyReader([bag.directory]) as reader:
        topics = {c.topic: c for c in reader.connections}
        assert topics[THRUST_CMD].msgtype == topics[THRUST_APPLIED].msgtype == "sensor_msgs/msg/JointState"
        setpoints = {}
        for _, _, data in reader.messages(connections=[topics[THRUST_CMD]]):
            msg = reader.deserialize(data, topics[THRUST_CMD].msgtype)
            setpoints.setdefault(msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec, msg)
    # One a sample, and one for the state at t_max too, which the plant integrates no further.
    stamps = sorted(setpoints)
    assert stamps == [k * 100_000_000 for k in range(201)]
    first = setpoints[0]
    assert list(first.name) == [f"thruster_{i}" for i in range(1, 9)] and first.header.frame_id == "base_link"
    assert len(first.position) == len(first.velocity) == 0
    # No lag on the BlueROV2's thrusters: what each was told is what it delivered.
    np.testing.assert_array_equal(np.array([setpoints[k].effort for k in stamps[:-1]]), np.array(plain.thrust))


@pytest.mark.parametrize("telemetry", [False, True])
def test_the_lockstep_graph_flies_thruster_faults_as_the_plain_loop_does(domain_id, telemetry):
    """Per-thruster losses and a thruster failing mid-run act in the graph's plant as in the plain loop's;
    with the thrusters' report (controller.thruster_telemetry, the observer on) the MPC node takes
    /auv/thrust_applied of each sample before it solves the next, as the plain loop does: the same run."""
    faults = {"simulation": {"t_max_s": T_MAX_S}, "plant": {"actuators": {
        "thruster_loss_max": 0.3, "thruster_loss_seed": 11, "failed_thruster": 2, "failure_time_s": 5.0}}}
    reported = {"controller": {"thruster_telemetry": telemetry, "observer": {"enabled": telemetry}}}
    scenario = load_scenario("bluerov2", {**faults, **reported})
    plain = simulate(scenario)
    if telemetry:       # the report changed the run: the MPC planned without thruster 2 from sample 51 on
        unreported = simulate(load_scenario("bluerov2", {**faults, "controller": {"observer": {"enabled": True}}}))
        assert not np.array_equal(np.asarray(unreported.tau), np.asarray(plain.tau))
    graph_log, _ = run_graph(scenario, domain_id=domain_id)
    assert graph_log.fault is None
    assert_bit_for_bit(graph_log, plain)
    thrust = np.asarray(plain.thrust)
    assert np.all(thrust[50:, 2] == 0.0) and np.any(thrust[:50, 2] != 0.0)     # failed from 5 s (sample 50) on
    # The stop each counts, from its own record (the graph's from the MPC node's /diagnostics): planned without
    # from the sample after the one it stopped in, and nothing counted without the report.
    assert graph_log.thrusters_planned_without == plain.thrusters_planned_without
    assert plain.thrusters_planned_without == ([(2, pytest.approx(5.1))] if telemetry else None)
