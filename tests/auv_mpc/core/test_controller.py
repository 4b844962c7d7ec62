"""auv_mpc.core.controller: a retuned controller is the new parameters' own controller, its state kept."""

import numpy as np
import pytest

from auv_mpc.core.controller import controller_tuning, retuned
from auv_mpc.core.observer import DisturbanceObserver
from auv_msgs_py.core.params import ConfigError, flatten
from auv_msgs_py.core.vehicle import Vehicle
from auv_sim.sil.scenario import load_scenario

ETA = np.array([1.0, -2.0, 3.0, 0.05, -0.1, 0.3])
NU = np.array([0.8, 0.05, -0.02, 0.01, 0.02, -0.03])
Y_REF = np.array([4.0, 1.0, 5.0, 0.0, 0.2, 0.6])


def setup(solver, **controller):
    scenario = load_scenario("paper", {"mpc": {"solver": solver}, "controller": controller})
    tuning = controller_tuning(flatten(scenario.parameters), scenario.sample_time, scenario.input_bound,
                               scenario.odometry.delay_samples)
    vehicle = Vehicle(scenario.vehicle)
    return scenario, tuning, vehicle, scenario.controller.build(vehicle, scenario.mpc)


@pytest.mark.parametrize("solver", ["osqp", "daqp"])
def test_after_a_change_of_the_weights_the_next_solve_is_a_fresh_controllers(solver):
    scenario, tuning, vehicle, mpc = setup(solver)
    for k in range(3):                          # a warm start of its own, that the rebuild must drop
        mpc.solve(ETA + 0.1 * k, NU, Y_REF)
    new = {"q": [20.0, 20.0, 20.0, 1.0, 1.0, 1.0], "d_bar": [0.1] * 6, "horizon": 12}
    tuning.stage({f"mpc.{name}": value for name, value in new.items()})
    parsed, changes = tuning.take(300_000_000)
    mpc = retuned(mpc, parsed, changes)
    # A controller built as a run with these values from the start builds it: the preset, overridden.
    preset = load_scenario("paper", {"mpc": {"solver": solver, **new}})
    fresh = preset.controller.build(Vehicle(preset.vehicle), preset.mpc)
    assert mpc.params.horizon == 12 and np.array_equal(mpc.params.q, [20.0, 20.0, 20.0, 1.0, 1.0, 1.0])
    for k in range(3):                          # and the ones after it too
        a, b = mpc.solve(ETA + 0.1 * k, NU, Y_REF), fresh.solve(ETA + 0.1 * k, NU, Y_REF)
        assert np.array_equal(a.tau, b.tau) and np.array_equal(a.dnu, b.dnu)


def test_a_change_that_is_not_the_mpcs_leaves_its_qp_and_warm_start_alone():
    scenario, tuning, vehicle, mpc = setup("osqp", observer={"enabled": True})
    mpc.solve(ETA, NU, Y_REF)
    inner = mpc.inner
    tuning.stage({"controller.observer.bandwidth_radps": [2.0] * 6})
    mpc = retuned(mpc, *tuning.take(0))
    assert mpc.inner is inner


def test_the_observer_keeps_its_estimate_and_filters_at_the_new_bandwidth():
    scenario, tuning, vehicle, controller = setup("daqp", observer={"enabled": True, "bandwidth_radps": [1.0] * 6})
    for k in range(4):
        controller.solve(ETA, NU * (1 + 0.1 * k), Y_REF)
    before = controller.observer.estimate.copy()
    # The same observer history, filtered from here at 5 rad/s: one built at 5 rad/s, given the estimate.
    reference = DisturbanceObserver(vehicle.mass, np.full(6, 5.0), scenario.sample_time)
    reference.estimate, reference._previous = before.copy(), controller.observer._previous
    reference._inputs.extend(controller.observer._inputs)
    tuning.stage({"controller.observer.bandwidth_radps": [5.0] * 6})
    controller = retuned(controller, *tuning.take(0))
    assert np.array_equal(controller.observer.estimate, before)
    chi = vehicle.chi(ETA, NU * 1.5)
    assert np.array_equal(controller.observer.update(NU * 1.5, chi), reference.update(NU * 1.5, chi))


def test_the_pid_keeps_its_integral_under_new_gains():
    scenario, tuning, vehicle, pid = setup("daqp", type="pid")
    for _ in range(5):
        pid.solve(ETA, NU, Y_REF)
    integral = pid._integral.copy()
    assert np.any(integral != 0.0)
    tuning.stage({"controller.pid.natural_frequency_radps": [0.5] * 6})
    pid = retuned(pid, *tuning.take(0))
    assert np.array_equal(pid.params.natural_frequency, np.full(6, 0.5))
    assert np.array_equal(pid._integral, np.clip(integral, -pid._integral_limit, pid._integral_limit))


@pytest.mark.parametrize("changes, words", [
    ({"mpc.r": [0.0] * 6}, "mpc.r: expected a list of 6 numbers in [1e-09"),
    ({"mpc.q": [1.0] * 5}, "mpc.q: expected a list of 6 or 36 numbers"),
    ({"mpc.control_horizon": 11}, "mpc.control_horizon: expected 1 <= Nu <= N = 10, got 11"),
    ({"mpc.solver": "osqp"}, "mpc.solver: read-only while the run flies"),
    ({"mpc.q": [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0] + [0.0] * 29}, "mpc.q: Q must be diagonal"),
])
def test_a_refused_change_names_the_parameter_and_leaves_the_controller_as_it_was(changes, words):
    _, tuning, _, mpc = setup("daqp")
    with pytest.raises(ConfigError) as error:
        tuning.stage(changes)
    assert words in str(error.value)
    assert tuning.take(0) == (None, [])
