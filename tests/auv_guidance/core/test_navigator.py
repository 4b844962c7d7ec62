"""auv_guidance.core.navigator.Navigator: what it gives when its inputs come as DDS may deliver them."""

import numpy as np

from auv_guidance.core.navigation_measurements import ImuSample, PositionFix
from auv_guidance.core.navigator import AttitudeReading, Navigator
from auv_msgs_py.core.frames import quaternion_from_euler
from auv_msgs_py.core.params import nest
from auv_sim.sil.scenario import load_scenario
from auv_sim.sil.simulation import _filter_inputs
from auv_sim.simulator.assembly import SimulatedPlant

SENSORS = {"navigation.enabled": True, "sensors.imu.enabled": True, "sensors.dvl.enabled": True,
           "sensors.depth.enabled": True, "sensors.usbl.enabled": True}
THRUST = np.array([300.0, 0.0, 0.0, 0.0, 0.0, 30.0])


def node_inputs(measurements):
    """The filter's inputs as the navigation node makes them (auv_guidance.navigation_node.filter_input): an IMU
    message gives its AHRS attitude too, which a start at the first fix takes."""
    inputs = []
    for measurement, made in zip(measurements, _filter_inputs(measurements)):
        if isinstance(made, ImuSample):
            inputs.append(AttitudeReading(made.stamp_ns, quaternion_from_euler(*measurement.attitude)))
        inputs.append(made)
    return inputs


def test_a_first_fix_that_arrives_before_the_imu_samples_taken_before_it_gives_no_estimate_until_they_pass_it():
    """Over DDS the fix and the IMU come by different readers: a fix can be taken before the IMU samples of the
    0.3 s before it. The filter starts at the fix, so there is no estimate of a boundary before it: none is given
    (an estimate of that boundary was once asked for, and the filter refused it inside the node's callback) until
    the IMU reaches a boundary at or after the fix."""
    scenario = load_scenario("tuned", nest(SENSORS))
    world = SimulatedPlant(scenario.plant)
    navigator = Navigator(scenario.navigation, scenario.sample_time)     # from its first fix, as the node's
    arrived = []
    while not any(isinstance(m, PositionFix) for m in arrived):
        arrived += node_inputs(world.step(THRUST).measurements)
    fix = next(m for m in arrived if isinstance(m, PositionFix))
    late = [m for m in arrived
            if isinstance(m, (ImuSample, AttitudeReading)) and m.stamp_ns > fix.stamp_ns - 300_000_000]
    navigator.take([m for m in arrived if not any(m is held for held in late)])     # the fix before them
    assert navigator.filter.initialised
    assert navigator.estimate() == (None, None)
    navigator.take(late)                    # before the filter's start: refused, as any stale sample is
    boundary_ns = int(round(scenario.sample_time * 1e9))
    while navigator.estimate() == (None, None):
        navigator.take(node_inputs(world.step(THRUST).measurements))
    estimate, taken_at = navigator.estimate()
    assert taken_at * boundary_ns >= fix.stamp_ns
    assert np.all(np.isfinite(estimate.eta)) and np.all(np.isfinite(estimate.nu))
