"""The plain loop with the thrusters' report (controller.thruster_telemetry): it changes a run only where a
thruster stops, and then keeps the BlueROV2 Heavy upright where the state alone could not
(docs/vehicles.md, "What the roll after a failure is made of")."""

import numpy as np
import pytest

from auv_msgs_py.core.params import nest
from auv_sim.sil.metrics import metrics_from_log
from auv_sim.sil.scenario import load_scenario
from auv_sim.sil.simulation import simulate

LATE_ODOMETRY = {"mpc.solver": "daqp", "controller.observer.enabled": True, "controller.latency.enabled": True,
                 "sensors.odometry.delay_samples": 1}
ROLL_LIMIT_DEG = 12.5       # the ROV box's criterion (rov-robustness.yaml)


def fly(telemetry, **overrides):
    return simulate(load_scenario("bluerov2", nest({**LATE_ODOMETRY, **overrides,
                                                    "controller.thruster_telemetry": telemetry})))


def test_with_no_thruster_stopping_the_run_is_the_one_without_telemetry_bit_for_bit():
    """Telemetry acts on a stop only: thruster losses (every thruster turning) change nothing."""
    losses = {"simulation.t_max_s": 30.0, "plant.actuators.thruster_loss_max": 0.3,
              "plant.actuators.thruster_loss_seed": 4}
    without, with_telemetry = fly(False, **losses), fly(True, **losses)
    for name in ("eta", "tau", "thrust"):
        assert np.array_equal(np.asarray(getattr(without, name)), np.asarray(getattr(with_telemetry, name))), name
    thrusters = metrics_from_log(with_telemetry)["thrusters"]
    assert (thrusters["stops_detected"], thrusters["first_stop_detected_s"]) == (0, None)


@pytest.mark.validation
def test_a_vertical_thruster_failing_at_cruise_rolls_the_rov_past_the_limit_unless_it_reports_it():
    """Thruster 5 (front-right vertical) holds about 22 N of the horizontal thrusters' pitch trim when it
    stops at 20 s; its loss is a roll moment of about 22 N x 0.218 m on 0.45 kg m^2. Learnt from the
    state, a sample late, it rolls the ROV past the criterion; known from the thrusters in the sample
    after, the MPC shares its load among the others first."""
    failure = {"simulation.t_max_s": 30.0, "plant.actuators.failed_thruster": 5,
               "plant.actuators.failure_time_s": 20.0}
    rolls = {}
    for telemetry in (False, True):
        log = fly(telemetry, **failure)
        after = np.asarray(log.time) >= 20.0
        rolls[telemetry] = float(np.degrees(np.max(np.abs(np.asarray(log.eta)[after, 3]))))
        thrusters = metrics_from_log(log)["thrusters"]
        if telemetry:       # the run's metrics count the stop the MPC learnt of, from the sample after it
            assert (thrusters["stops_detected"], thrusters["first_stop_detected_s"]) == (1, pytest.approx(20.1))
        else:               # and without the report say nothing of it (its rows keep their columns)
            assert "stops_detected" not in thrusters and "first_stop_detected_s" not in thrusters
    assert rolls[False] > ROLL_LIMIT_DEG > rolls[True]
    assert rolls[True] < 0.5 * rolls[False], rolls
