"""The minimax MPC's step on DAQP, against the paper's QP built naively: over the paper run's states, the
step's QP solutions and inputs are those of the same QP written out from eqs. (20), (24) and (26) with numpy
(J(eta) from frames.kinematics_matrix, G by its blocks, P and A dense) and handed to DAQP with the same calls,
bit for bit: the step's assembly (its buffers, runs of varying values, float wraps) keeps the arithmetic."""

import daqp
import numpy as np
import pytest

from auv_mpc.core.minimax import MinimaxMpc
from auv_msgs_py.core.frames import kinematics_matrix, wrap_angle
from auv_msgs_py.core.vehicle import Vehicle


class NaiveMinimaxQp:
    """The minimax QP of the paper's Sec. 3.2 in x = [U; t], every sample's data formed from scratch.

    min U'(I kron 2R)U/2 ... as 0.5 x'Px + f'x with P = blockdiag(I kron 2R, diag(2q)), f = [0; 2 q d_bar],
    rows [G -I; G I; I kron M/Ts] with -inf <= c + GU - t <= 0, 0 <= c + GU + t <= inf and the input box less chi.
    DAQP is set up once and updated each sample (A and the bounds, the active set kept), then solved; a solve
    that fails is done again from the empty active set, as the MPC does.
    """

    def __init__(self, vehicle, params):
        self.vehicle, self.params = vehicle, params
        n, nu_h = params.horizon, params.control_horizon
        self.n_u, self.n_t = 6 * nu_h, 6 * n
        hessian = np.zeros((self.n_u + self.n_t,) * 2)
        hessian[:self.n_u, :self.n_u] = np.kron(np.eye(nu_h), 2.0 * params.r)
        hessian[self.n_u:, self.n_u:] = np.diag(2.0 * np.tile(params.q, n))
        self.hessian = hessian
        self.linear = np.concatenate([np.zeros(self.n_u), 2.0 * np.tile(params.q * params.d_bar, n)])
        self.mass_over_ts = vehicle.mass / params.sample_time
        self.model = None

    def prediction(self, eta, nu, y_ref):
        """c and G of eq. (24): block (j, i) of G is (j - i) Ts J(eta), c_j = (eta - y_ref, its angles
        wrapped) + j Ts J nu."""
        params = self.params
        ts_j = params.sample_time * kinematics_matrix(eta)
        offset = np.asarray(eta) - np.asarray(y_ref)
        offset[3:] = wrap_angle(offset[3:])
        velocity = ts_j @ nu
        c = np.concatenate([offset + j * velocity for j in range(1, params.horizon + 1)])
        g = np.zeros((self.n_t, self.n_u))
        for j in range(1, params.horizon + 1):
            for i in range(min(j, params.control_horizon)):
                g[6 * (j - 1):6 * j, 6 * i:6 * (i + 1)] = (j - i) * ts_j
        return c, g

    def solve(self, eta, nu, y_ref):
        """(x, tau) of one sample."""
        params = self.params
        chi = self.vehicle.chi(eta, nu)
        c, g = self.prediction(eta, nu, y_ref)
        identity = np.eye(self.n_t)
        a = np.block([[g, -identity], [g, identity],
                      [np.kron(np.eye(params.control_horizon), self.mass_over_ts), np.zeros((self.n_u, self.n_t))]])
        inputs_lower = np.tile(-params.input_bound - chi, params.control_horizon)
        inputs_upper = np.tile(params.input_bound - chi, params.control_horizon)
        lower = np.concatenate([np.full(self.n_t, -np.inf), -c, inputs_lower])
        upper = np.concatenate([-c, np.full(self.n_t, np.inf), inputs_upper])
        if self.model is None:
            self.model = daqp.Model()
            assert self.model.setup(self.hessian, self.linear, a, upper, lower)[0] >= 0
            self.model.settings = {"primal_tol": params.daqp_primal_tolerance, "dual_tol": params.daqp_dual_tolerance}
        self.model.update(A=a, bupper=upper, blower=lower)
        x, _, exitflag, _ = self.model.solve()
        if exitflag <= 0 or not np.all(np.isfinite(x)):
            self.model.update(sense=np.zeros(lower.size, dtype=np.intc))
            x, _, exitflag, _ = self.model.solve()
        assert exitflag > 0
        tau = np.clip(self.mass_over_ts @ x[:6] + chi, -params.input_bound, params.input_bound)
        return x, tau


@pytest.fixture(scope="module")
def paper_run_on_daqp():
    from auv_sim.sil.scenario import load_scenario
    from auv_sim.sil.simulation import simulate
    scenario = load_scenario("paper", {"mpc": {"solver": "daqp"}})
    return scenario, simulate(scenario)


def test_the_step_on_daqp_is_the_naive_qp_bit_for_bit_over_the_paper_run(paper_run_on_daqp):
    scenario, log = paper_run_on_daqp
    vehicle = Vehicle(scenario.vehicle)
    mpc, naive = MinimaxMpc(vehicle, scenario.mpc), NaiveMinimaxQp(vehicle, scenario.mpc)
    solutions = []
    solve = mpc._backend.solve

    def keep_solution():
        solution = solve()
        solutions.append(solution.x.copy())
        return solution

    mpc._backend.solve = keep_solution
    states = list(zip(log.eta, log.nu, log.reference))[:-1]
    for eta, nu, y_ref in states:
        result = mpc.solve(eta, nu, y_ref)
        x, tau = naive.solve(np.asarray(eta), np.asarray(nu), y_ref)
        assert not result.fallback
        assert solutions[-1].tobytes() == x.tobytes()
        assert result.tau.tobytes() == tau.tobytes()
        assert result.dnu.tobytes() == x[:naive.n_u].reshape(-1, 6).tobytes()
    # and the run flown is the MPC's own: its first input, from the first state, is the logged one
    assert len(solutions) == len(states) > 1000
    assert np.asarray(log.tau)[0].tobytes() == MinimaxMpc(vehicle, scenario.mpc).solve(*states[0]).tau.tobytes()
