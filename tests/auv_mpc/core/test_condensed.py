"""mpc.formulation: condensed (the minimax QP in U alone, condensed.py) against the epigraph QP on DAQP.

Both are exact on their active sets (DAQP to primal tolerance 1e-9 and dual 1e-12) and the problem is
strictly convex (R > 0), so they find the one optimum and differ by rounding alone: two factorisations of
different matrices (the epigraph's 72 x 72 problem, the condensed 12 x 12 Hessian R + G'QG), each
backward stable, so the plans agree to some 1e-12 of their scale. The tolerances below are 1e-9 [m/s,
rad/s] on the plans (three orders above what is seen, far below OSQP's 4e-3 from the exact plan), the
inputs' 1e-9 times M/Ts (up to some 3e3 kg/s here) [N, N m], and 1e-9 relative on eq. (26)'s worst case.
"""

from dataclasses import replace

import numpy as np
import pytest

from auv_mpc.core import condensed
from auv_mpc.core.minimax import MinimaxMpc, MpcParameters
from auv_msgs_py.core.params import ConfigError
from auv_msgs_py.core.vehicle import Vehicle

PLAN_TOLERANCE = 1e-9               # m/s, rad/s
WORST_CASE_RELATIVE_TOLERANCE = 1e-9


def run_on_daqp(preset, **mpc):
    from auv_sim.sil.scenario import load_scenario
    from auv_sim.sil.simulation import simulate
    scenario = load_scenario(preset, {"mpc": {"solver": "daqp", **mpc}})
    return scenario, simulate(scenario)


@pytest.fixture(scope="module")
def paper_run():
    return run_on_daqp("paper")


# The states at which an input bound binds, at least, in each case: the paper run's binds at its start alone
# (full ahead), a fifth of it on half the run, the BlueROV2's thrusters throughout.
BINDING = {"paper": 1, "paper, a fifth of its input bound": 100, "paper, d_bar = 0": 1,
           "paper, d_bar on the positions alone": 0, "bluerov2": 100}


@pytest.fixture(scope="module", params=list(BINDING))
def compared(request, paper_run):
    """Each state of a run on DAQP (the epigraph form), solved by both forms in turn: (MPC parameters,
    the epigraph's results, the condensed ones, flip rounds of each condensed solve, the states). The
    paper run's input bound binds at its start alone: its states are solved again with a fifth of it."""
    if request.param == "bluerov2":
        scenario, log = run_on_daqp("bluerov2")
    elif request.param == "paper, d_bar = 0":
        scenario, log = run_on_daqp("paper", d_bar=[0.0] * 6)
    elif request.param == "paper, d_bar on the positions alone":       # sign rows for x, y and z only
        scenario, log = run_on_daqp("paper", d_bar=[0.5] * 3 + [0.0] * 3)
    else:
        scenario, log = paper_run
    assert scenario.mpc.formulation == "epigraph"       # the preset's, as it ships
    params = scenario.mpc
    if request.param == "paper, a fifth of its input bound":
        params = replace(params, input_bound=params.input_bound / 5.0)
    vehicle = Vehicle(scenario.vehicle)
    epigraph = MinimaxMpc(vehicle, params)
    condensed_mpc = MinimaxMpc(vehicle, replace(params, formulation="condensed"))
    flips = []
    take_signs = condensed_mpc._condensed._take_signs

    def counted(signs):
        flips[-1] += 1
        take_signs(signs)

    condensed_mpc._condensed._take_signs = counted
    certify = condensed_mpc._condensed.solve
    uncertified = []            # samples the condensed QP left to the epigraph QP (None), which must be none

    def certified(*args):
        answer = certify(*args)
        if answer is None:
            uncertified.append(len(flips) - 1)
        return answer

    condensed_mpc._condensed.solve = certified
    states = list(zip(log.eta, log.nu, log.reference))[:-1]
    results = []
    for state in states:
        flips.append(0)
        results.append((epigraph.solve(*state), condensed_mpc.solve(*state)))
    assert not uncertified, uncertified      # else the comparisons below would compare the epigraph with itself
    flips[0] -= 1           # the first sample's signs, from its c, are no flip
    return (scenario, params, request.param), *zip(*results), np.array(flips), states


def test_the_condensed_plan_is_the_epigraph_qps_optimum_on_every_state(compared):
    (scenario, params, _), epigraph, condensed_results, flips, _ = compared
    mass_over_ts = np.max(np.abs(Vehicle(scenario.vehicle).mass)) / scenario.mpc.sample_time
    for index, (a, b) in enumerate(zip(epigraph, condensed_results)):
        assert not a.fallback and not b.fallback and b.status == "optimal", index
        np.testing.assert_allclose(b.dnu, a.dnu, rtol=0, atol=PLAN_TOLERANCE, err_msg=index)
        np.testing.assert_allclose(b.tau, a.tau, rtol=0, atol=PLAN_TOLERANCE * mass_over_ts, err_msg=index)
        assert b.worst_case_cost == pytest.approx(a.worst_case_cost, rel=WORST_CASE_RELATIVE_TOLERANCE), index
        if a.thrust is not None:
            np.testing.assert_allclose(b.thrust, a.thrust, rtol=0, atol=PLAN_TOLERANCE * mass_over_ts, err_msg=index)


def test_the_states_compared_include_sign_flips_and_binding_input_bounds(compared):
    (scenario, params, case), epigraph, _, flips, _ = compared
    if params.d_bar.any():
        assert np.count_nonzero(flips) > 10           # errors that crossed zero, or a kink's working set changed
        assert flips.max() <= condensed.FLIP_ROUNDS   # none left to the epigraph QP
    else:
        assert not flips.any()                        # no sign rows: one solve, the smooth QP
    if epigraph[0].thrust is None:
        at_bound = [np.any(np.isclose(np.abs(r.tau), params.input_bound)) for r in epigraph]
    else:
        thrusters = Vehicle(scenario.vehicle).params.actuators
        at_bound = [np.any(np.isclose(r.thrust, thrusters.forward_limits)
                           | np.isclose(r.thrust, thrusters.reverse_limits)) for r in epigraph]
    assert sum(at_bound) >= BINDING[case]


def test_a_sample_that_flips_cannot_certify_is_left_to_the_epigraph_qp(compared, monkeypatch):
    (scenario, params, _), epigraph, _, flips, states = compared
    if not flips.any():
        pytest.skip("no sign rows: nothing to flip")
    monkeypatch.setattr(condensed, "FLIP_ROUNDS", 0)
    mpc = MinimaxMpc(Vehicle(scenario.vehicle), replace(params, formulation="condensed"))
    index = int(np.flatnonzero(flips)[0])
    for state in states[:index]:
        mpc.solve(*state)
    left = mpc._condensed.solve
    answers = []
    mpc._condensed.solve = lambda *args: answers.append(left(*args)) or answers[-1]
    result = mpc.solve(*states[index])
    assert answers == [None]
    np.testing.assert_allclose(result.dnu, epigraph[index].dnu, rtol=0, atol=PLAN_TOLERANCE)


def test_a_whole_paper_run_with_the_condensed_qp_flies_the_epigraphs(paper_run):
    # Closed loop, the plans' rounding differences (some 1e-14) are fed back through the plant and the
    # waves for 1863 samples: the path stays within 1e-9 m and rad of the epigraph's (some 1e-13 seen),
    # the inputs within 1e-6 N and N m (some 1e-10).
    _, log = paper_run
    _, condensed_log = run_on_daqp("paper", formulation="condensed")
    assert condensed_log.complete and set(condensed_log.status) == {"optimal"}
    assert len(condensed_log.time) == len(log.time)
    np.testing.assert_allclose(np.array(condensed_log.eta), np.array(log.eta), rtol=0, atol=1e-9)
    np.testing.assert_allclose(np.array(condensed_log.tau), np.array(log.tau), rtol=0, atol=1e-6)


@pytest.mark.parametrize("stopped_at", [0, 100])     # before the first solve; mid-run, from a warm start
def test_with_a_thruster_stopped_the_condensed_plan_holds_it_at_zero_as_the_epigraph_does(stopped_at):
    # Its limits zero: a simple bound of the condensed QP with both sides equal. Thrusts in B's null space are
    # weighted lightly (rho, minimax.py), so the thrusts differ by more than the plans (some 5e-8 N seen).
    scenario, log = run_on_daqp("bluerov2")
    vehicle = Vehicle(scenario.vehicle)
    epigraph, condensed_mpc = (MinimaxMpc(vehicle, replace(scenario.mpc, formulation=formulation))
                               for formulation in ("epigraph", "condensed"))
    for index, state in enumerate(list(zip(log.eta, log.nu, log.reference))[:300]):
        if index == stopped_at:
            for mpc in (epigraph, condensed_mpc):
                mpc.stop_thrusters({2})
        a, b = epigraph.solve(*state), condensed_mpc.solve(*state)
        assert b.status == "optimal" and (index < stopped_at or abs(b.thrust[2]) <= 1e-9), index
        np.testing.assert_allclose(b.thrust, a.thrust, rtol=0, atol=1e-6, err_msg=index)
        np.testing.assert_allclose(b.dnu, a.dnu, rtol=0, atol=PLAN_TOLERANCE, err_msg=index)
        assert b.worst_case_cost == pytest.approx(a.worst_case_cost, rel=WORST_CASE_RELATIVE_TOLERANCE), index


class FailingSolves:
    """DAQP's model, whose first `failures` solves report its iteration limit (exit flag -4)."""

    def __init__(self, model, failures):
        self.model, self.failures = model, failures

    def update(self, **data):
        return self.model.update(**data)

    def solve(self):
        x, objective, exitflag, info = self.model.solve()
        if self.failures:
            self.failures -= 1
            return np.full_like(x, np.nan), objective, -4, info
        return x, objective, exitflag, info


@pytest.mark.parametrize("failures", [1, 2])
def test_a_failed_solve_is_retried_cold_then_left_to_the_epigraph_qp(paper_run, failures):
    scenario, log = paper_run
    vehicle = Vehicle(scenario.vehicle)
    epigraph = MinimaxMpc(vehicle, scenario.mpc)
    mpc = MinimaxMpc(vehicle, replace(scenario.mpc, formulation="condensed"))
    for state in list(zip(log.eta, log.nu, log.reference))[:50]:
        expected, result = epigraph.solve(*state), mpc.solve(*state)
    mpc._condensed._model = FailingSolves(mpc._condensed._model, failures)
    state = log.eta[50], log.nu[50], log.reference[50]
    expected, result = epigraph.solve(*state), mpc.solve(*state)
    # One failure: the cold retry's plan (restarted); two: the epigraph QP's (cold: it has not solved before).
    assert not result.fallback and result.status == "optimal" and result.restarted == (failures == 1)
    np.testing.assert_allclose(result.dnu, expected.dnu, rtol=0, atol=PLAN_TOLERANCE)
    assert result.worst_case_cost == pytest.approx(expected.worst_case_cost, rel=WORST_CASE_RELATIVE_TOLERANCE)


def test_non_finite_input_falls_back_as_the_epigraph_does(paper_run):
    scenario, log = paper_run
    mpc = MinimaxMpc(Vehicle(scenario.vehicle), replace(scenario.mpc, formulation="condensed"))
    eta, nu, y_ref = log.eta[5], log.nu[5], log.reference[5]
    result = mpc.solve(np.full(6, np.nan), nu, y_ref)
    expected = MinimaxMpc(Vehicle(scenario.vehicle), scenario.mpc).solve(np.full(6, np.nan), nu, y_ref)
    assert result.fallback and result.status == expected.status == "non-finite input"
    np.testing.assert_array_equal(result.tau, expected.tau)
    assert not mpc.solve(eta, nu, y_ref).fallback      # and the next sample is solved


def parameters(**changes):
    base = dict(sample_time=0.1, horizon=10, control_horizon=2, q=[5, 5, 5, 0.1, 0.1, 0.1], r=[18] * 6, d_bar=0.5,
                input_bound=2000.0, solver="daqp", formulation="condensed")
    return MpcParameters(**{**base, **changes})


def test_the_condensed_formulation_refuses_joint_min_and_osqp_naming_both_fields():
    with pytest.raises(ConfigError, match=r"^mpc\.formulation: condensed .*mpc\.disturbance: joint_min$"):
        parameters(disturbance="joint_min")
    with pytest.raises(ConfigError, match=r"^mpc\.formulation: condensed needs mpc\.solver: daqp.*mpc\.solver: osqp$"):
        parameters(solver="osqp")
    with pytest.raises(ConfigError, match=r"^mpc\.formulation: expected one of epigraph, condensed, got 'dense'$"):
        parameters(formulation="dense")
