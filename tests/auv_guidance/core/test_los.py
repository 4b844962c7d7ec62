"""The LOS law and the waypoint manager (paper Sec. 3.1, DESIGN section 6)."""

import dataclasses

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from auv_guidance.core import los
from auv_guidance.core.los import LosGuidance, LosParameters

PARAMS = LosParameters(circle_of_acceptance=0.5, sphere_of_acceptance=3.0)
coordinate = st.floats(-100.0, 100.0)


def eta_at(position, yaw=0.0):
    return np.array([*position, 0.0, 0.0, yaw])


@given(coordinate, coordinate, coordinate, coordinate, coordinate, st.floats(-30.0, 30.0))
def test_los_point_on_the_circle_along_the_bearing_with_the_slope(x, y, z, xp, yp, zp):
    position, target = np.array([x, y, z]), np.array([xp, yp, zp])
    horizontal = np.hypot(xp - x, yp - y)
    if horizontal < 1.0:
        return   # near-vertical geometry has its own test
    x_los, y_los, z_los = LosGuidance(PARAMS, [target]).los_point(position, target)
    rho_c = PARAMS.circle_of_acceptance
    assert np.hypot(x_los - x, y_los - y) == pytest.approx(rho_c)
    bearing = np.arctan2(yp - y, xp - x)
    assert np.arctan2(y_los - y, x_los - x) == pytest.approx(bearing, abs=1e-9)
    # z_los = z + tan(theta_0) rho_c: the LOS point keeps the slope to the waypoint
    # (capped at the waypoint's depth when the waypoint is closer than rho_c).
    expected = z + np.clip((zp - z) / horizontal * rho_c, -abs(zp - z), abs(zp - z))
    assert z_los == pytest.approx(expected)


def test_waypoint_straight_below_is_bounded():
    guidance = LosGuidance(PARAMS, [[0.0, 0.0, 20.0]])
    reference = guidance.update(eta_at([0.0, 0.0, 0.0], yaw=0.7))
    assert np.all(np.isfinite(reference))
    np.testing.assert_allclose(reference[:3], [0.0, 0.0, 20.0])   # never past the waypoint
    assert reference[4] == pytest.approx(-PARAMS.max_pitch_reference)
    assert reference[5] == pytest.approx(0.7)                      # heading kept
    # Just off the vertical: horizontally rho_c towards it, vertically no further than it.
    x_los, y_los, z_los = guidance.los_point(np.array([1e-4, 0.0, 0.0]), np.array([0.0, 0.0, 20.0]))
    assert np.isfinite(z_los) and 0.0 < z_los <= 20.0


def test_switching_inside_the_sphere_of_acceptance():
    waypoints = [[10.0, 0.0, 0.0], [20.0, 0.0, 0.0]]
    guidance = LosGuidance(PARAMS, waypoints)
    guidance.update(eta_at([0.0, 0.0, 0.0]))
    guidance.update(eta_at([10.0 - 3.0 - 1e-6, 0.0, 0.0]))
    assert guidance.active == 0
    guidance.update(eta_at([10.0, 2.0, 2.0]))        # 2.83 m from it, in 3-D
    assert guidance.active == 1 and guidance.reached == [0]


def test_orientation_reference_follows_the_leg():
    # NED: a leg going north-east and down (diving) wants nose down, theta_p < 0.
    guidance = LosGuidance(PARAMS, [[30.0, 30.0, 10.0]])
    reference = guidance.update(eta_at([0.0, 0.0, 0.0]))
    assert reference[3] == 0.0
    assert reference[5] == pytest.approx(np.pi / 4)
    assert reference[4] == pytest.approx(-np.arctan(10.0 / np.hypot(30.0, 30.0)))


@pytest.mark.parametrize("law", ["los", "ilos", "alos"])
def test_a_level_reference_keeps_the_los_point_and_zeroes_only_the_pitch(law):
    """guidance.pitch_reference level: pitch 0 on climbing and diving legs (and at the destination), every other
    entry the leg reference's, the laws' states alike, off the leg and across a switch."""
    waypoints = [[30.0, 30.0, 10.0], [60.0, 30.0, 0.0]]
    params = dataclasses.replace(PARAMS, law=law, lookahead_horizontal=5.0, lookahead_vertical=5.0)
    leg = LosGuidance(params, waypoints)
    level = LosGuidance(dataclasses.replace(params, pitch_reference="level"), waypoints)
    pitches = []
    for position in ([0.0, 0.0, 0.0], [10.0, 12.0, 5.0], [29.5, 29.0, 9.0], [45.0, 31.0, 4.0], [60.0, 30.0, 0.0]):
        expected, reference = leg.update(eta_at(position)), level.update(eta_at(position))
        assert reference[4] == 0.0
        pitches.append(expected[4])
        np.testing.assert_array_equal(np.delete(reference, 4), np.delete(expected, 4))
        assert level.state == leg.state and level.reached == leg.reached
    assert level.complete and min(pitches) < -0.2 and max(pitches) > 0.2     # it dived and climbed


@pytest.mark.parametrize("field, value", [("law", "ALOS"), ("pitch_reference", "Level")])
def test_a_misspelt_choice_made_in_code_is_refused_naming_its_field(field, value):
    with pytest.raises(ValueError, match=f"{field}: expected one of"):
        LosParameters(**{field: value})


def test_a_retune_to_level_zeroes_the_next_references_pitch():
    guidance = LosGuidance(PARAMS, [[30.0, 30.0, 10.0]])
    assert guidance.update(eta_at([0.0, 0.0, 0.0]))[4] < -0.2
    guidance.retune(dataclasses.replace(PARAMS, pitch_reference="level"))
    assert guidance.update(eta_at([1.0, 1.0, 0.5]))[4] == 0.0


def test_destination_held_after_the_last_waypoint():
    guidance = LosGuidance(PARAMS, [[10.0, 0.0, 0.0], [10.0, 10.0, 0.0]])
    guidance.update(eta_at([0.0, 0.0, 0.0]))
    guidance.update(eta_at([9.0, 0.0, 0.0]))
    reference = guidance.update(eta_at([10.0, 8.0, 0.0]))
    assert guidance.complete and guidance.reached == [0, 1]
    np.testing.assert_allclose(reference[:3], [10.0, 10.0, 0.0])
    assert reference[5] == pytest.approx(np.pi / 2)
    np.testing.assert_array_equal(guidance.update(eta_at([30.0, 30.0, 5.0])), reference)


def test_several_waypoints_inside_the_sphere_are_passed_in_order():
    guidance = LosGuidance(PARAMS, [[1.0, 0.0, 0.0], [2.0, 0.0, 0.0], [50.0, 0.0, 0.0]])
    guidance.update(eta_at([0.0, 0.0, 0.0]))
    assert guidance.reached == [0, 1] and guidance.active == 2


def test_new_mission_starts_from_the_current_position():
    guidance = LosGuidance(PARAMS, [[10.0, 0.0, 0.0]])
    guidance.update(eta_at([0.0, 0.0, 0.0]))
    guidance.set_mission([[5.0, 5.0, 0.0]])
    guidance.update(eta_at([5.0, 0.0, 0.0]))
    start, end = guidance.active_leg()
    np.testing.assert_allclose(start, [5.0, 0.0, 0.0])
    np.testing.assert_allclose(end, [5.0, 5.0, 0.0])


# The current-aware laws (guidance.law: ilos, alos; module docstring of auv_guidance.core.los).
LAWS = {law: LosParameters(law=law, lookahead_horizontal=4.0, lookahead_vertical=2.0, kappa=1.5,
                           gamma_horizontal=0.2, gamma_vertical=0.3, max_estimate=np.radians(30.0),
                           sample_time=0.05) for law in ("ilos", "alos")}


def started(params, waypoints, start=(0.0, 0.0, 0.0)):
    """A guidance whose first leg starts at `start` (its first update)."""
    guidance = LosGuidance(params, waypoints)
    guidance.update(eta_at(start))
    return guidance


@pytest.mark.parametrize("law", LAWS)
def test_on_the_leg_with_no_state_the_current_aware_laws_give_the_paper_reference(law):
    """y_e = z_e = 0 and a zero state: the LOS point along the leg, as the paper's law puts it."""
    waypoint = [30.0, 40.0, 10.0]
    guidance, paper = started(LAWS[law], [waypoint]), started(PARAMS, [waypoint])
    on_leg = eta_at(np.array(waypoint) * 0.3)
    np.testing.assert_allclose(guidance.update(on_leg), paper.update(on_leg), atol=1e-12)
    assert guidance.state == pytest.approx((0.0, 0.0), abs=1e-15)


def test_one_sample_of_ilos_is_its_equations():
    """A north-going level leg (pi_h = pi_v = 0), the vehicle 2 m east (y_e = 2) and 1 m above it
    (z_e = -1, NED): chi_d = -atan((y_e + kappa y_int)/Delta_h), gamma_d = atan((z_e + kappa z_int)/Delta_v),
    the LOS point rho_c along them, the leg's orientation, the anti-windup Euler step."""
    p = LAWS["ilos"]
    guidance = started(p, [[100.0, 0.0, 0.0]])
    y_int, z_int = guidance.state = (0.3, -0.2)
    y_e, z_e, k, dh, dv, rho, ts = 2.0, -1.0, p.kappa, p.lookahead_horizontal, p.lookahead_vertical, 0.5, p.sample_time
    course, climb = -np.arctan((y_e + k * y_int) / dh), np.arctan((z_e + k * z_int) / dv)
    reference = guidance.update(eta_at([10.0, y_e, z_e]))
    np.testing.assert_allclose(reference, [10.0 + rho * np.cos(course), y_e + rho * np.sin(course),
                                           z_e - rho * np.tan(climb), 0.0, 0.0, 0.0], rtol=1e-14)
    assert reference[1] < y_e and reference[2] > z_e      # back towards the leg: west, and down
    np.testing.assert_allclose(guidance.state, [y_int + ts * dh * y_e / (dh ** 2 + (y_e + k * y_int) ** 2),
                                                z_int + ts * dv * z_e / (dv ** 2 + (z_e + k * z_int) ** 2)],
                               rtol=1e-14)


def test_one_sample_of_alos_is_its_equations():
    """The same geometry: chi_d = -beta_hat - atan(y_e/Delta_h), gamma_d = alpha_hat + atan(z_e/Delta_v),
    beta_hat' = gamma_h Delta_h y_e / sqrt(Delta_h^2 + y_e^2), and the vertical analogue."""
    p = LAWS["alos"]
    guidance = started(p, [[100.0, 0.0, 0.0]])
    beta, alpha = guidance.state = (0.1, -0.05)
    y_e, z_e, dh, dv, rho, ts = 2.0, -1.0, p.lookahead_horizontal, p.lookahead_vertical, 0.5, p.sample_time
    course, climb = -beta - np.arctan(y_e / dh), alpha + np.arctan(z_e / dv)
    reference = guidance.update(eta_at([10.0, y_e, z_e]))
    np.testing.assert_allclose(reference, [10.0 + rho * np.cos(course), y_e + rho * np.sin(course),
                                           z_e - rho * np.tan(climb), 0.0, 0.0, 0.0], rtol=1e-14)
    np.testing.assert_allclose(guidance.state, [beta + ts * p.gamma_horizontal * dh * y_e / np.hypot(dh, y_e),
                                                alpha + ts * p.gamma_vertical * dv * z_e / np.hypot(dv, z_e)],
                               rtol=1e-14)


def kinematic_flight(params, drift, steps=4000, speed=0.8):
    """A vehicle that moves at `speed` towards its LOS point and drifts with `drift` (NED, m/s),
    on a level leg due north: the kinematic model of Borhaug et al. (2008) with a current; the
    cross- and vertical-track errors of its last sample."""
    guidance = started(params, [[5000.0, 0.0, 0.0]])
    position = np.zeros(3)
    for _ in range(steps):
        towards = guidance.update(eta_at(position))[:3] - position
        position = position + params.sample_time * (speed * towards / np.linalg.norm(towards) + drift)
    return guidance, position[1], position[2]


@pytest.mark.parametrize("law", LAWS)
def test_in_a_constant_drift_the_errors_vanish_and_the_crab_angles_are_the_drift_triangle(law):
    """Equilibrium on the leg: speed * d(chi_d, gamma_d) + drift = (U_ground, 0, 0), so
    sin(alpha) = w_c / U and cos(alpha) sin(beta) = v_c / U, whichever law estimates them."""
    speed, v_c, w_c = 0.8, 0.2, 0.05
    p = LAWS[law]
    guidance, y_e, z_e = kinematic_flight(p, np.array([0.0, v_c, w_c]), speed=speed)
    assert abs(y_e) < 1e-6 and abs(z_e) < 1e-6
    alpha = np.arcsin(w_c / speed)
    beta = np.arcsin(v_c / (speed * np.cos(alpha)))
    if law == "ilos":
        estimates = (np.arctan(p.kappa * guidance.state[0] / p.lookahead_horizontal),
                     np.arctan(p.kappa * guidance.state[1] / p.lookahead_vertical))
    else:
        estimates = guidance.state
    np.testing.assert_allclose(estimates, [beta, alpha], atol=1e-6)


def test_in_a_constant_drift_the_papers_law_keeps_an_offset():
    """Steering at the waypoint, the drift pushes the vehicle off the line until it is close to it."""
    _, y_e, z_e = kinematic_flight(PARAMS, np.array([0.0, 0.2, 0.05]))
    assert y_e > 5.0 and z_e > 1.0


@pytest.mark.parametrize("law", LAWS)
def test_where_the_laws_cannot_follow_the_leg_the_papers_reference_is_flown_and_the_state_held(law):
    steep = [[10.0, 0.0, -30.0]]               # a climb of 72 deg, beyond max_pitch_reference (60 deg)
    guidance, paper = started(LAWS[law], steep), started(PARAMS, steep)
    guidance.state = (0.1, 0.2)
    np.testing.assert_array_equal(guidance.update(eta_at([1.0, 0.5, -2.0])), paper.update(eta_at([1.0, 0.5, -2.0])))
    assert guidance.state == (0.1, 0.2)
    # Past the waypoint along the leg, 4 m off it (outside rho_s): back to it, as the paper's law turns.
    guidance, paper = started(LAWS[law], [[20.0, 0.0, 0.0]]), started(PARAMS, [[20.0, 0.0, 0.0]])
    guidance.state = (0.1, 0.2)
    reference = guidance.update(eta_at([21.0, 4.0, 0.0]))
    np.testing.assert_array_equal(reference, paper.update(eta_at([21.0, 4.0, 0.0])))
    assert guidance.state == (0.1, 0.2) and reference[0] < 21.0


def test_alos_estimates_stay_within_their_projection_bound():
    p = LosParameters(law="alos", gamma_horizontal=10.0, gamma_vertical=10.0, max_estimate=np.radians(20.0))
    guidance = started(p, [[100.0, 0.0, 0.0]])
    for _ in range(50):
        guidance.update(eta_at([10.0, 30.0, -30.0]))
    assert guidance.state == (np.radians(20.0), -np.radians(20.0))


@pytest.mark.parametrize("law", LAWS)
def test_the_state_is_kept_across_a_waypoint_switch_and_a_new_mission_starts_it_at_zero(law):
    """The switching sample's reference is made with the state the last leg left, not with zero."""
    waypoints = [[10.0, 0.0, 0.0], [10.0, 20.0, 0.0]]
    guidance = started(LAWS[law], waypoints)
    guidance.update(eta_at([5.0, 1.0, 0.5]))
    before = guidance.state
    assert before != (0.0, 0.0)
    switch = eta_at([8.0, 1.0, 0.0])               # 2.2 m from the first waypoint
    kept, reset = LosGuidance(LAWS[law], waypoints), LosGuidance(LAWS[law], waypoints)
    kept.resume(eta_at([0.0, 0.0, 0.0]), 1, before)
    reset.resume(eta_at([0.0, 0.0, 0.0]), 1)
    reference = guidance.update(switch)
    assert guidance.reached == [0]
    np.testing.assert_array_equal(reference, kept.update(switch))
    assert not np.array_equal(reference, reset.update(switch))
    guidance.set_mission([[0.0, 50.0, 0.0]])
    assert guidance.state == (0.0, 0.0)


# The paper's law as it was at 9e1d9bf, on numpy scalars: the float version must give it bit for bit
# (zero signs included), so that no trajectory moved.
def numpy_los_point(rho_c, position, target):
    dx, dy, dz = target - position
    horizontal = np.hypot(dx, dy)
    if horizontal > 1e-9:
        bearing = np.arctan2(dy, dx)
        vertical = np.clip(rho_c * dz / horizontal, -abs(dz), abs(dz))
        return position[0] + rho_c * np.cos(bearing), position[1] + rho_c * np.sin(bearing), position[2] + vertical
    return target[0], target[1], position[2] + dz


any_coordinate = st.one_of(coordinate, st.sampled_from([0.0, -0.0, 1e-300, 2.0]))


@given(st.lists(any_coordinate, min_size=3, max_size=3), st.lists(any_coordinate, min_size=3, max_size=3),
       st.sampled_from([0.5, 0.0, 3.0]))
def test_los_point_and_the_switching_distance_are_numpys_bit_for_bit(position, target, rho_c):
    position, target = np.array(position), np.array(target)
    guidance = LosGuidance(LosParameters(circle_of_acceptance=rho_c), [target])
    assert np.array(guidance.los_point(position, target)).tobytes() == np.array(
        numpy_los_point(rho_c, position, target)).tobytes()
    assert los._distance(target, position) == np.linalg.norm(target - position)
