"""The disturbance observer against what its design says: the first-order lag of its bandwidth,
the noise gain of its filter, no bias from a saturated input; and off, nothing changes."""

import numpy as np
import pytest

from auv_mpc.core.controller import CorrectedFeedforward
from auv_mpc.core.minimax import MinimaxMpc
from auv_mpc.core.observer import DisturbanceObserver, noise_gain
from auv_msgs_py.core import frames
from auv_msgs_py.core.vehicle import Vehicle
from auv_sim.sil.scenario import load_scenario
from auv_sim.sil.simulation import simulate
from auv_sim.simulator.plant import Plant

TS = 0.1
FORCE = np.array([60.0, -40.0, 35.0, 1.5, -8.0, 6.0])      # a constant generalised force, FRD [N, N m]
BANDWIDTH = np.array([0.5, 1.0, 2.0, 3.0, 5.0, 10.0])      # rad/s, one per axis


@pytest.fixture(scope="module")
def vehicle(paper_scenario):
    return Vehicle(paper_scenario.vehicle)


def synthetic_velocities(vehicle, taus, chis, steps):
    """nu_k of a model whose chi changes linearly over each sample (its mean is the trapezoid's),
    the force FORCE acting: nu_k = nu_{k-1} + Ts M^-1 (tau_{k-1} + FORCE - (chi_{k-1} + chi_k) / 2)."""
    nus = [np.zeros(6)]
    for k in range(1, steps):
        nus.append(nus[-1] + TS * np.linalg.solve(vehicle.mass, taus[k - 1] + FORCE - 0.5 * (chis[k - 1] + chis[k])))
    return nus


@pytest.mark.parametrize("delay", [0, 1, 2])
def test_a_constant_force_is_estimated_at_the_rate_its_bandwidth_says(vehicle, delay):
    """On a model the samples describe exactly (chi linear over each sample, the velocity integrated
    exactly), the estimate is the sampled first-order lag of the force, 1 - exp(-omega k Ts), k the
    samples since the first the observer could use; with the odometry `delay` samples late too."""
    rng = np.random.default_rng(3)
    steps = 60
    taus = rng.normal(0.0, 200.0, (steps, 6))
    chis = np.array([20.0, -5.0, 60.0, 0.3, 66.0, -2.0]) + np.outer(np.arange(steps), [3.0, 1.0, -2.0, 0.1, 0.5, 1.5])
    nus = synthetic_velocities(vehicle, taus, chis, steps)
    observer = DisturbanceObserver(vehicle.mass, BANDWIDTH, TS, delay_samples=delay)
    for k in range(steps):
        measured = k - delay                  # what the odometry hands over at k
        estimate = observer.update(nus[max(measured, 0)], chis[max(measured, 0)])
        observer.applied(taus[k])
        used = max(measured, 0)               # samples of velocity change the observer has taken
        np.testing.assert_allclose(estimate, (1.0 - np.exp(-BANDWIDTH * used * TS)) * FORCE, rtol=1e-9, atol=1e-9,
                                   err_msg=f"sample {k}")


def test_an_input_paired_with_the_wrong_sample_biases_the_estimate(vehicle):
    """The same data, the odometry 2 samples late, the observer told 0: its estimate is off."""
    rng = np.random.default_rng(3)
    taus = rng.normal(0.0, 200.0, (60, 6))
    chis = np.zeros((60, 6))
    nus = synthetic_velocities(vehicle, taus, chis, 60)
    observer = DisturbanceObserver(vehicle.mass, BANDWIDTH, TS, delay_samples=0)
    for k in range(60):
        estimate = observer.update(nus[max(k - 2, 0)], chis[0])
        observer.applied(taus[k])
    assert np.max(np.abs(estimate - FORCE)) > 50.0


def test_with_the_odometry_two_samples_late_the_observer_that_knows_it_flies():
    """The delay the observer is told (-1: the odometry's own) keeps the loop stable; paired with
    the newest input instead, the MPC with its observer capsized at 2 samples (docs/robustness.md)."""
    over = {"mpc": {"solver": "daqp"}, "sensors": {"odometry": {"delay_samples": 2}},
            "plant": {"model_error": {"damping_scale": 0.8}}, "controller": {"observer": {"enabled": True}}}
    scenario = load_scenario("tuned", over)
    assert scenario.controller.observer.delay_samples == 2
    log = simulate(scenario)
    assert log.complete and log.fault is None
    assert np.degrees(np.max(np.abs(np.array(log.eta)[:, 3]))) <= 12.5


def test_on_the_plant_the_estimate_converges_to_the_force(vehicle, paper_scenario):
    """The real plant under a constant force and no input: once the lag has passed, each axis is
    within what the trapezoidal rule on chi leaves (the untrimmed vehicle, W != B and a 66 N m
    pitch moment at rest, pitches and turns, so chi changes inside a sample): 1 % where the
    bandwidth averages over several samples (omega <= 2 rad/s), 10 % where it hardly filters."""
    plant = Plant(vehicle, TS, paper_scenario.integration_step, paper_scenario.input_bound)
    observer = DisturbanceObserver(vehicle.mass, BANDWIDTH, TS)
    observer.update(plant.nu, vehicle.chi(plant.eta, plant.nu))
    for k in range(1, 101):
        observer.applied(np.zeros(6))
        plant.step(np.zeros(6), FORCE)
        estimate = observer.update(plant.nu, vehicle.chi(plant.eta, plant.nu))
        if k >= 10 / BANDWIDTH[0] / TS:       # five time constants of the slowest axis
            error = np.abs(estimate - FORCE) / np.abs(FORCE)
            assert np.all(error <= np.where(BANDWIDTH <= 2.0, 0.01, 0.10)), (k, error)


def test_with_velocity_noise_the_estimates_spread_is_the_filters_noise_gain(vehicle):
    """White noise n on nu, nothing else: d_hat = filtered (M/Ts)(n_k - n_{k-1}), whose std per
    axis is noise_gain(omega) times the std of (M n)_i (the observer's docstring)."""
    rng = np.random.default_rng(7)
    sigma = np.array([0.05, 0.05, 0.05, np.radians(0.5), np.radians(0.5), np.radians(0.5)])
    observer = DisturbanceObserver(vehicle.mass, BANDWIDTH, TS)
    estimates = []
    for _ in range(40000):
        observer.applied(np.zeros(6))
        estimates.append(observer.update(rng.normal(0.0, sigma), np.zeros(6)).copy())
    spread = np.std(np.array(estimates[1000:]), axis=0)
    expected = noise_gain(BANDWIDTH, TS) * np.sqrt((vehicle.mass ** 2) @ sigma ** 2)
    np.testing.assert_allclose(spread, expected, rtol=0.05)
    assert noise_gain([1.0], TS)[0] == pytest.approx(0.975, abs=1e-3)      # the docstring's figure


def test_a_saturated_input_does_not_bias_the_estimate(vehicle, paper_scenario):
    """A PID 500 m behind its reference commands far beyond the surge bound for the whole run,
    against a 300 N head force; the observer is given the input as applied (clipped), so at the
    terminal speed it estimates the force, not the command's excess over the bound (thousands of N)."""
    scenario = load_scenario("paper", {"controller": {"type": "pid", "observer": {"enabled": True,
                                                                                  "bandwidth_radps": [5.0] * 6}}})
    controller = scenario.controller.build(vehicle, scenario.mpc)
    plant = Plant(vehicle, TS, scenario.integration_step, scenario.input_bound)
    head = np.array([-300.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    ahead = np.array([500.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    for _ in range(300):
        result = controller.solve(plant.eta, plant.nu, ahead)
        assert result.tau[0] == scenario.input_bound[0]
        plant.step(result.tau, head)
    np.testing.assert_allclose(controller.estimate, head, rtol=0, atol=1.0)


def test_off_the_controller_is_the_plain_one_and_the_run_is_unchanged(paper_run, vehicle):
    log, _ = paper_run
    off = load_scenario("paper", {"controller": {"observer": {"enabled": False, "bandwidth_radps": [0.3] * 6}}})
    assert type(off.controller.build(vehicle, off.mpc)) is MinimaxMpc
    again = simulate(off)
    for name in ("eta", "nu", "tau", "reference"):
        np.testing.assert_array_equal(np.array(getattr(again, name)), np.array(getattr(log, name)), err_msg=name)


def test_the_oracle_without_model_error_or_current_is_the_nominal_controller_bit_for_bit(paper_run):
    log, _ = paper_run
    oracle = load_scenario("paper", {"controller": {"oracle": True}})
    assert isinstance(oracle.controller.build(Vehicle(oracle.vehicle), oracle.mpc), CorrectedFeedforward)
    flown = simulate(oracle)
    for name in ("eta", "nu", "tau", "reference"):
        np.testing.assert_array_equal(np.array(getattr(flown, name)), np.array(getattr(log, name)), err_msg=name)


def test_the_oracle_cancels_the_plants_chi_at_the_velocity_relative_to_the_current(paper_scenario):
    """Its feedforward is chi of the plant's model (the model error applied) at nu_r = nu - [R^T v_c; 0]."""
    scenario = load_scenario("paper", {"plant": {"model_error": {"damping_scale": 0.8}},
                                       "controller": {"oracle": True}})
    plant_vehicle = Vehicle(scenario.model_error.apply(scenario.vehicle))
    controller = scenario.controller.build(plant_vehicle, scenario.mpc)
    given = []
    solve = controller.inner.solve

    def spy(*args, feedforward):
        given.append(feedforward)
        return solve(*args, feedforward=feedforward)
    controller.inner.solve = spy
    eta, nu = np.array([1.0, 2.0, 3.0, 0.1, -0.05, 0.7]), np.array([0.8, 0.1, -0.05, 0.02, 0.01, -0.03])
    current = np.array([0.15, -0.1, 0.0])
    controller.solve(eta, nu, np.zeros(6), current_ned=current)
    relative = nu.copy()
    relative[:3] -= frames.rotation_zyx(*eta[3:]).T @ current
    np.testing.assert_array_equal(given[0], plant_vehicle.chi(eta, relative))
    assert np.max(np.abs(given[0] - Vehicle(scenario.vehicle).chi(eta, nu))) > 1.0     # not the nominal chi


def test_the_oracle_flies_where_the_nominal_model_capsizes():
    """Damping 0.7 of the model's (the issue's case): the nominal MPC rolls over, the one given the
    true plant and current completes within the paper's 12.5 deg of roll."""
    over = {"mpc": {"solver": "daqp"}, "simulation": {"t_max_s": 300.0},
            "plant": {"model_error": {"damping_scale": 0.7}, "current": {"speed_mps": 0.2, "direction_deg": 30.0}}}
    nominal = simulate(load_scenario("tuned", over))
    oracle = simulate(load_scenario("tuned", {**over, "controller": {"oracle": True}}))
    roll = lambda log: np.degrees(np.max(np.abs(np.array(log.eta)[:, 3])))    # noqa: E731
    assert roll(nominal) > 90.0
    assert oracle.complete and oracle.fault is None and roll(oracle) <= 12.5
