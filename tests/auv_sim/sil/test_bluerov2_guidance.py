"""The bluerov2 preset's guidance (auv_sim config/bluerov2.yaml: ALOS, Delta = 3 rho_c) against the paper's
LOS on the BlueROV2 Heavy: a 40 m leg at 5 m depth in a steady 0.3 m/s cross current, the MPC on DAQP
with its disturbance observer, no waves. The paper's law, steering at the waypoint from wherever the
vehicle is, bends the leg into the pursuit curve of its drift angle, whatever the observer estimates;
ALOS, steering at the line with an estimate of that angle, takes the cross-track error to zero."""

import math

import numpy as np
import pytest

from auv_sim.sil.overrides import nest
from auv_sim.sil.scenario import load_scenario
from auv_sim.sil.simulation import simulate

LEG_LENGTH_M = 40.0          # due east of the start, level, 5 m down
DEPTH_M = 5.0


def fly_the_leg(mission, law):
    """The logged positions (east, north) [m] of the leg flown under `law`."""
    log = simulate(load_scenario("bluerov2", nest({
        "guidance.law": law, "guidance.mission_file": str(mission), "waves.enabled": False,
        "mpc.solver": "daqp", "controller.observer.enabled": True,
        "plant.initial_position_m": [0.0, 0.0, -DEPTH_M],
        "plant.current.speed_mps": 0.3, "plant.current.direction_deg": 90.0,     # towards ENU north: across
        "simulation.t_max_s": 150.0})))
    assert log.complete, law
    north_east_down = np.asarray(log.eta)[:, :3]
    return north_east_down[:, 1], north_east_down[:, 0]


@pytest.fixture(scope="module")
def leg_flights(tmp_path_factory):
    """law -> (east, north) of each sample [m]: the leg runs along north = 0."""
    mission = tmp_path_factory.mktemp("leg") / "leg.yaml"
    mission.write_text("frame_id: map\nwaypoints:\n  - {name: E, x: %r, y: 0.0, z: %r}\n"
                       % (LEG_LENGTH_M, -DEPTH_M))
    return {law: fly_the_leg(mission, law) for law in ("los", "alos")}


def test_alos_takes_the_bluerov2s_cross_track_error_to_zero_in_a_cross_current(leg_flights):
    """Measured: within 2 cm from 15 m along the leg to 5 m before its end (the sphere of acceptance
    takes the waypoint 1 m before it)."""
    east, north = leg_flights["alos"]
    settled = (east >= 15.0) & (east <= LEG_LENGTH_M - 5.0)
    assert settled.sum() > 200
    assert np.abs(north[settled]).max() < 0.05


def test_the_papers_law_leaves_the_pursuit_curve_of_its_drift_angle_observer_notwithstanding(leg_flights):
    """The MPC chases a point rho_c ahead that moves with it and flies at its thrusters' limits, so it
    drifts with the flow at an angle delta from the bearing to the waypoint, observer or not (measured:
    25 deg). Steering at the waypoint, the course turns with the bearing: in polar coordinates about the
    waypoint dr/ds = -cos(delta) and r dphi/ds = sin(delta), so the vehicle's angle from the leg grows as
    phi = tan(delta) ln(l / r) and its cross-track error is y = r sin(tan(delta) ln(l / r)), largest near
    r = l / e at about l tan(delta) / e: an offset that grows with the leg length l. Measured: a peak of
    6.4 m where the curve of the median delta has 6.5 m."""
    east, north = leg_flights["los"]
    step_east, step_north = np.diff(east), np.diff(north)
    distance = np.hypot(LEG_LENGTH_M - east, north)[:-1]
    bearing = np.arctan2(-north[:-1], LEG_LENGTH_M - east[:-1])
    drift = np.angle(np.exp(1j * (np.arctan2(step_north, step_east) - bearing)))
    delta = float(np.median(drift[(distance > 10.0) & (distance < 30.0)]))
    assert math.radians(10.0) < delta < math.radians(40.0)
    r = np.linspace(0.01, LEG_LENGTH_M, 4000)
    predicted_peak = float(np.max(r * np.sin(math.tan(delta) * np.log(LEG_LENGTH_M / r))))
    measured_peak = float(np.max(np.abs(north)))
    assert measured_peak > 3.0
    assert abs(measured_peak - predicted_peak) < 0.1 * predicted_peak


@pytest.mark.parametrize("pitch_reference", ["level", "leg"])
def test_the_preset_dives_by_heave_level_where_the_papers_reference_pitches_down_the_leg(pitch_reference):
    """The preset's first leg dives 5 m over 10 m (theta_p = -26.6 deg). Flown level (the preset's
    guidance.pitch_reference), the reference's pitch is 0 at every sample and the ROV keeps within a few
    degrees of it (1.3 at most) while its vertical thrusters take it down; with the paper's leg reference it pitches
    nose down by about theta_p. Either way it reaches the first waypoint at 5 m."""
    log = simulate(load_scenario("bluerov2", nest({
        "guidance.pitch_reference": pitch_reference, "waves.enabled": False, "mpc.solver": "daqp",
        "simulation.t_max_s": 40.0})))
    first_leg = np.asarray(log.active) == 0
    assert log.reached and log.reached[0][0] == 0, pitch_reference
    pitch_deg = np.degrees(np.asarray(log.eta)[first_leg, 4])
    reference_pitch_deg = np.degrees(np.asarray(log.reference)[first_leg, 4])
    leg_pitch_deg = -math.degrees(math.atan2(5.0, 10.0))
    if pitch_reference == "level":
        assert np.all(reference_pitch_deg == 0.0)
        assert np.max(np.abs(pitch_deg)) < 2.0
    else:
        np.testing.assert_allclose(reference_pitch_deg, leg_pitch_deg)
        assert np.min(pitch_deg) < 0.8 * leg_pitch_deg
