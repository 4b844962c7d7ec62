"""QP solvers behind the minimax MPC: one problem, two backends (`mpc.solver`).

The problem (paper Sec. 3.2, the minimax QP in x = [U; t] built by `minimax.MinimaxMpc`) is::

    min 0.5 x'Px + q'x   s.t.   l <= A x <= u,

with P and q constant, the sparsity pattern of A fixed and its values, l and u new every
sample. `QpStructure` holds the constant part, and which of A's values change from sample to
sample; each sample the MPC passes A's values in the order of the structure's (rows, cols)
triplets and the bounds (+-inf where a side is open). A backend solves it warm-started from
the previous sample, and on request from scratch (the MPC's cold retry).
The authors' joint minimisation (`mpc.disturbance: joint_min`, minimax.py) is the same
structure with another linear term and error-row bounds, so both backends solve it unchanged.

* `osqp` (ADMM, sparse): first-order, accurate to its tolerance (5e-4 in the presets);
  the project's default, every trajectory as before this interface existed.
* `daqp` (dual active set, dense, Arnstrom et al. 2022): exact to its primal/dual
  feasibility tolerances, warm-started from the previous active set; on the paper's
  problem (72 variables, 132 rows, P diagonal) one or a few iterations per sample.
  In thruster space (a vehicle with thrusters, minimax.py) the input rows are the thrust
  increments themselves, bounded by each thruster's limits, and P couples them (W'RW): DAQP is
  then handed the problem in variables that make its Hessian diagonal (`DaqpBackend`), the same
  QP, its solution mapped back.
"""

import ctypes
import math
import signal
from dataclasses import dataclass

import daqp
import numpy as np
import osqp
import osqp.ext_builtin
from scipy import linalg, sparse

SOLVERS = ("osqp", "daqp")
_OSQP_USABLE = {"solved", "solved inaccurate"}
# Solves in a row that a stream of SIGINTs may interrupt before the step is given up (a fallback).
_OSQP_INTERRUPTED_RETRIES = 10
# OSQP's own flag: true when its SIGINT handler ran during the last solve, even after its final
# check (the solution is then complete and "solved", but the signal was taken all the same).
_osqp_took_a_sigint = ctypes.CDLL(osqp.ext_builtin.__file__).osqp_is_interrupted
_osqp_took_a_sigint.restype = ctypes.c_int
# DAQP's exit flags (https://darnstrom.github.io/daqp/parameters); > 0 is a solution.
DAQP_STATUS = {1: "optimal", 2: "soft optimal", -1: "primal infeasible", -2: "cycling",
                -3: "unbounded", -4: "iteration limit", -5: "nonconvex", -6: "initial working set overdetermined"}


@dataclass(frozen=True)
class QpStructure:
    """The constant part of the QP.

    Attributes
    ----------
    p_matrix : scipy.sparse matrix, shape (n, n)
        P, symmetric positive definite (minimax: 2 blockdiag(I_Nu kron R, diag(q, ..., q)), n = 6 Nu
        + 6 N; in thruster space, R's block is W'RW + rho N N' of the n thrusts, n Nu + 6 N variables;
        only semidefinite if some q_i = 0, which MpcParameters accepts).
    linear : ndarray, shape (n,)
        The cost's linear term q.
    rows, cols : ndarray of int, shape (nnz,)
        A's structural entries, in the order the values come.
    shape : tuple of 2 int
        (m, n) of A.
    varying : ndarray of int, shape (k,), optional
        The positions, in triplet order, of A's values that may change from sample to sample (the
        others keep the values the backend was set up with); None: all of them.

    Examples
    --------
    min 0.5 (x1^2 + x2^2) - x1 - x2 s.t. x1 + x2 <= 1: P = I, q = [-1, -1], one row of A with two entries.

    >>> structure = QpStructure(p_matrix=sparse.identity(2, format="csc"), linear=np.array([-1.0, -1.0]),
    ...                         rows=np.array([0, 0]), cols=np.array([0, 1]), shape=(1, 2))
    >>> structure.rows.size == structure.cols.size, structure.shape
    (True, (1, 2))
    """

    p_matrix: sparse.spmatrix
    linear: np.ndarray
    rows: np.ndarray
    cols: np.ndarray
    shape: tuple
    varying: np.ndarray | None = None


@dataclass(frozen=True)
class QpSolution:
    """One solve's result, the same from either backend.

    Attributes
    ----------
    x : ndarray, shape (n,), or None
        The primal solution, None when the solver gave none.
    objective : float
        0.5 x'Px + q'x at x.
    status : str
        The solver's own status text.
    iterations : int
        The solver's iterations.
    usable : bool
        A solution to act on: solved, finite.
    """

    x: np.ndarray | None    # the primal solution (n,), None when the solver gave none
    objective: float        # 0.5 x'Px + q'x at x
    status: str             # the solver's own status text
    iterations: int
    usable: bool            # a solution to act on: solved, finite


class OsqpBackend:
    """OSQP set up once (scaled from `a_values_setup`, values with no structural zero).

    Parameters
    ----------
    structure : QpStructure
        P, q and A's pattern.
    a_values_setup : array_like, shape (nnz,)
        Representative values of A in triplet order, none zero: OSQP scales the problem from them.
    eps_abs, eps_rel : float
        OSQP's absolute and relative tolerances.
    max_iter : int
        OSQP's iteration limit.
    polishing : bool
        OSQP's polish step.

    Examples
    --------
    >>> structure = QpStructure(sparse.identity(2, format="csc"), np.array([-1.0, -1.0]), np.array([0, 0]),
    ...                         np.array([0, 1]), shape=(1, 2))        # x1 + x2 <= 1 (QpStructure)
    >>> solver = OsqpBackend(structure, [1.0, 1.0], eps_abs=1e-6, eps_rel=1e-6, max_iter=4000, polishing=True)
    >>> solver.update(np.array([1.0, 1.0]), lower=np.array([-np.inf]), upper=np.array([1.0]))
    >>> solution = solver.solve()
    >>> solution.usable, np.allclose(solution.x, [0.5, 0.5]), round(solution.objective, 6)
    (True, True, -0.75)
    """

    def __init__(self, structure: QpStructure, a_values_setup, *, eps_abs, eps_rel, max_iter, polishing):
        # A's values arrive in triplet order; csc_order maps them to OSQP's CSC order.
        order = sparse.coo_matrix((np.arange(1.0, structure.rows.size + 1), (structure.rows, structure.cols)),
                                  shape=structure.shape).tocsc()
        order.sort_indices()
        self._csc_order = order.data.astype(int) - 1
        a_matrix = order.copy()
        a_matrix.data = np.asarray(a_values_setup, dtype=float)[self._csc_order]
        self._shape = structure.shape
        bound = np.full(structure.shape[0], np.inf)
        self._solver = osqp.OSQP(algebra="builtin")     # the algebra whose interrupt flag is read below
        self._solver.setup(sparse.triu(structure.p_matrix, format="csc"), structure.linear, a_matrix, -bound, bound,
                           verbose=False, warm_starting=True, polishing=polishing, alpha=1.8, check_termination=10,
                           eps_abs=eps_abs, eps_rel=eps_rel, max_iter=max_iter)

    def update(self, a_values, lower, upper):
        """The sample's data: A's values and the bounds.

        Parameters
        ----------
        a_values : ndarray, shape (nnz,)
            A's values in the structure's triplet order.
        lower, upper : ndarray, shape (m,)
            l and u; +-inf where a side is open.
        """
        self._solver.update(Ax=a_values[self._csc_order], l=lower, u=upper)

    def solve(self):
        """Solve warm-started. OSQP installs its own SIGINT handler while it solves and keeps a
        SIGINT that lands then (stopping early: "Solver interrupted"); that signal is raised
        again here, now that the process's own handler is back (a node's stop flag, Python's
        KeyboardInterrupt), and an interrupted step solved again (from where the interrupted
        solve stopped, so its last bits may differ), so that a Ctrl-C neither goes unheard nor
        turns into a fallback. Blocking the signal around the solve cannot do this:
        the kernel then hands it to another thread (DDS has several), where OSQP takes it all the same.

        Returns
        -------
        QpSolution
            Usable when OSQP's status is "solved" or "solved inaccurate" and x is finite; after
            _OSQP_INTERRUPTED_RETRIES interrupted solves in a row, the last one's (not usable).
        """
        for _ in range(_OSQP_INTERRUPTED_RETRIES):
            result = self._solver.solve(raise_error=False)
            if _osqp_took_a_sigint():
                signal.raise_signal(signal.SIGINT)
            if result.info.status_val != osqp.SolverStatus.OSQP_SIGINT:
                break
        usable = (result.info.status in _OSQP_USABLE and result.x is not None
                  and bool(np.all(np.isfinite(result.x))))
        return QpSolution(x=result.x, objective=result.info.obj_val, status=result.info.status,
                          iterations=result.info.iter, usable=usable)

    def reset(self):
        """Forget the warm start: the next solve starts from x = 0, y = 0."""
        m, n = self._shape
        self._solver.warm_start(x=np.zeros(n), y=np.zeros(m))


@dataclass(frozen=True)
class DiagonalisingChange:
    """The change of variables that hands DAQP a diagonal Hessian (`DaqpBackend`).

    Over the span S of P's coupled columns (from the first column with an off-diagonal entry to the
    last), with P_SS = L L' (Cholesky), x_S = T z_S for T = L^-T; the other variables are kept. Then::

        0.5 x'Px = 0.5 z_S'z_S + (the rest, diagonal),
        q_S'x_S  = (T'q_S)'z_S = (L^-1 q_S)'z_S,
        A x      = A[:, S] T z_S + (the rest):

    the same QP, the same rows, with P_SS = I.

    Attributes
    ----------
    columns : slice
        S, the span of the coupled columns.
    transform : ndarray, shape (k, k)
        T = L^-T, upper triangular: x_S = T z_S (k columns in S).
    rows : slice
        The span of the rows that hold a varying value of A in S: their ``A[rows, S] T`` is formed
        each sample.
    direct : ndarray of int
        The positions, among the varying values, of those outside rows x S: written as they are.

    Examples
    --------
    P = [[2, 1], [1, 2]] couples x1 and x2; T'P T = I.

    >>> hessian = np.array([[2.0, 1.0], [1.0, 2.0]])
    >>> change = DiagonalisingChange.of(hessian, rows=np.array([0, 0]), cols=np.array([0, 1]))
    >>> change.columns, np.allclose(change.transform.T @ hessian @ change.transform, np.eye(2))
    (slice(0, 2, None), True)
    >>> DiagonalisingChange.of(np.diag([2.0, 3.0]), rows=np.array([0]), cols=np.array([0])) is None   # diagonal
    True
    """

    columns: slice
    transform: np.ndarray
    rows: slice
    direct: np.ndarray

    @classmethod
    def of(cls, hessian, rows, cols):
        """The change for P, or None where P is diagonal (nothing to change) or P_SS is not positive
        definite (DAQP then factors P itself, regularising it where it must).

        Parameters
        ----------
        hessian : ndarray, shape (n, n)
            P, dense.
        rows, cols : ndarray of int, shape (k,)
            The row and column of each of A's varying values.

        Returns
        -------
        DiagonalisingChange or None
        """
        coupled = np.flatnonzero(np.any((hessian - np.diag(np.diag(hessian))) != 0.0, axis=0))
        if coupled.size == 0:
            return None
        columns = slice(int(coupled[0]), int(coupled[-1]) + 1)
        try:
            factor = linalg.cholesky(hessian[columns, columns], lower=True)
        except linalg.LinAlgError:
            return None
        transform = linalg.solve_triangular(factor, np.eye(factor.shape[0]), lower=True).T
        in_columns = (cols >= columns.start) & (cols < columns.stop)
        changing_rows = rows[in_columns]
        row_span = (slice(int(changing_rows.min()), int(changing_rows.max()) + 1) if changing_rows.size
                    else slice(0, 0))
        in_block = in_columns & (rows >= row_span.start) & (rows < row_span.stop)
        return cls(columns=columns, transform=transform, rows=row_span, direct=np.flatnonzero(~in_block))

    def hessian(self, hessian):
        """T'PT: P's diagonal, I on S."""
        changed = np.diag(np.diag(hessian))
        span = np.arange(self.columns.start, self.columns.stop)
        changed[span, span] = 1.0
        return changed

    def linear(self, linear):
        """T'q: L^-1 q_S on S, q elsewhere."""
        changed = np.array(linear, dtype=float)
        changed[self.columns] = self.transform.T @ changed[self.columns]
        return changed


class DaqpBackend:
    """DAQP on the dense problem; its workspace is set up once, then updated each sample.

    Rows with both bounds infinite are not a concern here (every row of the minimax QP has
    one finite side); DAQP takes +-inf as an open side. Warm start: an update without a
    `sense` keeps the active set of the previous solve, so a sample whose active set did not
    change solves in one iteration.

    Only A's `varying` values are written into the dense A each sample, and DAQP is handed the
    same arrays every time (it keeps them, with no copy). A new A makes DAQP form its M = A R^-1
    again and refactor the working set from scratch (its update; the bounds alone would not):
    on the minimax QP, where each ``t_i = |e_i|`` holds one of its two rows active, nearly as many
    active rows as variables, most of an update's time.

    DAQP solves the QP as a least-distance problem in R x, H = R'R (Arnstrom et al. 2022), and keeps
    R^-1 as it finds it (its C sources, src/utils.c: daqp_update_Rinv tests H for a diagonal and keeps
    only a vector of scales; daqp_update_M then forms M = A R^-1 as a scaling of A's columns, m n
    products, where a full R^-1 costs m n^2 / 2 each update, zeros included). Where P couples
    variables (in thruster space the thrust increments, through W'RW), DAQP is handed the same QP in
    the variables of `DiagonalisingChange`, whose Hessian is diagonal: its least-distance problem is
    the same one (M = A T, T = R^-1 on S for the factor R = L' DAQP would have taken), formed here,
    once for the constant values and each sample for the rows of A with a varying value in the
    coupled span S, a (rows x k) by (k x k) product for the k columns of S. The solution is mapped back, x_S = T z_S;
    the rows, their bounds and the warm-started active set are the same. A diagonal P (the paper's
    problem) is handed to DAQP as it is.

    Parameters
    ----------
    structure : QpStructure
        P, q and A's pattern (A is held dense, shape (m, n)).
    a_values_setup : array_like, shape (nnz,)
        Initial values of A in triplet order.
    primal_tolerance, dual_tolerance : float
        DAQP's primal and dual feasibility tolerances.

    Raises
    ------
    ValueError
        When DAQP's setup fails (a negative exit flag).

    Examples
    --------
    >>> structure = QpStructure(sparse.identity(2, format="csc"), np.array([-1.0, -1.0]), np.array([0, 0]),
    ...                         np.array([0, 1]), shape=(1, 2))        # x1 + x2 <= 1 (QpStructure)
    >>> solver = DaqpBackend(structure, [1.0, 1.0], primal_tolerance=1e-9, dual_tolerance=1e-12)
    >>> solver.update(np.array([1.0, 1.0]), lower=np.array([-np.inf]), upper=np.array([1.0]))
    >>> solution = solver.solve()
    >>> solution.status, solution.x.tolist(), solution.iterations
    ('optimal', [0.5, 0.5], 2)
    >>> solver.update(np.array([1.0, 1.0]), lower=np.array([-np.inf]), upper=np.array([1.2]))   # the next sample
    >>> solution = solver.solve()
    >>> solution.x.tolist(), solution.iterations           # the same active set: one iteration
    ([0.6, 0.6], 1)
    """

    def __init__(self, structure: QpStructure, a_values_setup, *, primal_tolerance, dual_tolerance):
        m, n = structure.shape
        flat_index = structure.rows * n + structure.cols
        self._varying = np.arange(flat_index.size) if structure.varying is None else structure.varying
        self._varying_flat_index = flat_index[self._varying]
        # The varying values as runs of consecutive positions (the minimax QP's two copies of G):
        # each run is read as a slice, a view, where a gather of all of them would copy them first.
        breaks = np.flatnonzero(np.diff(self._varying) != 1) + 1
        self._varying_runs = [(slice(int(run[0]), int(run[-1]) + 1), flat_index[run])
                              for run in np.split(self._varying, breaks) if run.size]
        self._a_dense = np.zeros((m, n))
        self._a_entries = self._a_dense.reshape(-1)      # a view: A's entries in row-major order
        self._a_entries[flat_index] = a_values_setup
        hessian = structure.p_matrix.toarray()
        linear = np.asarray(structure.linear, dtype=float)
        self._change = DiagonalisingChange.of(hessian, structure.rows[self._varying], structure.cols[self._varying])
        if self._change is None:
            self._a_model = self._a_dense                # DAQP's A is A itself
        else:
            change = self._change
            hessian, linear = change.hessian(hessian), change.linear(linear)
            self._a_model = self._a_dense.copy()         # DAQP's A: A with A[:, S] T in place of A[:, S]
            self._a_model[:, change.columns] = self._a_dense[:, change.columns] @ change.transform
            self._model_entries = self._a_model.reshape(-1)
            self._direct_flat_index = self._varying_flat_index[change.direct]
            self._varying_direct = self._varying[change.direct]
            self._block = (change.rows, change.columns)
        self._hessian = np.ascontiguousarray(hessian)
        self._cold = np.zeros(m, dtype=np.intc)
        bound = np.full(m, np.inf)
        self._model = daqp.Model()
        exitflag, _ = self._model.setup(self._hessian, linear, self._a_model, bound, -bound)
        if exitflag < 0:
            raise ValueError(f"DAQP setup failed (exit flag {exitflag})")
        self._model.settings = {"primal_tol": primal_tolerance, "dual_tol": dual_tolerance}

    def update(self, a_values, lower, upper):
        """The sample's data: A's values and the bounds; the active set is kept (warm start).

        Parameters
        ----------
        a_values : ndarray, shape (nnz,)
            A's values in the structure's triplet order (of which the `varying` ones are read).
        lower, upper : ndarray, shape (m,)
            l and u; +-inf where a side is open (float64 and contiguous: DAQP keeps them as they
            are until the next update).
        """
        for positions, entries in self._varying_runs:
            self._a_entries[entries] = a_values[positions]
        if self._change is not None:
            self._model_entries[self._direct_flat_index] = a_values[self._varying_direct]
            self._a_model[self._block] = self._a_dense[self._block] @ self._change.transform
        self._model.update(A=self._a_model, bupper=upper, blower=lower)

    def solve(self):
        """Solve from the previous active set.

        Returns
        -------
        QpSolution
            Usable when DAQP's exit flag is > 0 (a solution) and x is finite; the status names the
            exit flag. x is in the structure's variables (x_S = T z_S where DAQP solved in z).
        """
        x, objective, exitflag, info = self._model.solve()      # x: a new array of DAQP's
        # x'x is finite only if every x_i is (and then nearly always): the elementwise test only where it is not.
        usable = exitflag > 0 and x is not None and (math.isfinite(x @ x) or bool(np.isfinite(x).all()))
        if self._change is not None and x is not None:
            columns = self._change.columns
            x[columns] = self._change.transform @ x[columns]
        return QpSolution(x=x, objective=float(objective),
                          status=DAQP_STATUS.get(exitflag, f"exit flag {exitflag}"),
                          iterations=int(info["iterations"]), usable=usable)

    def reset(self):
        """Forget the warm start: the next solve starts from the empty active set."""
        self._model.update(sense=self._cold)
