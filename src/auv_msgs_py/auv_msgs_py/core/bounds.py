"""Declared physical bounds of the vehicle's state and of a commanded force.

A value beyond these is not a vehicle this project simulates: in a received message it is
refused like NaN (a 1e30 position would otherwise reach the QP as "problem data"), and in
the plant's own state it means the integration diverged, which ends the run. The bounds are
generous (a hundred times what the Naminow-D ever reaches) so that no real run meets them.
"""

import math

from auv_msgs_py.core.frames import float_list

POSITION_LIMIT_M = 1e5              # |x|, |y|, |z| in map [m]
LINEAR_VELOCITY_LIMIT_MPS = 50.0    # |u|, |v|, |w| [m/s]
ANGULAR_VELOCITY_LIMIT_RADPS = 50.0  # |p|, |q|, |r| [rad/s]
FORCE_LIMIT_N = 1e6                 # |force| [N] and |torque| [N m] of a command or a wave force


def beyond(values, limit):
    """True when any of `values` (floats) is non-finite or its magnitude exceeds `limit`.

    On Python floats: the plant asks this every sample, and for three values numpy's
    reductions cost several times more.

    Parameters
    ----------
    values : iterable of float
        The values to check, in `limit`'s unit.
    limit : float
        The largest magnitude allowed, e.g. POSITION_LIMIT_M [m] or FORCE_LIMIT_N [N].

    Returns
    -------
    bool
        True if some value is NaN, infinite or beyond +-limit.

    Examples
    --------
    >>> beyond([1.0, -2.0, 3.0], 5.0), beyond([1.0, float("nan")], 5.0), beyond([-6.0], 5.0)
    (False, True, True)
    """
    values = list(values)
    return not (all(map(math.isfinite, values)) and max(map(abs, values), default=-math.inf) <= limit)


def state_out_of_bounds(eta, nu):
    """Why the state (eta NED, nu FRD) is not physical, or None if it is.

    Parameters
    ----------
    eta : array_like, shape (6,)
        Pose, NED position [m] and ZYX angles [rad].
    nu : array_like, shape (6,)
        Body velocity, FRD [m/s, rad/s].

    Returns
    -------
    str or None
        The first violation found, in this order: a position not finite or beyond POSITION_LIMIT_M
        on some axis, an attitude not finite (the angles have no bound), a linear velocity not finite
        or beyond LINEAR_VELOCITY_LIMIT_MPS, an angular one not finite or beyond
        ANGULAR_VELOCITY_LIMIT_RADPS; None when there is none.

    Examples
    --------
    >>> state_out_of_bounds([0.0] * 6, [1.0, 0.0, 0.0, 0.0, 0.0, 0.1]) is None
    True
    >>> state_out_of_bounds([0.0, 0.0, 2e5, 0.0, 0.0, 0.0], [0.0] * 6)
    'position [0.0, 0.0, 200000.0] beyond +-100000 m'
    """
    eta, nu = float_list(eta), float_list(nu)
    if len(eta) == 6 and len(nu) == 6:
        # Within every bound (the plant's every sample): the checks below at once, each value compared by itself
        # (a NaN compares false, so a magnitude within its bound is finite too).
        x, y, z, phi, theta, psi = eta
        u, v, w, p, q, r = nu
        if (abs(x) <= POSITION_LIMIT_M and abs(y) <= POSITION_LIMIT_M and abs(z) <= POSITION_LIMIT_M
                and math.isfinite(phi) and math.isfinite(theta) and math.isfinite(psi)
                and abs(u) <= LINEAR_VELOCITY_LIMIT_MPS and abs(v) <= LINEAR_VELOCITY_LIMIT_MPS
                and abs(w) <= LINEAR_VELOCITY_LIMIT_MPS and abs(p) <= ANGULAR_VELOCITY_LIMIT_RADPS
                and abs(q) <= ANGULAR_VELOCITY_LIMIT_RADPS and abs(r) <= ANGULAR_VELOCITY_LIMIT_RADPS):
            return None
    if beyond(eta[:3], POSITION_LIMIT_M):
        return f"position {eta[:3]} beyond +-{POSITION_LIMIT_M:g} m"
    if not all(map(math.isfinite, eta[3:])):
        return f"attitude {eta[3:]} not finite"
    if beyond(nu[:3], LINEAR_VELOCITY_LIMIT_MPS):
        return f"linear velocity {nu[:3]} beyond +-{LINEAR_VELOCITY_LIMIT_MPS:g} m/s"
    if beyond(nu[3:], ANGULAR_VELOCITY_LIMIT_RADPS):
        return f"angular velocity {nu[3:]} beyond +-{ANGULAR_VELOCITY_LIMIT_RADPS:g} rad/s"
    return None
