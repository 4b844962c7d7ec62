"""The plant of a vehicle with thrusters (auv_sim.simulator.assembly, .actuators): a thrust per thruster,
each saturated to its own limits and lagged by its own time constant, tau = B u; a generalised force
allocated as B^+ tau clipped, the clipping counted."""

import math

import numpy as np
import pytest

from auv_msgs_py.core.params import ConfigError, Section, deep_merge, load_parameter_file, package_config
from auv_msgs_py.core.vehicle import vehicle_file
from auv_sim.simulator.assembly import SimulatedPlant, read_plant_config

FORWARD, REVERSE = 50.01, -40.21        # the T200's at 16 V (bluerov2_heavy.yaml)


def bluerov2(**vehicle_changes):
    """auv_msgs_py's defaults over the BlueROV2 Heavy's file, in still water without waves."""
    data = deep_merge(load_parameter_file(vehicle_file("bluerov2_heavy")),
                      load_parameter_file(package_config("auv_msgs_py") / "defaults.yaml"))
    data["waves"]["enabled"] = False
    deep_merge(data["vehicle"], vehicle_changes)
    return data


def world(data):
    return SimulatedPlant(read_plant_config(Section(data)))


def test_a_thrust_vector_is_saturated_per_thruster_and_applied_as_b_u():
    plant = world(bluerov2())
    command = np.array([80.0, -80.0, 10.0, -10.0, 0.0, 60.0, -45.0, 20.0])
    sample = plant.step(np.zeros(6), command)
    expected = np.clip(command, REVERSE, FORWARD)
    np.testing.assert_array_equal(sample.thrust, expected)
    allocation = plant.thrusters.allocation
    np.testing.assert_array_equal(sample.applied, allocation @ expected)
    assert not sample.allocation_clipped


def test_a_generalised_force_is_allocated_by_the_pseudo_inverse_and_its_clipping_counted():
    plant = world(bluerov2())
    allocation = plant.thrusters.allocation
    small = np.array([20.0, -10.0, 15.0, 0.5, -0.5, 1.0])
    sample = plant.step(small)
    assert not sample.allocation_clipped
    np.testing.assert_allclose(sample.applied, small, atol=1e-9)     # B B^+ = I: B has full row rank
    np.testing.assert_allclose(sample.thrust, np.linalg.pinv(allocation) @ small, atol=1e-12)
    large = np.array([400.0, 0.0, 0.0, 0.0, 0.0, 30.0])               # beyond four horizontal T200s
    sample = plant.step(large)
    assert sample.allocation_clipped
    assert np.all(sample.thrust <= FORWARD) and np.all(sample.thrust >= REVERSE)
    np.testing.assert_array_equal(sample.thrust, np.clip(np.linalg.pinv(allocation) @ large, REVERSE, FORWARD))
    assert sample.applied[0] < large[0]


def test_each_thruster_follows_its_command_with_its_own_time_constant():
    constants = [0.5, 0.0, 1.0, 0.0, 2.0, 0.0, 0.0, 0.25]
    data = bluerov2()
    data["vehicle"]["actuators"]["thruster_time_constants_s"] = constants
    plant, command = world(data), np.full(8, 30.0)
    for k in range(1, 6):
        sample = plant.step(np.zeros(6), command)
        expected = [30.0 * (1.0 - math.exp(-k * 0.1 / t)) if t > 0.0 else 30.0 for t in constants]
        np.testing.assert_allclose(sample.thrust, expected, rtol=1e-12)


def test_per_axis_actuator_faults_are_refused_on_a_vehicle_with_thrusters():
    data = bluerov2()
    data["plant"]["actuators"]["failed_axis"] = 2
    with pytest.raises(ConfigError, match="plant.actuators: .* leave bound_scale, time_constant_s and failed_axis"):
        read_plant_config(Section(data))


def faulty(**faults):
    data = bluerov2()
    data["plant"]["actuators"].update(faults)
    return world(data)


def test_each_thruster_loses_its_own_share_and_the_failed_one_delivers_nothing_from_its_time():
    """Faults per thruster, not per axis: each thruster's thrust times its own 1 - l_i (l_i in [0, 0.3], drawn
    by the seed), the failed one zero from failure_time_s; the force is B of what was delivered."""
    command = np.array([30.0, -30.0, 20.0, -20.0, 10.0, 10.0, -10.0, 40.0])
    plant = faulty(thruster_loss_max=0.3, thruster_loss_seed=7, failed_thruster=5, failure_time_s=0.2)
    efficiency = plant.thrusters.efficiency
    assert np.all(efficiency >= 0.7) and np.all(efficiency <= 1.0) and len(set(efficiency.tolist())) == 8
    for k in range(4):                                  # samples at 0, 0.1, 0.2, 0.3 s
        sample = plant.step(np.zeros(6), command)
        expected = efficiency * command
        if k >= 2:
            expected[5] = 0.0
        np.testing.assert_array_equal(sample.thrust, expected)
        np.testing.assert_array_equal(sample.applied, plant.thrusters.allocation @ expected)
    again = faulty(thruster_loss_max=0.3, thruster_loss_seed=7).thrusters.efficiency
    other = faulty(thruster_loss_max=0.3, thruster_loss_seed=8).thrusters.efficiency
    assert np.array_equal(again, efficiency) and not np.array_equal(other, efficiency)


def test_no_thruster_fault_delivers_the_thrusts_as_before():
    command = np.array([30.0, -30.0, 20.0, -20.0, 10.0, 10.0, -10.0, 40.0])
    plain, neutral = world(bluerov2()), faulty(thruster_loss_max=0.0, failed_thruster=-1, thruster_loss_seed=3)
    for _ in range(3):
        expected, flown = plain.step(np.zeros(6), command), neutral.step(np.zeros(6), command)
        np.testing.assert_array_equal(expected.thrust, flown.thrust)


def test_thruster_faults_are_refused_naming_the_field_where_they_cannot_apply():
    with pytest.raises(ConfigError, match="plant.actuators.failed_thruster: 8, and the vehicle has 8 thrusters"):
        faulty(failed_thruster=8)
    data = deep_merge(load_parameter_file(vehicle_file()),                            # the Naminow-D's box
                      load_parameter_file(package_config("auv_msgs_py") / "defaults.yaml"))
    data["plant"]["actuators"]["thruster_loss_max"] = 0.2
    with pytest.raises(ConfigError, match="plant.actuators.thruster_loss_max, failed_thruster: .* no thrusters"):
        read_plant_config(Section(data))
