"""The minimax QP of eq. (26) condensed to the inputs alone (`mpc.formulation: condensed`, DAQP only).

The epigraph form (minimax.py) solves for x = [U; t] with the rows -t <= c + G U <= t; every sample
J(eta_k) changes G, and with it DAQP's dense A of 12 N + 6 Nu rows, nearly as many of them active as
there are variables (each t_i = |e_i| holds one of its two rows). This form drops t.

Derivation. The cost of eq. (26) at its worst case (minimax.py) is, with e = c + G U,

    f(U) = U'RU + sum q_i (|e_i| + d_bar_i)^2
         = U'RU + e'Qe + 2 sum q_i d_bar_i |e_i| + sum q_i d_bar_i^2,

the epigraph's optimum with t_i = |e_i| (its cost increases in t_i >= 0 since q_i d_bar_i >= 0).
For a sign pattern s (s_i in {-1, +1}), on the cell s_i e_i >= 0 the term |e_i| is s_i e_i and f
is the quadratic

    f_s(U) = U'(R + G'QG)U + 2 (G'Q(c + d_bar s))'U + sum q_i (c_i^2 + 2 d_bar_i s_i c_i + d_bar_i^2),

so the cell's minimum is a QP in U alone: min f_s(U) s.t. s_i (c_i + G_i U) >= 0 and the input rows.
Its solution U_s solves the original problem iff 0 is in f's subdifferential there (with the input
rows' multipliers). The QP's KKT conditions, with the multiplier lambda_i >= 0 of a sign row active at
U_s (e_i = 0), put s_i (2 q_i d_bar_i - lambda_i) in the place of an element of 2 q_i d_bar_i [-1, 1],
the subdifferential of 2 q_i d_bar_i |e_i| at 0; so U_s is optimal if every such lambda_i lies within
[0, 4 q_i d_bar_i] (a sign row inactive has lambda_i = 0; e_i != 0 needs nothing). Otherwise the signs
of the rows whose lambda_i exceeds 4 q_i d_bar_i are flipped and the QP solved again, warm-started:
U_s lies in the new cell too, so f does not increase, and where the active rows are linearly
independent the multipliers are unique, U_s does not solve the new cell's QP (its multiplier there
would be 4 q_i d_bar_i - lambda_i < 0) and f strictly decreases: with finitely many cells this ends at
the optimum.

Rows whose q_i d_bar_i is 0 (the nominal MPC, d_bar = 0, has only those) are smooth in e_i and get no
sign row: the QP is then min U'(R + G'QG)U + 2 (G'Qc)'U within the input rows, the original problem
itself, exact in one solve.

Where active rows are dependent (e_i = 0 along a whole axis of the horizon: with Nu = 2 each axis's
e_j is affine in the step j, so only two of its N rows are independent) the multipliers are not
unique, and DAQP's, those of its linearly independent working set, may lie outside their intervals
at the optimum itself: a flip then keeps the plan and changes the working set, until one certifies
it. The certificate is sufficient whatever the working set, so a plan returned is the optimum; a
sample that FLIP_ROUNDS flips leave uncertified is left to the epigraph QP (`solve` returns None),
so that the plan is the exact optimum either way.

Warm start: each sample starts from the previous sample's signs and DAQP's working set. That cell can be
empty within the sample's input bounds (an error that must cross zero where the bounds bind): DAQP then
finds it infeasible, and the sample is solved again cold from the signs of the errors at v0, the plan
within the sample's bounds nearest to v = 0 (v0 = 0, the signs of c, wherever |chi| is within the bound),
whose cell holds v0 and so is never empty; it is left to the epigraph QP if DAQP fails there too. The
first sample (or one after a reset) starts from that cell.

Variables. The input rows are made DAQP's simple bounds by planning in input increments v_i,
dnu_i = W v_i: in the box form v_i = (M/Ts) dnu_i = tau_i - chi (W = Ts M^-1, eq. (27)), bounded
by -input_bound - chi <= v_i <= input_bound - chi; with thrusters v_i = du_i (W = Ts M^-1 B,
minimax.py), bounded by the thrusters' limits less u_hold. Then G's block (j, i) is
(j - i)_+ Ts J_k W, R's block W'RW (thrusters: W'RW + rho N N'), and with gains g_ji = (j - i)_+,
j = 1..N, i < Nu, the Hessian is 2 (I kron W'RW + (g'g) kron ((Ts J_k W)'Q (Ts J_k W))): a
(width x width) product and two Kronecker products each sample, and DAQP's dense A is G's 6 N rows (of
those with q_i d_bar_i > 0) in width Nu columns, their bounds -c_i on the side s_i says.
"""

import math
from dataclasses import dataclass

import daqp
import numpy as np

from auv_mpc.core.qp_backends import DAQP_STATUS

# Sign flips within one sample before it is left to the epigraph QP (module docstring).
FLIP_ROUNDS = 16
# A multiplier within this relative slack of 4 q_i d_bar_i, or below it, is on the interval's edge
# to DAQP's dual tolerance, not beyond it.
_MULTIPLIER_SLACK = 1e-9
# DAQP's working-set flags (its sense array): the row is active, at its lower bound.
_DAQP_ACTIVE, _DAQP_LOWER = 1, 2


@dataclass
class CondensedSolution:
    """One sample's solution of the condensed QP, certified optimal for eq. (26).

    Attributes
    ----------
    increments : ndarray, shape (Nu, width)
        The input increments v_i (box: tau_i - chi [N, N m]; thrusters: du_i [N]).
    cost : float
        f at the plan: eq. (26)'s worst case, with the thruster space's null-space term
        (dimensionless).
    status : str
        DAQP's status of the last solve.
    iterations : int
        DAQP's iterations over every solve of the sample.
    restarted : bool
        True when a warm-started solve failed and a cold one was used.
    """

    increments: np.ndarray
    cost: float
    status: str
    iterations: int
    restarted: bool


class CondensedQp:
    """The condensed minimax QP on DAQP (module docstring), set up once, solved once per sample.

    Parameters
    ----------
    horizon, control_horizon : int
        N and Nu [samples].
    q, d_bar : ndarray, shape (6,)
        Q's diagonal and the disturbance bound [m, rad].
    step_weight : ndarray, shape (width, width)
        The weight of each v_i: W'RW (thrusters: W'RW + rho N N'), symmetric positive definite.
    increment_velocity : ndarray, shape (6, width)
        W, dnu_i = W v_i [m/s per N, ...].
    primal_tolerance, dual_tolerance : float
        DAQP's feasibility tolerances.

    Attributes
    ----------
    input_bounds : ndarray, shape (2, Nu, width)
        The bounds on each v_i, lower then upper [N, N m] (a view of DAQP's simple bounds): the caller
        writes them before each `solve`.

    Raises
    ------
    ValueError
        When DAQP's setup fails (a negative exit flag).

    Examples
    --------
    One step, one input, the error e_j = 1 + j u over N = 3 steps (v = u, W = I, Ts J = I): the minimum
    of 180 u^2 + sum_j 5 (|1 + j u| + 0.5)^2 keeps every e_j positive, so it is the stationary point of
    180 u^2 + sum_j 5 (1.5 + j u)^2, u = -5 * 1.5 * (1 + 2 + 3) / (180 + 5 * (1 + 4 + 9)).

    >>> condensed = CondensedQp(horizon=3, control_horizon=1, q=np.array([5.0, 0, 0, 0, 0, 0]),
    ...                         d_bar=np.full(6, 0.5), step_weight=np.eye(6) * 180.0, increment_velocity=np.eye(6),
    ...                         primal_tolerance=1e-9, dual_tolerance=1e-12)
    >>> c = np.zeros((3, 6)); c[:, 0] = 1.0
    >>> condensed.input_bounds[0], condensed.input_bounds[1] = -10.0, 10.0       # |v| <= 10
    >>> solution = condensed.solve(np.eye(6), c)
    >>> u = solution.increments[0, 0]
    >>> bool(np.isclose(u, -5 * 1.5 * 6 / (180 + 5 * 14))), solution.status
    (True, 'optimal')
    """

    def __init__(self, *, horizon, control_horizon, q, d_bar, step_weight, increment_velocity,
                 primal_tolerance, dual_tolerance):
        n, nu_h = horizon, control_horizon
        width = increment_velocity.shape[1]
        self._width, self._n_v, self._shape = width, width * nu_h, (n, 6)
        self._w = increment_velocity
        self._q_column = q[:, None]
        self._q_stacked, q_d_bar = np.tile(q, n), np.tile(q * d_bar, n)
        self._d_bar_squared_cost = n * float(q @ d_bar ** 2)
        gains = np.maximum(np.arange(1, n + 1)[:, None] - np.arange(nu_h)[None, :], 0).astype(float)   # (N, Nu)
        self._gains = gains[:, None, :, None]
        self._twice_gains_transposed = 2.0 * gains.T
        self._twice_gram = (2.0 * gains.T @ gains)[:, None, :, None]        # 2 g'g (Nu, Nu)
        self._twice_step_weight = np.kron(np.eye(nu_h), 2.0 * step_weight)
        # The sign rows: the errors (stacked by step, x y z phi theta psi each) with a kink, q_i d_bar_i > 0
        # (a slice where all of them have one: its rows are read as views).
        kinked = np.flatnonzero(q_d_bar > 0.0)
        self._has_sign_rows = kinked.size > 0
        self._kinked_index = kinked
        self._kinked = slice(None) if kinked.size == 6 * n else kinked
        self._q_d_bar = q_d_bar
        self._neg_multiplier_limit = -4.0 * q_d_bar[self._kinked] * (1.0 + _MULTIPLIER_SLACK)
        self._signs = np.ones(6 * n)            # s over the 6 N errors, from the previous sample
        self._fresh = True                      # the first sample (or after a reset): s from its c
        self._q_d_bar_signs = np.zeros(6 * n)   # q_i d_bar_i s_i
        self._open_sides = np.zeros(kinked.size)    # +inf where s_i = +1 (the upper side open), -inf where -1
        self._jw = None                         # the sample's Ts J_k W
        self._hessian = np.zeros((self._n_v, self._n_v))
        self._hessian_blocks = self._hessian.reshape(nu_h, width, nu_h, width)
        self._g = np.zeros((n, 6, nu_h, width))          # G in v: block (j, i) = g_ji Ts J_k W
        g_rows = self._g.reshape(6 * n, self._n_v)
        self._a = g_rows if isinstance(self._kinked, slice) else np.zeros((kinked.size, self._n_v))
        self._g_rows = g_rows
        self._linear = np.zeros(self._n_v)
        self._linear_blocks = self._linear.reshape(nu_h, width)
        m = self._n_v + kinked.size
        self._bounds = np.zeros((2, m))         # [l; u]: the simple bounds on v, then the sign rows
        self._lower, self._upper = self._bounds
        self.input_bounds = self._bounds[:, :self._n_v].reshape(2, nu_h, width)
        self._sign_lower, self._sign_upper = self._bounds[:, self._n_v:]
        self._cold = np.zeros(m, dtype=np.intc)
        # DAQP is handed these same arrays every time (it keeps them, with no copy): set up on R's blocks alone.
        self._hessian[:] = self._twice_step_weight
        self._lower[:], self._upper[:] = -np.inf, np.inf
        self._model = daqp.Model()
        exitflag, _ = self._model.setup(self._hessian, self._linear, self._a, self._upper, self._lower)
        if exitflag < 0:
            raise ValueError(f"DAQP setup failed (exit flag {exitflag})")
        self._model.settings = {"primal_tol": primal_tolerance, "dual_tol": dual_tolerance}

    def reset(self):
        """Forget the warm start: the next sample starts from the cell of v0 (module docstring) and no active row."""
        self._fresh = True
        self._model.update(sense=self._cold)

    def solve(self, jt, c):
        """The sample's plan: the cell QP from the previous sample's signs, flipped until certified.

        Parameters
        ----------
        jt : ndarray, shape (6, 6)
            Ts J(eta_k) [s].
        c : ndarray, shape (N, 6)
            The free response's error by step [m, rad].

        Returns
        -------
        CondensedSolution or None
            None when no solve is certified optimal (the caller solves the epigraph QP) or DAQP fails
            warm and cold. The bounds on v are `input_bounds`, written by the caller.
        """
        jw = self._jw = jt.dot(self._w)
        core = jw.T.dot(self._q_column * jw)                  # (Ts J W)'Q(Ts J W)
        np.multiply(self._twice_gram, core[None, :, None, :], out=self._hessian_blocks)
        np.add(self._hessian, self._twice_step_weight, out=self._hessian)
        np.multiply(self._gains, jw[None, :, None, :], out=self._g)
        if not isinstance(self._kinked, slice):
            np.take(self._g_rows, self._kinked, axis=0, out=self._a)
        errors = c.reshape(-1)
        if self._fresh:
            self._fresh = False
            self._take_signs(self._feasible_signs(errors))
        self._write_sign_data(errors)
        if self._has_sign_rows:
            self._model.update(H=self._hessian, f=self._linear, A=self._a, bupper=self._upper, blower=self._lower)
        else:                   # no sign rows (d_bar = 0): DAQP has simple bounds alone, and no A to update
            self._model.update(H=self._hessian, f=self._linear, bupper=self._upper, blower=self._lower)
        iterations, restarted = 0, False
        for _ in range(FLIP_ROUNDS + 1):
            x, objective, exitflag, info = self._model.solve()
            iterations += info["iterations"]
            if exitflag <= 0 or not (math.isfinite(x @ x) or bool(np.isfinite(x).all())):
                if restarted:
                    return None
                restarted = True
                self._model.update(sense=self._cold)      # no active row; a cell that holds a plan, below
                self._take_signs(self._feasible_signs(errors))
                self._write_sign_data(errors)
                self._model.update(f=self._linear, bupper=self._upper, blower=self._lower)
                continue
            multipliers = info["lam"]
            # lambda_i = -s_i lam_i (DAQP's lam_i < 0 at a lower bound, the side of s_i = +1) beyond 4 q_i d_bar_i
            flipped = self._signs[self._kinked] * multipliers[self._n_v:] < self._neg_multiplier_limit
            if not np.count_nonzero(flipped):
                # f = f_s's QP optimum + f_s(0): sum q_i c_i (c_i + 2 d_bar_i s_i) + sum q_i d_bar_i^2
                cost = (objective + float(errors.dot(self._q_stacked * errors + 2.0 * self._q_d_bar_signs))
                        + self._d_bar_squared_cost)
                return CondensedSolution(increments=x.reshape(-1, self._width), cost=cost,
                                         status=DAQP_STATUS.get(exitflag, f"exit flag {exitflag}"),
                                         iterations=int(iterations), restarted=restarted)
            signs = self._signs.copy()
            signs[self._kinked_index[flipped]] *= -1.0
            self._take_signs(signs)
            self._write_sign_data(errors)
            # The working set as DAQP left it (its active rows have nonzero multipliers, < 0 at a lower
            # bound), less the flipped rows, whose bound moves to the other side.
            sense = np.where(multipliers != 0.0, _DAQP_ACTIVE, 0) + np.where(multipliers < 0.0, _DAQP_LOWER, 0)
            sense[self._n_v:][flipped] = 0
            self._model.update(f=self._linear, bupper=self._upper, blower=self._lower, sense=sense.astype(np.intc))
        return None

    def _feasible_signs(self, errors):
        """The signs of the errors at v0, the plan within the sample's bounds nearest to v = 0: their cell
        holds v0, so it is not empty (v0 = 0, the signs of c, wherever |chi| is within the bound)."""
        nearest = np.clip(0.0, self._lower[:self._n_v], self._upper[:self._n_v])
        return np.where(errors + self._g_rows.dot(nearest) >= 0.0, 1.0, -1.0)

    def _take_signs(self, signs):
        """s, and what is made of it: q d_bar s, and each sign row's open side."""
        self._signs = signs
        np.multiply(self._q_d_bar, signs, out=self._q_d_bar_signs)
        np.multiply(signs[self._kinked], np.inf, out=self._open_sides)

    def _write_sign_data(self, errors):
        """The linear term 2 G'Q(c + d_bar s) (G in v, `_jw` the sample's Ts J_k W) and the sign rows'
        bounds, -c_i on the side s_i says: u_i = max(-c_i, open_i), l_i = min(-c_i, open_i)."""
        weighted = (self._q_stacked * errors + self._q_d_bar_signs).reshape(self._shape)   # Q(c + d_bar s) by step
        np.dot(self._twice_gains_transposed.dot(weighted), self._jw, out=self._linear_blocks)
        neg_errors = -errors[self._kinked]
        np.maximum(neg_errors, self._open_sides, out=self._sign_upper)
        np.minimum(neg_errors, self._open_sides, out=self._sign_lower)
