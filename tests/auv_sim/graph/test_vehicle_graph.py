"""A vehicle described as data (docs/vehicles.md) through the ROS graph: its file is a --params-file for
every node that builds the vehicle, each builds the plain loop's vehicle from it with the plain loop's
readers, and a key no node knows is refused, naming it."""

import pytest
import yaml
from rclpy.exceptions import ParameterUninitializedException
from rclpy.parameter import Parameter

from auv_mpc.mpc_node import MpcNode
from auv_msgs_py.core.params import ConfigError, load_parameter_file
from auv_msgs_py.core.schema import VEHICLE_DESCRIPTION
from auv_msgs_py.core.vehicle import vehicle_file
from auv_sim.plant_node import PlantNode
from auv_sim.sil.scenario import VEHICLE_FILE, load_scenario, preset_path


def preset_without_vehicle(tmp_path, preset):
    """A preset as a parameter file a node takes: its own keys, without its choice of vehicle file."""
    data = load_parameter_file(preset_path(preset))
    data.pop(VEHICLE_FILE, None)
    path = tmp_path / f"{preset}-parameters.yaml"
    path.write_text(yaml.safe_dump({"/**": {"ros__parameters": data}}))
    return path


def started(node_class, context, *parameter_files, **overrides):
    return node_class(context=context, cli_args=["--ros-args", *(a for f in parameter_files
                                                                  for a in ("--params-file", str(f)))],
                      parameter_overrides=[Parameter(n, value=v) for n, v in overrides.items()])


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
