"""The minimax MPC: the QP is the worst case it claims to be, within the input bounds."""

import itertools
import signal
import threading
import time

import numpy as np
import pytest

from auv_mpc.core.minimax import MinimaxMpc, MpcParameters
from auv_msgs_py.core.params import ConfigError
from auv_msgs_py.core.vehicle import Vehicle

Q = np.array([5.0, 5.0, 5.0, 0.1, 0.1, 0.1])
BOUND = np.full(6, 2000.0)


def make_mpc(vehicle_params, horizon=10, control_horizon=2, d_bar=0.5, **extra):
    params = MpcParameters(sample_time=0.1, horizon=horizon, control_horizon=control_horizon,
                           q=extra.pop("q", Q), r=np.full(6, 18.0), d_bar=np.full(6, d_bar),
                           input_bound=extra.pop("input_bound", BOUND), eps_abs=extra.pop("eps_abs", 1e-8),
                           eps_rel=extra.pop("eps_rel", 1e-8), **extra)
    return MinimaxMpc(Vehicle(vehicle_params), params)


class BruteForceWorstCase:
    """max over every vertex of the disturbance box of sum q (e + D)^2 + U'RU.

    The vertices are enumerated once; sum q (e + D)^2 = q.e^2 + 2 (q D).e + q.D^2.
    """

    def __init__(self, mpc, c, g):
        params = mpc.params
        self.c, self.g, self.r = c, g, params.r
        self.q = np.tile(params.q, params.horizon)
        d_bar = np.tile(params.d_bar, params.horizon)
        vertices = np.array(list(itertools.product((-1.0, 1.0), repeat=c.size))) * d_bar
        self.linear = 2.0 * vertices * self.q
        self.constant = (vertices ** 2) @ self.q

    def __call__(self, u):
        e = self.c + self.g @ u
        blocks = u.reshape(-1, 6)
        worst = np.max(self.linear @ e + self.constant) + self.q @ e ** 2
        return float(worst + np.einsum("ij,jk,ik->", blocks, self.r, blocks))


def random_state(rng):
    eta = np.concatenate([rng.uniform(-3, 3, 3), rng.uniform(-0.3, 0.3, 2), rng.uniform(-np.pi, np.pi, 1)])
    nu = np.concatenate([rng.uniform(-0.5, 1.0, 1), rng.uniform(-0.2, 0.2, 5)])
    y_ref = eta + np.concatenate([rng.uniform(-1, 1, 3), [0.0], rng.uniform(-0.3, 0.3, 2)])
    y_ref[3] = 0.0
    return eta, nu, y_ref


def qp_plan(mpc, eta, nu, y_ref):
    result = mpc.solve(eta, nu, y_ref)
    assert not result.fallback, result.status
    return result, result.dnu.ravel()


@pytest.mark.parametrize("solver", ["osqp", "daqp"])
@pytest.mark.parametrize("horizon, control_horizon", [(2, 1), (3, 2)])
@pytest.mark.parametrize("seed", range(3))
def test_qp_is_the_minimax_over_the_disturbance_box(paper_scenario, horizon, control_horizon, seed, solver):
    rng = np.random.default_rng(seed)
    mpc = make_mpc(paper_scenario.vehicle, horizon, control_horizon, solver=solver)
    eta, nu, y_ref = random_state(rng)
    result, u_star = qp_plan(mpc, eta, nu, y_ref)
    worst_case = BruteForceWorstCase(mpc, *mpc.prediction(eta, nu, y_ref))
    worst_at_plan = worst_case(u_star)
    # The QP's objective is the worst case over the box at the QP's own plan ...
    assert result.worst_case_cost == pytest.approx(worst_at_plan, rel=1e-5)
    # ... and no other feasible plan has a lower worst case.
    mass_over_ts = mpc.vehicle.mass / 0.1
    chi = mpc.vehicle.chi(eta, nu)
    for _ in range(200):
        u = u_star + rng.normal(0.0, rng.choice([1e-3, 1e-2, 1e-1]), u_star.size)
        tau = (mass_over_ts @ u.reshape(-1, 6).T).T + chi
        if np.any(np.abs(tau) > BOUND):
            continue
        assert worst_case(u) >= worst_at_plan - 1e-6 * worst_at_plan


def test_nominal_mpc_is_the_unconstrained_least_squares(paper_scenario):
    # d_bar = 0 and inactive bounds: U* = -(G'QG + R)^-1 G'Qc.
    mpc = make_mpc(paper_scenario.vehicle, d_bar=0.0)
    eta, nu, y_ref = random_state(np.random.default_rng(11))
    _, u_star = qp_plan(mpc, eta, nu, y_ref)
    c, g = mpc.prediction(eta, nu, y_ref)
    q = np.diag(np.tile(Q, mpc.params.horizon))
    r = np.kron(np.eye(mpc.params.control_horizon), mpc.params.r)
    expected = -np.linalg.solve(g.T @ q @ g + r, g.T @ q @ c)
    np.testing.assert_allclose(u_star, expected, atol=1e-6)


def test_input_bounds_hold_for_a_far_reference(paper_scenario):
    mpc = make_mpc(paper_scenario.vehicle, input_bound=np.full(6, 300.0), eps_abs=1e-5, eps_rel=1e-5)
    eta = np.zeros(6)
    result = mpc.solve(eta, np.zeros(6), np.array([50.0, -40.0, 30.0, 0.0, 0.4, 2.0]))
    assert not result.fallback
    assert np.all(np.abs(result.tau) <= 300.0)
    assert np.max(np.abs(result.tau)) == pytest.approx(300.0, rel=1e-3)   # the bound is active
    chi = mpc.vehicle.chi(eta, np.zeros(6))
    planned = (mpc.vehicle.mass / 0.1 @ result.dnu.T).T + chi
    assert np.all(np.abs(planned) <= 300.0 * (1 + 1e-3))                   # over the whole Nu


def test_yaw_error_is_wrapped(paper_scenario):
    mpc = make_mpc(paper_scenario.vehicle)
    eta = np.array([0.0, 0.0, 0.0, 0.0, 0.0, np.radians(-179.0)])
    across = mpc.solve(eta, np.zeros(6), np.array([0, 0, 0, 0, 0, np.radians(179.0)]))
    short_way = mpc.solve(eta, np.zeros(6), np.array([0, 0, 0, 0, 0, np.radians(-181.0)]))
    np.testing.assert_allclose(across.tau, short_way.tau, atol=1e-6)
    assert across.dnu[0, 5] < 0.0        # turns 2 deg to port through 180, not 358 to starboard


def test_non_diagonal_q_is_refused_with_the_reason(paper_scenario):
    q = np.diag(Q)
    q[0, 1] = q[1, 0] = 0.5
    with pytest.raises(ConfigError, match="diagonal"):
        make_mpc(paper_scenario.vehicle, q=q)


def test_solver_failure_gives_a_bounded_fallback(paper_scenario):
    mpc = make_mpc(paper_scenario.vehicle, max_iter=1, eps_abs=1e-12, eps_rel=1e-12)
    eta, nu, y_ref = random_state(np.random.default_rng(5))
    result = mpc.solve(eta, nu, y_ref)
    assert result.fallback and "solver" in result.status
    assert np.all(np.abs(result.tau) <= BOUND)
    np.testing.assert_allclose(result.tau, np.clip(mpc.vehicle.chi(eta, nu), -BOUND, BOUND))
    nan_result = mpc.solve(eta * np.nan, nu, y_ref)
    assert nan_result.fallback and np.all(np.isfinite(nan_result.tau))


def test_repeated_solves_reuse_one_problem(paper_scenario):
    # Fixed sparsity: every state, including level attitudes where J has exact zeros,
    # updates the same problem and solves, from whatever plan it warm-starts.
    mpc = make_mpc(paper_scenario.vehicle, eps_abs=1e-4, eps_rel=1e-4)
    rng = np.random.default_rng(2)
    for _ in range(50):
        eta, nu, y_ref = random_state(rng)
        assert not mpc.solve(eta, nu, y_ref).fallback
    at_rest_on_the_reference = mpc.solve(np.zeros(6), np.zeros(6), np.zeros(6))
    assert not at_rest_on_the_reference.fallback
    np.testing.assert_allclose(at_rest_on_the_reference.dnu, 0.0, atol=1e-4)


def degenerate_states():
    """Samples where t = |e| = 0 makes both sides of |e| <= t active at the optimum."""
    on_the_reference = (np.zeros(6), np.zeros(6), np.zeros(6))
    yawed = np.array([3.0, -2.0, 5.0, 0.0, 0.0, 1.2])
    return [on_the_reference, (yawed, np.zeros(6), yawed.copy())]


def test_daqp_and_osqp_give_the_same_plan(paper_scenario):
    # OSQP at 1e-8 (with polish, exact where the polish succeeds), DAQP at 1e-9 feasibility:
    # the plans (velocity increments, m/s and rad/s, of order 1e-2) agree to 1e-6.
    tight = make_mpc(paper_scenario.vehicle, max_iter=10**6)
    exact = make_mpc(paper_scenario.vehicle, solver="daqp")
    rng = np.random.default_rng(21)
    states = [random_state(rng) for _ in range(30)] + degenerate_states()
    for eta, nu, y_ref in states:
        a, b = tight.solve(eta, nu, y_ref), exact.solve(eta, nu, y_ref)
        assert not (a.fallback or b.fallback), (a.status, b.status)
        np.testing.assert_allclose(b.dnu, a.dnu, atol=1e-6)
        assert b.worst_case_cost == pytest.approx(a.worst_case_cost, rel=1e-6, abs=1e-9)


@pytest.mark.parametrize("state", degenerate_states())
def test_on_the_reference_at_rest_the_plan_is_to_hold(paper_scenario, state):
    # c = 0: U = 0, t = 0 is optimal, with every pair -t <= e <= t active on both sides.
    for solver in ("osqp", "daqp"):
        result = make_mpc(paper_scenario.vehicle, solver=solver).solve(*state)
        assert not result.fallback
        np.testing.assert_allclose(result.dnu, 0.0, atol=1e-7)


def kkt_residuals(mpc, eta, nu, y_ref, x):
    """(primal violation, stationarity residual, wrong-signed multiplier) of x, from A and P alone.

    The active rows are those within 1e-8 of a bound; the multipliers solve
    A_act' lam = -(P x + q) in least squares, lam >= 0 on an upper bound, <= 0 on a lower one.
    """
    a_values, lower, upper = mpc.qp_data(eta, nu, y_ref, mpc.vehicle.chi(eta, nu))
    structure = mpc.structure
    a = np.zeros(structure.shape)
    a[structure.rows, structure.cols] = a_values
    ax = a @ x
    violation = max(np.max(lower - ax), np.max(ax - upper), 0.0)
    at_upper, at_lower = np.abs(ax - upper) <= 1e-8, np.abs(ax - lower) <= 1e-8
    active = at_upper | at_lower
    gradient = structure.p_matrix @ x + structure.linear
    lam, *_ = np.linalg.lstsq(a[active].T, -gradient, rcond=None)
    stationarity = np.max(np.abs(a[active].T @ lam + gradient))
    signs = np.where(at_upper[active], 1.0, -1.0)
    wrong_sign = max(np.max(-signs * lam, initial=0.0), 0.0)
    return violation, stationarity, wrong_sign


def test_daqp_solution_satisfies_the_kkt_conditions(paper_scenario):
    mpc = make_mpc(paper_scenario.vehicle, solver="daqp")
    rng = np.random.default_rng(4)
    for eta, nu, y_ref in [random_state(rng) for _ in range(20)] + degenerate_states():
        assert not mpc.solve(eta, nu, y_ref).fallback
        x = mpc._backend.solve().x          # the solution just found (a warm re-solve)
        violation, stationarity, wrong_sign = kkt_residuals(mpc, eta, nu, y_ref, x)
        # Primal tolerance 1e-9 (scaled rows up to M/Ts ~ 4e3: 1e-9 relative); gradient entries ~ 1e2.
        assert violation <= 1e-8
        assert stationarity <= 1e-8
        assert wrong_sign <= 1e-8


def test_daqp_is_warm_started_from_the_previous_active_set(paper_scenario):
    mpc = make_mpc(paper_scenario.vehicle, solver="daqp")
    eta, nu, y_ref = random_state(np.random.default_rng(8))
    cold = mpc.solve(eta, nu, y_ref)
    again = mpc.solve(eta, nu, y_ref)
    assert cold.iterations > 1 and again.iterations == 1
    np.testing.assert_allclose(again.dnu, cold.dnu, rtol=0.0, atol=1e-12)   # refactored: rounding only


@pytest.mark.parametrize("field, value, message", [
    ("solver", "qpoases", "mpc.solver: expected one of osqp, daqp, got 'qpoases'"),
    ("daqp_primal_tolerance", 0.0, "mpc.daqp.primal_tolerance"),
    ("daqp_dual_tolerance", float("nan"), "mpc.daqp.dual_tolerance"),
])
def test_bad_solver_settings_are_refused_naming_the_field(paper_scenario, field, value, message):
    with pytest.raises(ConfigError, match=message.replace(".", r"\.")):
        make_mpc(paper_scenario.vehicle, **{field: value})


def test_a_bound_of_another_shape_is_refused_naming_it(paper_scenario):
    base = make_mpc(paper_scenario.vehicle).params
    for name, parameter, value in (("d_bar", r"mpc\.d_bar", np.full(5, 0.5)),
                                   ("input_bound", "input_bound", np.ones((2, 6)))):
        with pytest.raises(ConfigError, match=rf"^{parameter}: expected one number or 6, got"):
            type(base)(**{**base.__dict__, name: value})
    assert np.array_equal(type(base)(**{**base.__dict__, "d_bar": 0.25}).d_bar, np.full(6, 0.25))


def test_solver_settings_are_read_from_the_section(paper_scenario):
    from auv_msgs_py.core.params import Section
    mpc_section = {"horizon": 10, "control_horizon": 2, "q": Q.tolist(), "r": [18.0] * 6, "d_bar": [0.5] * 6}
    params = MpcParameters.from_section(Section({**mpc_section, "solver": "daqp",
                                                 "daqp": {"primal_tolerance": 1e-8}}, "mpc"), 0.1, BOUND)
    assert (params.solver, params.daqp_primal_tolerance, params.daqp_dual_tolerance) == ("daqp", 1e-8, 1e-12)
    with pytest.raises(ConfigError, match=r"mpc\.solver: expected one of osqp, daqp, got 'DAQP'"):
        MpcParameters.from_section(Section({**mpc_section, "solver": "DAQP"}, "mpc"), 0.1, BOUND)
    with pytest.raises(ConfigError, match=r"mpc\.daqp: unknown parameter\(s\) primal_tol"):
        MpcParameters.from_section(Section({**mpc_section, "daqp": {"primal_tol": 1e-8}}, "mpc"), 0.1, BOUND)


@pytest.mark.parametrize("settings", [
    {"eps_abs": 1e-9, "eps_rel": 1e-9, "max_iter": 200_000},      # long solves: interrupted mid-iteration
    {"eps_abs": 5e-4, "eps_rel": 5e-4, "polishing": True},  # the presets': most land after OSQP's last check
], ids=["tight", "presets"])
def test_a_sigint_during_an_osqp_solve_reaches_the_process(paper_scenario, settings):
    """OSQP installs its own SIGINT handler while it solves and keeps the signal ("Solver
    interrupted"): unless the backend hands it back, a Ctrl-C that lands mid-solve never
    reaches the process's handler (a node's stop flag) and the step becomes a fallback.
    A thread sends SIGINT to the main thread every few ms while it solves, mostly mid-solve."""
    signals, spacing_s = 40, 0.004
    mpc = make_mpc(paper_scenario.vehicle, **settings)
    states = [random_state(np.random.default_rng(seed)) for seed in range(20)]
    received, fallbacks = [], []
    previous = signal.signal(signal.SIGINT, lambda signum, frame: received.append(signum))
    main, done = threading.get_ident(), threading.Event()

    def interrupt():
        # Each signal waits for the one before it to reach the handler (or 2 s): signals sent
        # while the main thread is in one long solve would otherwise merge into one.
        for sent in range(1, signals + 1):
            signal.pthread_kill(main, signal.SIGINT)
            deadline = time.monotonic() + 2.0
            while len(received) < sent and time.monotonic() < deadline:
                time.sleep(0.0005)
            time.sleep(spacing_s)
        done.set()

    sender = threading.Thread(target=interrupt)
    try:
        sender.start()
        for k in range(100_000):            # bounded; the sender is done after about signals * spacing_s
            if done.is_set():
                break
            result = mpc.solve(*states[k % len(states)])
            if result.fallback:
                fallbacks.append(result.status)
        sender.join(timeout=signals * 2.5)
        time.sleep(0.05)                    # the last signal's handler runs
    finally:
        signal.signal(signal.SIGINT, previous)
    assert len(received) == signals and not fallbacks, (len(received), fallbacks)
