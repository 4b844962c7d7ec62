"""Velocity-form LPV minimax MPC (paper Sec. 3.2) as one QP, set up once, on OSQP or DAQP.

Prediction, with J_k = J(eta(k)) frozen over the horizon and dnu_i = 0 for i >= Nu::

    eta(k+j) = eta(k) + j Ts J_k nu(k) + Ts J_k sum_{i < min(j, Nu)} (j - i) dnu_i,

so the stacked output error is affine in U = [dnu_0 .. dnu_{Nu-1}]: e(U) = c + G U.
The disturbance is a lumped additive term on the outputs, ``|D| <= d_bar`` elementwise.
With Q diagonal the inner maximum is closed-form::

    max_{|D| <= d_bar} sum q_i (e_i + D_i)^2 = sum q_i (|e_i| + d_bar_i)^2,

and the minimax problem is the convex QP in x = [U; t]::

    min  U'RU + sum q_i (t_i^2 + 2 d_bar_i t_i)      (+ the constant sum q_i d_bar_i^2)
    s.t. -t <= c + G U <= t,
         tau_min - chi <= (M/Ts) dnu_i <= tau_max - chi,    i = 0 .. Nu-1,

with chi = C(nu) nu + D(nu) nu + g(eta), and applied input tau = (M/Ts) dnu_0 + chi.
P is constant and the sparsity of A is fixed: the QP's data are assembled here once per
sample (A's values through J_k, the bounds through c and chi) and handed to the backend
(`mpc.solver`, see qp_backends), set up once and warm-started from the previous sample:
OSQP (ADMM, to its tolerance; the default) or DAQP (dual active set, exact).
d_bar = 0 is the nominal MPC. `mpc.formulation: condensed` solves the same problem on DAQP in U alone,
on the cells of the errors' signs (condensed.py), and this QP only where that certifies no plan.

`mpc.disturbance: joint_min` reproduces the authors' simulation, not the paper's minimax:
their `MM_MPC_Conf.m` hands the single objective over z = [U; D] to `fminimax` with
``|D| <= d_bar`` among the linear constraints, i.e. it minimises over the disturbance too.
With Q diagonal that inner minimum is closed-form as well::

    min_{|D| <= d_bar} sum q_i (e_i + D_i)^2 = sum q_i max(|e_i| - d_bar_i, 0)^2,

so the same structure gives it, with ``t_i = max(|e_i| - d_bar_i, 0)``::

    min  U'RU + sum q_i t_i^2      s.t. -t - d_bar <= c + G U <= t + d_bar,  the input rows

(a dead zone of half-width d_bar on every predicted error, where the minimax adds d_bar).

A vehicle with thrusters (`vehicle.actuators.kind: thrusters`, tau = B u for the n thrusts u;
auv_msgs_py.core.actuators) is controlled in thruster space. Its decision variables are thrust
increments du_i (n each), the thrusts beyond those that hold the measured velocity, u_hold = B^+ chi
(B B^+ = I for a B of rank 6, which this form needs): the step's thrust is u_i = u_hold + du_i and
its force B u_i = chi + B du_i, so eq. (27)'s (M/Ts) dnu_i = tau_i - chi gives the velocity
increment dnu_i = W du_i with W = Ts M^-1 B. The prediction, and with it the worst case, keep their
form with G W in place of G::

    min  dU'(I kron W'RW)dU + rho |N' dU|^2 + sum q_i (t_i^2 + 2 d_bar_i t_i)
    s.t. -t <= c + G (I kron W) dU <= t,
         reverse - u_hold <= du_i <= forward - u_hold,    i = 0 .. Nu-1,

so that each thruster's own limits are the input rows' bounds exactly, u_i within [reverse,
forward], in place of a 6-D box on tau. The columns of N span B's null space: thrusts that make no
force cost nothing in V, so rho = NULL_SPACE_WEIGHT times the smallest positive eigenvalue of W'RW
makes P definite and picks, where no limit binds, the least-squares allocation u = B^+ tau (Fossen
2021, Sec. 11.2), while leaving the null space nearly free for meeting the limits where one does.
The worst case reported is eq. (26)'s, without that term.
"""

import math
import time
from dataclasses import dataclass

import numpy as np
from scipy import linalg, sparse

from auv_mpc.core.condensed import CondensedQp
from auv_mpc.core.qp_backends import SOLVERS, DaqpBackend, OsqpBackend, QpStructure
from auv_mpc.core.thruster_faults import stopped_thrusters
from auv_msgs_py.core.frames import float_list, kinematics_matrix, wrap_float
from auv_msgs_py.core.params import ConfigError, Section
from auv_msgs_py.core.vehicle import Vehicle

# mpc.disturbance: the paper's minimax (eq. (26)), or the authors' code's joint minimisation
DISTURBANCES = ("worst_case", "joint_min")
# mpc.formulation: the QP in x = [U; t] above, or condensed to U alone (condensed.py; DAQP only)
FORMULATIONS = ("epigraph", "condensed")
# Thruster space: the weight of thrusts in B's null space, relative to the least weight W'RW puts on a
# thrust that makes a force (module docstring): small, so that it never trades tracking for it.
NULL_SPACE_WEIGHT = 1e-3


@dataclass(frozen=True)
class MpcParameters:
    """`mpc.*`: horizons, weights, the disturbance bound and the QP backend's settings.

    Q, R, d_bar and the input bound are normalised and checked on construction.

    Attributes
    ----------
    sample_time : float
        Ts [s].
    horizon : int
        N, the prediction horizon [samples].
    control_horizon : int
        Nu, 1 <= Nu <= N [samples]: dnu_i = 0 for i >= Nu.
    q : ndarray, shape (6,)
        The diagonal of Q, weights >= 0 on the output errors of x y z phi theta psi (errors in m and
        rad); a diagonal (6, 6) matrix is accepted and stored as its diagonal.
    r : ndarray, shape (6, 6)
        R, symmetric positive definite, the weight of each dnu_i (in m/s and rad/s); 6 weights are
        accepted and stored as diag(r).
    d_bar : ndarray, shape (6,)
        The disturbance bound, ``|D_i| <= d_bar_i``, on the outputs [m, rad]; a scalar is broadcast.
    input_bound : ndarray, shape (6,)
        ``|tau_i| <= input_bound_i``, FRD [N, N m] (the paper's eq. (3)); a scalar is broadcast. A
        vehicle with thrusters is bounded by their own limits instead (module docstring).
    solver : str
        The QP backend, "osqp" (ADMM; the default) or "daqp" (dual active set, exact).
    eps_abs, eps_rel : float
        OSQP's absolute and relative tolerances.
    max_iter : int
        OSQP's iteration limit.
    polishing : bool
        OSQP's polish step.
    daqp_primal_tolerance, daqp_dual_tolerance : float
        DAQP's feasibility tolerances, in (0, 1].
    disturbance : str
        "worst_case" (the paper's minimax, the default) or "joint_min" (the authors' code, a
        minimum over D; module docstring).
    formulation : str
        "epigraph" (the QP in [U; t] of the module docstring, the default) or "condensed" (the same
        problem in U alone, the signs of the errors iterated; condensed.py): DAQP and worst_case only.

    Raises
    ------
    ConfigError
        For an unknown solver, disturbance or formulation, the condensed formulation with OSQP or
        joint_min, a DAQP tolerance outside (0, 1], Nu outside 1..N, a Q
        that is not diagonal, not 6 weights, or has a weight < 0 or not finite, an R that is not
        symmetric positive definite, or a d_bar or input bound that is not one number or 6, or has
        one < 0 or not finite.

    Examples
    --------
    >>> params = MpcParameters(sample_time=0.1, horizon=10, control_horizon=2, q=[5, 5, 5, 1, 1, 1], r=[12] * 6,
    ...                        d_bar=0.5, input_bound=2000.0)
    >>> params.r.shape, params.d_bar.tolist()                  # R = diag(r); d_bar broadcast to the 6 outputs
    ((6, 6), [0.5, 0.5, 0.5, 0.5, 0.5, 0.5])
    >>> MpcParameters(0.1, 10, 2, q=np.ones((6, 6)), r=[12] * 6, d_bar=0.5, input_bound=2000.0)
    Traceback (most recent call last):
    ...
    auv_msgs_py.core.params.ConfigError: mpc.q: Q must be diagonal: the closed-form worst case ...
    """

    sample_time: float
    horizon: int
    control_horizon: int
    q: np.ndarray           # diagonal of Q (6,)
    r: np.ndarray           # R (6, 6), symmetric positive definite
    d_bar: np.ndarray       # disturbance bound (6,)
    input_bound: np.ndarray # |tau_i| <= input_bound_i (6,)
    solver: str = "osqp"    # the QP backend: "osqp" (ADMM) or "daqp" (dual active set, exact)
    eps_abs: float = 5e-4   # OSQP: closed loop within 1 % of a 1e-7 solve on every metric (docs/benchmarks.md)
    eps_rel: float = 5e-4
    max_iter: int = 4000
    polishing: bool = True  # OSQP: an exact active-set solution where its polish succeeds
    daqp_primal_tolerance: float = 1e-9   # DAQP's own default 1e-6 leaves 5e-6 in U
    daqp_dual_tolerance: float = 1e-12
    disturbance: str = "worst_case"     # or "joint_min": the authors' code, min over D (module docstring)
    formulation: str = "epigraph"       # or "condensed": the QP in U alone (condensed.py)

    def __post_init__(self):
        if self.solver not in SOLVERS:
            raise ConfigError(f"mpc.solver: expected one of {', '.join(SOLVERS)}, got {self.solver!r}")
        if self.disturbance not in DISTURBANCES:
            raise ConfigError(f"mpc.disturbance: expected one of {', '.join(DISTURBANCES)}, got {self.disturbance!r}")
        if self.formulation not in FORMULATIONS:
            raise ConfigError(f"mpc.formulation: expected one of {', '.join(FORMULATIONS)}, got {self.formulation!r}")
        if self.formulation == "condensed" and self.solver != "daqp":
            raise ConfigError(f"mpc.formulation: condensed needs mpc.solver: daqp (its sign rows' multipliers are "
                              f"DAQP's), got mpc.solver: {self.solver}")
        if self.formulation == "condensed" and self.disturbance != "worst_case":
            raise ConfigError(f"mpc.formulation: condensed solves the paper's minimax only (mpc.disturbance: "
                              f"worst_case), got mpc.disturbance: {self.disturbance}")
        for name in ("daqp_primal_tolerance", "daqp_dual_tolerance"):
            value = getattr(self, name)
            if not (np.isfinite(value) and 0.0 < value <= 1.0):     # the schema's range, [1e-15, 1], and below it
                raise ConfigError(f"mpc.daqp.{name[5:]}: expected a number in (0, 1], got {value!r}")
        if not 1 <= self.control_horizon <= self.horizon:
            raise ConfigError(f"mpc.control_horizon: expected 1 <= Nu <= N = {self.horizon}, "
                              f"got {self.control_horizon}")
        q = np.asarray(self.q, dtype=float)
        if q.shape == (6, 6):
            if np.any(q != np.diag(np.diag(q))):
                raise ConfigError(
                    "mpc.q: Q must be diagonal: the closed-form worst case "
                    "max |D|<=d_bar of ||e + D||_Q^2 = sum q_i (|e_i| + d_bar_i)^2 that makes "
                    "minimax a QP holds only for diagonal Q")
            q = np.diag(q)
        if q.shape != (6,) or np.any(q < 0.0) or not np.all(np.isfinite(q)):
            raise ConfigError(f"mpc.q: expected 6 finite weights >= 0, got {np.asarray(self.q).tolist()}")
        r = np.asarray(self.r, dtype=float)
        r = np.diag(r) if r.shape == (6,) else r
        if r.shape != (6, 6) or not np.allclose(r, r.T) or np.min(np.linalg.eigvalsh(r)) <= 0.0:
            raise ConfigError("mpc.r: R must be symmetric positive definite (6 weights or a 6x6 matrix)")
        for name, parameter in (("d_bar", "mpc.d_bar"), ("input_bound", "input_bound")):
            given = np.asarray(getattr(self, name), dtype=float)
            if given.shape not in ((), (1,), (6,)):
                raise ConfigError(f"{parameter}: expected one number or 6, got {given.tolist()}")
            value = np.broadcast_to(given, (6,)).copy()
            if np.any(value < 0.0) or not np.all(np.isfinite(value)):
                raise ConfigError(f"{parameter}: expected 6 finite numbers >= 0, got {value.tolist()}")
            object.__setattr__(self, name, value)
        object.__setattr__(self, "q", q)
        object.__setattr__(self, "r", r)

    @classmethod
    def from_section(cls, section: Section, sample_time, input_bound):
        """Read `mpc.*`; Q as 6 weights (its diagonal) or 36 numbers (row-major 6x6).

        `mpc.solver` names the QP backend; `mpc.daqp.*` holds DAQP's tolerances.

        Parameters
        ----------
        section : Section
            The `mpc` section of a parameter file.
        sample_time : float
            Ts of the control loop [s].
        input_bound : array_like, shape (6,)
            The vehicle's input bound, FRD [N, N m].

        Returns
        -------
        MpcParameters

        Raises
        ------
        ConfigError
            For a value MpcParameters refuses, or a missing or unknown key.
        """
        q = np.array(section.vector("q"))
        daqp = section.section("daqp", default={})
        params = cls(
            sample_time=sample_time,
            horizon=section.integer("horizon"),
            control_horizon=section.integer("control_horizon"),
            q=q.reshape(6, 6) if q.size == 36 else q,
            r=np.array(section.vector("r")),
            d_bar=np.array(section.vector("d_bar")),
            input_bound=np.asarray(input_bound, dtype=float),
            eps_abs=section.number("eps_abs", default=cls.eps_abs),
            eps_rel=section.number("eps_rel", default=cls.eps_rel),
            max_iter=section.integer("max_iter", default=cls.max_iter),
            polishing=section.flag("polishing", default=cls.polishing),
            solver=section.text("solver", default=cls.solver),
            disturbance=section.text("disturbance", default=cls.disturbance),
            formulation=section.text("formulation", default=cls.formulation),
            daqp_primal_tolerance=daqp.number("primal_tolerance", default=cls.daqp_primal_tolerance),
            daqp_dual_tolerance=daqp.number("dual_tolerance", default=cls.daqp_dual_tolerance),
        )
        daqp.finish()
        section.finish()
        return params


# Not frozen, unlike the parameters' records: one is made every sample, and a frozen dataclass sets each
# field through object.__setattr__ (some 3 us a record of this size, against 1 us); none is written to.
@dataclass
class MpcResult:
    """One MPC step's output (MinimaxMpc.solve).

    Attributes
    ----------
    tau : ndarray, shape (6,)
        Generalised force to apply, FRD [N, N m], within the input bound.
    dnu : ndarray, shape (Nu, 6)
        The planned velocity increments dnu_0 .. dnu_{Nu-1}, FRD [m/s, rad/s]; zeros on fallback.
    status : str
        The solver's status, or the reason for the fallback.
    iterations : int
        Solver iterations, the cold retry's included.
    solve_time : float
        Wall time of the whole step: data update and solve [s].
    worst_case_cost : float
        Max over the disturbance box of V at the plan, eq. (26) (dimensionless; nan on fallback).
    fallback : bool
        True when tau is the bounded fallback (hold the measured velocity), not the QP's.
    restarted : bool
        True when the warm-started solve failed and a cold one was used.
    thrust : ndarray, shape (n,) or None
        With thrusters, the thrust of each to apply, within its limits [N] (tau = B thrust); else None.
    """

    tau: np.ndarray         # generalised force to apply, FRD, within the bound
    dnu: np.ndarray         # planned velocity increments (Nu, 6)
    status: str             # the solver's status, or the reason for the fallback
    iterations: int
    solve_time: float       # wall time of the whole step: data update and solve, s
    worst_case_cost: float  # max over the disturbance box of V at the plan (nan on fallback)
    fallback: bool          # True when tau is the bounded fallback, not the QP's
    restarted: bool         # True when the warm-started solve failed and a cold one was used
    thrust: np.ndarray = None   # with thrusters: each one's thrust, within its limits [N]


class MinimaxMpc:
    """The minimax MPC of one vehicle (paper Sec. 3.2); solve(eta, nu, y_ref) once per sample.

    The QP's constant part (`structure`: P, q, A's pattern) is built here once; each sample
    `qp_data` assembles A's values and the bounds, and the backend named by `params.solver`
    (`qp_backends`: OSQP or DAQP) solves it, warm-started from the previous sample.

    Parameters
    ----------
    vehicle : Vehicle
        The controller's model: M for the input rows, chi(eta, nu) for the feedforward.
    params : MpcParameters
        Horizons, weights, bounds and the backend.

    Attributes
    ----------
    vehicle : Vehicle
    params : MpcParameters
    structure : QpStructure
        The QP's constant part, in x = [U; t] of 6 Nu + 6 N variables and 12 N + 6 Nu rows (with n
        thrusters, x = [dU; t] of n Nu + 6 N variables and 12 N + n Nu rows).
    thrusters : ThrusterLayout or None
        The vehicle's thrusters, whose space the MPC plans in (module docstring), less those stopped;
        None for the box.
    stopped : frozenset of int
        The thrusters it plans without (`stop_thrusters`); none at first.

    Raises
    ------
    ConfigError
        For thrusters whose B has rank below 6 (vehicle.actuators.controlled_axes fewer than six).

    Examples
    --------
    >>> from auv_msgs_py.core.params import load_parameter_file
    >>> from auv_msgs_py.core.vehicle import VehicleParameters, vehicle_file
    >>> data = load_parameter_file(vehicle_file())["vehicle"]
    >>> vehicle = Vehicle(VehicleParameters.from_section(Section(data, "vehicle")))
    >>> mpc = MinimaxMpc(vehicle, MpcParameters(sample_time=0.1, horizon=10, control_horizon=2, q=[5, 5, 5, 1, 1, 1],
    ...                                         r=[12] * 6, d_bar=0.5, input_bound=2000.0, solver="daqp"))
    >>> eta, nu, y_ref = np.zeros(6), np.zeros(6), np.array([10.0, 0.0, 0.0, 0.0, 0.0, 0.0])   # at rest, 10 m behind
    >>> result = mpc.solve(eta, nu, y_ref)
    >>> result.status, float(result.tau[0]), bool(np.all(np.abs(result.tau) <= 2000.0))   # full ahead, within the bound
    ('optimal', 2000.0, True)
    >>> bool(np.isclose(mpc.worst_case_cost(result.dnu.ravel(), *mpc.prediction(eta, nu, y_ref)),
    ...                 result.worst_case_cost))             # the QP's optimum is eq. (26)'s worst case at the plan
    True
    >>> mpc.solve(np.full(6, np.nan), nu, y_ref).fallback     # never raises mid-run: holds the velocity instead
    True
    """

    def __init__(self, vehicle: Vehicle, params: MpcParameters):
        self.vehicle = vehicle
        self.params = params
        n, nu_h, ts = params.horizon, params.control_horizon, params.sample_time
        self.thrusters = vehicle.params.actuators
        self.stopped = frozenset()
        width = 6 if self.thrusters is None else len(self.thrusters.thrusters)     # inputs per step
        self._n_u, self._n_t = width * nu_h, 6 * n
        self._mass_over_ts = vehicle.mass / ts
        self._joint_min = params.disturbance == "joint_min"
        self._worst_case_constant = n * float(params.q @ params.d_bar ** 2)
        # joint_min: the error rows' bounds widen by d_bar (the dead zone); worst_case: they do not.
        self._dead_zone = np.tile(params.d_bar, n) if self._joint_min else None
        # G's block (j, i), j = 1..N, i < min(j, Nu), is (j - i) Ts J_k. Its structural
        # pattern is that of J (J2 has zeros in its first column below the diagonal).
        pattern = np.ones((6, 6), dtype=bool)
        pattern[:3, 3:] = pattern[3:, :3] = False
        pattern[4:, 3] = False
        self._j_rows, self._j_cols = np.nonzero(pattern)
        if self.thrusters is None:
            # G's block entries are Ts J_k's; the input rows are (M/Ts) dnu_i; R weighs dnu_i.
            g_block_rows, g_block_cols = self._j_rows, self._j_cols
            m_rows, m_cols = np.nonzero(vehicle.mass)
            input_values = self._mass_over_ts[m_rows, m_cols]
            step_weight = params.r
        else:
            g_block_rows, g_block_cols, step_weight = self._thruster_space(pattern)
            m_rows = m_cols = np.arange(width)      # the input rows are du_i itself
            input_values = np.ones(width)
        blocks = [(j, i) for j in range(1, n + 1) for i in range(min(j, nu_h))]
        self._block_gain = np.array([float(j - i) for j, i in blocks])
        g_rows = np.concatenate([6 * (j - 1) + g_block_rows for j, _ in blocks])
        g_cols = np.concatenate([width * i + g_block_cols for _, i in blocks])
        t_index = np.arange(self._n_t)
        mass_rows = np.concatenate([width * i + m_rows for i in range(nu_h)])
        mass_cols = np.concatenate([width * i + m_cols for i in range(nu_h)])
        n_x = self._n_u + self._n_t
        rows = np.concatenate([g_rows, t_index, self._n_t + g_rows, self._n_t + t_index,
                               2 * self._n_t + mass_rows])
        cols = np.concatenate([g_cols, self._n_u + t_index, g_cols, self._n_u + t_index, mass_cols])
        self._mass_values = np.tile(input_values, nu_h)
        p_matrix = sparse.block_diag([
            sparse.kron(sparse.identity(nu_h), 2.0 * step_weight),
            sparse.diags(2.0 * np.tile(params.q, n)),
        ], format="csc")
        linear = np.concatenate([np.zeros(self._n_u),
                                 np.zeros(self._n_t) if self._joint_min else 2.0 * np.tile(params.q * params.d_bar, n)])
        # Of A's values only G's change with the state (through J_k), in both of its copies.
        n_g = g_rows.size
        varying = np.concatenate([np.arange(n_g), n_g + self._n_t + np.arange(n_g)])
        self.structure = QpStructure(p_matrix=p_matrix, linear=linear, rows=rows, cols=cols,
                                     shape=(2 * self._n_t + self._n_u, n_x), varying=varying)
        # Representative values (a generic attitude, so that no structural entry is zero):
        # OSQP scales the problem once, at setup, from these.
        generic_eta = np.array([0.0, 0.0, 0.0, 0.1, 0.1, 0.1])
        setup_values = self._a_values(ts * kinematics_matrix(generic_eta))
        if params.solver == "daqp":
            self._backend = DaqpBackend(self.structure, setup_values, primal_tolerance=params.daqp_primal_tolerance,
                                        dual_tolerance=params.daqp_dual_tolerance)
        else:
            self._backend = OsqpBackend(self.structure, setup_values, eps_abs=params.eps_abs,
                                        eps_rel=params.eps_rel, max_iter=params.max_iter, polishing=params.polishing)
        # The sample's data are written into these buffers (qp_data), so that a sample allocates
        # next to nothing: A's values with the constant entries (-I, I, M/Ts) in place and the two
        # copies of G's values as views, the bounds with their open sides in place, Ts J_k with its
        # structural zeros in place, and c as an (N, 6) array. Where one value goes to two places (G's
        # values, -c) or two rows are written alike (the input rows' sides), one view holds both, so
        # that one numpy call writes them.
        self._a_buffer = setup_values.copy()
        # G's two copies, n_g + n_t apart in A's values: (2, blocks, block entries)
        self._g_values = (self._a_buffer[:2 * (n_g + self._n_t)].reshape(2, n_g + self._n_t)[:, :n_g]
                          .reshape(2, self._block_gain.size, g_block_rows.size))
        self._block_gains = self._block_gain[:, None]
        n_rows = 2 * self._n_t + self._n_u
        self._bounds = np.zeros((2, n_rows))          # [l; u], each row contiguous as the backends take it
        self._lower, self._upper = self._bounds
        self._lower[:self._n_t] = -np.inf
        self._upper[self._n_t:2 * self._n_t] = np.inf
        # The error rows' bounds, l's rows n_t..2 n_t and u's rows 0..n_t (n_rows - n_t apart): (2, n_t)
        self._error_bounds = (self._bounds.reshape(-1)[self._n_t:2 * n_rows - self._n_t]
                              .reshape(2, n_rows - self._n_t)[:, :self._n_t])
        self._input_bounds = self._bounds[:, 2 * self._n_t:].reshape(2, nu_h, width)     # l's and u's input rows
        self._neg_input_bound = -params.input_bound
        self._input_box = np.array([self._neg_input_bound, params.input_bound])[:, None, :]   # (2, 1, 6)
        self._jt = np.zeros((6, 6))
        self._jt_entries = self._jt.reshape(-1)      # a view, row-major
        self._jt_flat_index = np.ravel_multi_index((self._j_rows, self._j_cols), (6, 6))
        self._steps = np.arange(1, n + 1)[:, None]
        self._c = np.empty((n, 6))
        self._c_values = self._c.reshape(-1)         # a view: c stacked by step
        self._condensed = None
        if params.formulation == "condensed":
            # The condensed QP plans input increments v_i, dnu_i = W v_i (condensed.py): in the box
            # v_i = (M/Ts) dnu_i, W = Ts M^-1 and R's block W'RW; with thrusters du_i, as here.
            if self.thrusters is None:
                self._condensed_w = ts * np.linalg.inv(vehicle.mass)
                weight = self._condensed_w.T @ params.r @ self._condensed_w
                step_weight = 0.5 * (weight + weight.T)
            else:
                self._condensed_w = self._increment_velocity
            self._condensed = CondensedQp(horizon=n, control_horizon=nu_h, q=params.q, d_bar=params.d_bar,
                                          step_weight=step_weight, increment_velocity=self._condensed_w,
                                          primal_tolerance=params.daqp_primal_tolerance,
                                          dual_tolerance=params.daqp_dual_tolerance)

    def _thruster_space(self, pattern):
        """W = Ts M^-1 B, the entries J W may have, and the step's weight W'RW + rho N N' (module docstring).

        Parameters
        ----------
        pattern : ndarray of bool, shape (6, 6)
            J's structural entries.

        Returns
        -------
        rows, cols : ndarray of int
            The entries of a block of G W = (j - i) Ts J_k W that can be nonzero.
        step_weight : ndarray, shape (n, n)
            The weight of each du_i, symmetric positive definite.
        """
        allocation = self.thrusters.allocation_matrix()
        rank = int(np.linalg.matrix_rank(allocation))
        if rank < 6:
            raise ConfigError(f"vehicle.actuators.controlled_axes: {self.thrusters.controlled_axes}: the MPC in "
                              f"thruster space needs thrusters that make a force on every axis (B of rank 6, got "
                              f"{rank}): it plans every axis's velocity")
        ts = self.params.sample_time
        self._allocation = allocation
        self._increment_velocity = ts * np.linalg.solve(self.vehicle.mass, allocation)      # W [m/s/N, rad/s/N]
        rows, cols = np.nonzero(pattern.astype(float) @ (self._increment_velocity != 0.0) > 0.0)
        self._g_block = (rows, cols)
        weight = self._increment_velocity.T @ self.params.r @ self._increment_velocity
        self._null_space = linalg.null_space(allocation)                            # N (n x (n - 6))
        eigenvalues = np.linalg.eigvalsh(weight)
        self._null_weight = NULL_SPACE_WEIGHT * float(eigenvalues[self._null_space.shape[1]])
        weight = weight + self._null_weight * (self._null_space @ self._null_space.T)
        return rows, cols, 0.5 * (weight + weight.T)

    def _g_entries(self, jt):
        """The entries of Ts J_k (the box) or Ts J_k W (thrusters) that G's blocks are made of."""
        if self.thrusters is None:
            return jt[self._j_rows, self._j_cols]
        return (jt @ self._increment_velocity)[self._g_block]

    def _a_values(self, jt):
        """A's values in the structure's triplet order: [G, -I; G, I; blockdiag(M/Ts)] (thrusters: G W
        for G and the identity for M/Ts)."""
        g_values = np.outer(self._block_gain, self._g_entries(jt)).ravel()
        ones = np.ones(self._n_t)
        return np.concatenate([g_values, -ones, g_values, ones, self._mass_values])

    def _sampled_kinematics(self, eta):
        """Ts J(eta_k) into the buffer `_jt`, and its structural entries in the pattern's order.

        The entries of `frames.kinematics_matrix` (eq. (1): J1 = R_zyx, J2 = T) from the same
        numpy cosines, sines and tangent, with the same products in the same order (on floats,
        where rotation_zyx and euler_rate_matrix have numpy scalars: the same IEEE arithmetic),
        each times Ts: bit for bit Ts * kinematics_matrix(eta), without its three arrays.
        """
        angles = eta[3:6]
        cphi, cth, cpsi = np.cos(angles).tolist()
        sphi, sth, spsi = np.sin(angles).tolist()
        tth = np.tan(angles[1]).item()
        ts = self.params.sample_time
        entries = np.array([ts * value for value in (
            cpsi * cth, -spsi * cphi + cpsi * sth * sphi, spsi * sphi + cpsi * cphi * sth,
            spsi * cth, cpsi * cphi + sphi * sth * spsi, -cpsi * sphi + sth * spsi * cphi,
            -sth, cth * sphi, cth * cphi,
            1.0, sphi * tth, cphi * tth,
            cphi, -sphi,
            sphi / cth, cphi / cth,
        )])
        self._jt_entries[self._jt_flat_index] = entries
        return entries

    def _sample_error(self, eta, nu, pose, reference):
        """Ts J_k into `_jt` and c, the stacked output error with U = 0 (angles wrapped to the
        nearest reference), into `_c`; returns Ts J_k's structural entries (`_sampled_kinematics`).
        `pose` and `reference` are eta and y_ref as lists of floats (the caller has them).

        The offset eta - y_ref on floats (numpy's subtraction, the same IEEE operation), its angles
        wrapped one by one (frames.wrap_float: wrap_angle's operations, bit for bit), without
        wrap_angle's three temporary arrays.
        """
        entries = self._sampled_kinematics(eta)
        x, y, z, phi, theta, psi = (value - target for value, target in zip(pose, reference))
        offset = np.array([x, y, z, wrap_float(phi), wrap_float(theta), wrap_float(psi)])
        np.multiply(self._steps, self._jt.dot(nu), out=self._c)      # Ts J_k @ nu (ndarray.dot: @'s BLAS product)
        np.add(offset, self._c, out=self._c)
        return entries

    def qp_data(self, eta, nu, y_ref, chi):
        """The sample's QP data: (A's values in triplet order, l, u); paper Sec. 3.2.

        What changes with the state is written, the rest is kept from the last sample: G's values
        (twice; Ts J_k times each block's gain), the error rows' bounds (c) and the input rows' (chi).

        Parameters
        ----------
        eta : ndarray, shape (6,)
            NED position [m] and ZYX Euler angles [rad].
        nu : ndarray, shape (6,)
            FRD body velocity [m/s, rad/s].
        y_ref : ndarray, shape (6,)
            The reference output, NED [m] and ZYX angles [rad].
        chi : ndarray, shape (6,)
            C(nu) nu + D(nu) nu + g(eta), or the feedforward in its place, FRD [N, N m].

        Returns
        -------
        a_values : ndarray, shape (nnz,)
            A's values in the order of `structure.rows` and `structure.cols`.
        lower, upper : ndarray, shape (12 N + 6 Nu,)
            Rows -t <= e <= t as e - t <= 0 and e + t >= 0 with e = c + G U [m, rad], then the input
            rows, -input_bound - chi <= (M/Ts) dnu_i <= input_bound - chi [N, N m] (with thrusters,
            reverse - B^+ chi <= du_i <= forward - B^+ chi [N]; with `mpc.disturbance: joint_min`,
            e - t <= d_bar and e + t >= -d_bar); +-inf on open sides.
            The three arrays are this MPC's own buffers, overwritten by its next sample: copy what
            is to be kept.
        """
        return self._write_qp_data(eta, nu, chi, float_list(eta), float_list(y_ref))

    def _write_qp_data(self, eta, nu, chi, pose, reference):
        """qp_data, with eta and y_ref also as lists of floats (`pose`, `reference`)."""
        entries = self._sample_error(eta, nu, pose, reference)
        if self.thrusters is not None:
            entries = self._g_entries(self._jt)
        np.multiply(self._block_gains, entries, out=self._g_values)      # each block's gain times J's entries, twice
        if self._joint_min:
            error_lower, error_upper = self._error_bounds
            np.negative(self._c_values, out=error_lower)
            np.subtract(error_lower, self._dead_zone, out=error_lower)
            np.subtract(self._dead_zone, self._c_values, out=error_upper)
        else:
            np.negative(self._c_values, out=self._error_bounds)             # -c in both
        self._write_input_bounds(chi, self._input_bounds)
        return self._a_buffer, self._lower, self._upper

    def _write_input_bounds(self, chi, bounds):
        """The bounds of each step's input increment into `bounds` (2, Nu, width), lower then upper: in the
        box -input_bound - chi and input_bound - chi [N, N m] (eq. (27)); with thrusters reverse - u_hold
        and forward - u_hold [N], u_hold = B^+ chi kept for the step's thrust. The epigraph QP's input rows
        and the condensed QP's simple bounds alike."""
        if self.thrusters is None:
            np.subtract(self._input_box, chi, out=bounds)
        else:
            self._hold = self.thrusters.pseudo_inverse @ chi          # u_hold = B^+ chi [N]
            np.subtract(self.thrusters.reverse_limits, self._hold, out=bounds[0])
            np.subtract(self.thrusters.forward_limits, self._hold, out=bounds[1])

    def prediction(self, eta, nu, y_ref):
        """(c, G) with the stacked output error e(U) = c + G U: the paper's eqs. (20) and (24).

        Parameters
        ----------
        eta, nu : array_like, shape (6,)
            Measured pose (NED [m], ZYX [rad]) and body velocity (FRD [m/s, rad/s]).
        y_ref : array_like, shape (6,)
            The reference of eq. (14); angles of the error wrapped to the nearest equivalent.

        Returns
        -------
        c : ndarray, shape (6 N,)
            The error with U = 0 [m, rad], stacked by step j = 1..N (x y z phi theta psi each).
        G : ndarray, shape (6 N, 6 Nu)
            With J(eta) frozen over the horizon (eq. (15)) [m s/m, ...]: block (j, i) is (j - i) Ts
            J(eta) for i < min(j, Nu), zero otherwise, so that G U is in [m, rad] for U in [m/s, rad/s]
            (the velocity increments: with thrusters, U = (I kron W) dU of the thrust increments).
        """
        n, nu_h = self.params.horizon, self.params.control_horizon
        self._sample_error(eta, nu, float_list(eta), float_list(y_ref))
        c, jt = self._c.ravel().copy(), self._jt
        g = np.zeros((6 * n, 6 * nu_h))
        for j in range(1, n + 1):
            for i in range(min(j, nu_h)):
                g[6 * (j - 1):6 * j, 6 * i:6 * (i + 1)] = (j - i) * jt
        return c, g

    def worst_case_cost(self, u, c, g):
        """The worst case of the paper's eq. (26) at a plan U: max over ``|D| <= d_bar`` of V(U, D),
        closed-form for diagonal Q: ``sum q_i (|e_i| + d_bar_i)^2 + U'RU`` (dimensionless cost).

        Parameters
        ----------
        u : array_like, shape (6 Nu,)
            The plan U = [dnu_0 .. dnu_{Nu-1}], FRD [m/s, rad/s].
        c : ndarray, shape (6 N,)
            The free-response error of `prediction` [m, rad].
        g : ndarray, shape (6 N, 6 Nu)
            G of `prediction`.

        Returns
        -------
        float
            The worst-case cost, sum_i dnu_i' R dnu_i included (dimensionless).
        """
        e = np.abs(c + g @ u).reshape(-1, 6)
        r_blocks = np.asarray(u).reshape(-1, 6)
        return float(np.sum(self.params.q * (e + self.params.d_bar) ** 2)
                     + np.einsum("ij,jk,ik->", r_blocks, self.params.r, r_blocks))

    def stop_thrusters(self, stopped):
        """Plan from the next solve on without the thrusters `stopped` (indices; thruster_faults): their
        limits zero, so that their increments are held at zero by the QP's own input rows, and their
        share of the hold thrust u_hold = B^+ chi given to the others (ThrusterLayout.with_stopped).
        The QP's structure is unchanged: only its bounds, which every sample writes anew.

        Parameters
        ----------
        stopped : iterable of int
            The thrusters to leave out, all of them so far (0-based, as the vehicle file lists them).

        Raises
        ------
        ValueError
            For a vehicle without thrusters.
        """
        if self.thrusters is None:
            raise ValueError("stop_thrusters: this MPC commands a generalised-force box, not thrusters")
        self.stopped = frozenset(stopped)
        self.thrusters = self.vehicle.params.actuators.with_stopped(self.stopped)

    def take_thruster_report(self, commanded, delivered):
        """The thrusters' report of the last sample (`controller.thruster_telemetry`): each one newly
        stopped (thruster_faults.stopped_thrusters) is left out from the next solve on.

        Parameters
        ----------
        commanded : array_like, shape (n,)
            The thrusts this MPC commanded over the sample [N].
        delivered : array_like, shape (n,)
            What the thrusters delivered over it [N].

        Returns
        -------
        frozenset of int
            The thrusters that stopped over it and were not known to have stopped before.
        """
        newly = stopped_thrusters(commanded, delivered) - self.stopped
        if newly:
            self.stop_thrusters(self.stopped | newly)
        return newly

    def solve(self, eta, nu, y_ref, feedforward=None):
        """One MPC step: the QP of eq. (26), then tau = (M/Ts) dnu_0 + chi (eqs. (27)-(28)).

        Parameters
        ----------
        eta : array_like, shape (6,)
            Measured pose, NED position [m] and ZYX angles [rad].
        nu : array_like, shape (6,)
            Measured body velocity, FRD [m/s, rad/s].
        y_ref : array_like, shape (6,)
            The reference of eq. (14), NED [m] and ZYX angles [rad].
        feedforward : array_like, shape (6,), optional
            FRD [N, N m]; replaces chi(eta, nu) in the input bounds and in tau
            (controller.CorrectedFeedforward: less a disturbance estimate, or at the velocity relative
            to a current); None: chi.

        Returns
        -------
        MpcResult
            Its tau (FRD [N, N m]) is within the input bound of eq. (3) (with thrusters, tau = B thrust
            and each thrust within its own limits), never raising mid-run: a non-finite eta, nu or
            y_ref, or a solve that fails warm and cold, gives the fallback that holds the measured
            velocity (dnu = 0, tau = chi clipped to the bound, NaN as 0; with thrusters, B^+ chi clipped).
        """
        started = time.perf_counter()
        eta, nu = np.asarray(eta, dtype=float), np.asarray(nu, dtype=float)
        params = self.params
        chi = self.vehicle.chi(eta, nu) if feedforward is None else feedforward
        pose, reference = eta.tolist(), float_list(y_ref)
        if not all(map(math.isfinite, pose + nu.tolist() + reference)):
            return self._fallback(chi, "non-finite input", 0, started)
        if self._condensed is not None:
            condensed = self._solve_condensed(eta, nu, y_ref, chi, pose, reference, started)
            if condensed is not None:
                return condensed
        self._backend.update(*self._write_qp_data(eta, nu, chi, pose, reference))
        result = self._backend.solve()
        iterations = result.iterations
        restarted = not result.usable
        if restarted:
            # A warm start from a far-off plan can stall ADMM on this degenerate problem
            # (t = |e| = 0 makes both sides of a constraint active); a cold start does not.
            # DAQP restarts from the empty active set the same way.
            self._backend.reset()
            result = self._backend.solve()
            iterations += result.iterations
        status = result.status
        if not result.usable:
            return self._fallback(chi, f"solver: {status}", iterations, started)
        if self.thrusters is not None:
            return self._thruster_result(result.x[:self._n_u], result.objective + self._worst_case_constant,
                                         status, eta, nu, y_ref, iterations, restarted, started)
        dnu = result.x[:self._n_u].reshape(-1, 6)
        tau = self._mass_over_ts.dot(dnu[0]) + chi        # (M/Ts) @ dnu_0 + chi
        np.minimum(np.maximum(tau, self._neg_input_bound, out=tau), params.input_bound, out=tau)   # np.clip
        if self._joint_min:     # the QP's objective is the joint minimum: evaluate the worst case at the plan
            worst = self.worst_case_cost(result.x[:self._n_u], *self.prediction(eta, nu, y_ref))
        else:
            worst = result.objective + self._worst_case_constant
        return MpcResult(tau=tau, dnu=dnu, status=status, iterations=iterations,
                         solve_time=time.perf_counter() - started,
                         worst_case_cost=worst,
                         fallback=False, restarted=restarted)

    def _solve_condensed(self, eta, nu, y_ref, chi, pose, reference, started):
        """The step from the condensed QP (condensed.py), tau = v_0 + chi (box) or B (u_hold + du_0);
        None where it leaves the sample to the epigraph QP (no certified plan)."""
        self._sample_error(eta, nu, pose, reference)
        self._write_input_bounds(chi, self._condensed.input_bounds)
        solution = self._condensed.solve(self._jt, self._c)
        if solution is None:
            return None
        if self.thrusters is not None:
            return self._thruster_result(solution.increments, solution.cost, solution.status, eta, nu, y_ref,
                                         solution.iterations, solution.restarted, started)
        tau = solution.increments[0] + chi              # eq. (27): (M/Ts) dnu_0 + chi
        np.minimum(np.maximum(tau, self._neg_input_bound, out=tau), self.params.input_bound, out=tau)   # np.clip
        return MpcResult(tau=tau, dnu=solution.increments @ self._condensed_w.T, status=solution.status,
                         iterations=solution.iterations, solve_time=time.perf_counter() - started,
                         worst_case_cost=solution.cost, fallback=False, restarted=solution.restarted)

    def _thruster_result(self, increments, cost, status, eta, nu, y_ref, iterations, restarted, started):
        """The thrust u_0 = u_hold + du_0 (clipped to the limits the solver met to its tolerance), tau = B
        u_0, the velocity increments W du_i, and eq. (26)'s worst case (`cost`, the QP's optimum with
        the worst case's constant, less its null-space term; module docstring)."""
        increments = increments.reshape(-1, self._increment_velocity.shape[1])
        thrust = self.thrusters.saturate(self._hold + increments[0])
        dnu = increments @ self._increment_velocity.T
        if self._joint_min:
            worst = self.worst_case_cost(dnu.ravel(), *self.prediction(eta, nu, y_ref))
        else:
            null_cost = self._null_weight * float(np.sum((increments @ self._null_space) ** 2))
            worst = cost - null_cost
        return MpcResult(tau=self._allocation @ thrust, dnu=dnu, status=status, iterations=iterations,
                         solve_time=time.perf_counter() - started, worst_case_cost=worst, fallback=False,
                         restarted=restarted, thrust=thrust)

    def _fallback(self, chi, reason, iterations, started):
        """Hold the measured velocity (dnu = 0), within the bound; never raise mid-run."""
        thrust = None
        if self.thrusters is None:
            tau = np.clip(np.nan_to_num(chi), -self.params.input_bound, self.params.input_bound)
        else:
            thrust = self.thrusters.allocate(np.nan_to_num(chi))[0]
            tau = self._allocation @ thrust
        return MpcResult(tau=tau, dnu=np.zeros((self.params.control_horizon, 6)), status=reason,
                         iterations=iterations, solve_time=time.perf_counter() - started,
                         worst_case_cost=float("nan"), fallback=True, restarted=False, thrust=thrust)
