"""The metrics every run reports (DESIGN section 9), from plain arrays.

Pure functions of the logged series, so that a live run and (later) a recorded bag
give the same numbers through the same code.
"""

from collections import Counter

import numpy as np

# Every kind of fault a run can meet, in the order the outcome lists them, with what it counts and
# who counts it (the documentation's outcome reference is generated from this table). A run that
# completes with any of them counted is "complete with faults" (exit status 3), never a clean success.
FAULT_KINDS = {
    "command_timeouts": "the plant applied the zero wrench: the MPC was gone (no `mpc` publisher on "
                        "/auv/wrench_cmd, or its DDS liveliness lost) for `sil.command_timeout_s`; never because "
                        "it was slow (plant)",
    "solver_fallbacks": "the MPC returned its bounded hold-velocity input instead of the QP's (MPC, plain loop)",
    "solver_restarts": "a warm-started solve failed and a cold one was used (MPC, plain loop)",
    "dropped_messages": "input messages refused (NaN/inf, beyond the declared bounds, wrong frame, zero "
                        "quaternion, a Path too large), by topic and reason (every node)",
    "foreign_publishers": "odometry publishers other than the one followed (guidance, MPC)",
    "missing_samples": "samples k without odometry, reference, applied wrench, wave force or solver record, left "
                       "out of the metrics (the run log)",
    "node_exits": "a node process that ended during the run, with its exit status or signal (launcher)",
    "node_restarts": "a node process respawned by the launcher (launcher)",
    "recorder_errors": "the recording stopped (disk) or could not be finalized (recorder)",
    "plant_diverged": "a non-finite or out-of-bounds plant state: the run ends at once (plant, plain loop)",
}


class Faults:
    """Counts per fault kind, the sim time of each kind's first occurrence, and details.

    Details: `dropped_messages` by topic and reason, `node_exits` one entry per exit
    (node, exit status or signal, time), `plant_diverged` the reason. Pure data, so that the
    plain loop, the live graph and a bag give their faults through the same code.
    """

    def __init__(self):
        self._count = dict.fromkeys(FAULT_KINDS, 0)
        self._first = dict.fromkeys(FAULT_KINDS)
        self._by_topic = {}         # topic -> reason -> count
        self._events = {}           # kind -> list of detail dicts

    def add(self, kind, time_s, count=1, detail=None):
        """Count `count` faults of `kind`, the first of them at `time_s` (sim seconds)."""
        if kind not in self._count:
            raise KeyError(f"unknown fault kind {kind!r}")
        if count <= 0:
            return
        self._count[kind] += count
        if time_s is not None and (self._first[kind] is None or time_s < self._first[kind]):
            self._first[kind] = float(time_s)
        if detail is not None:
            self._events.setdefault(kind, []).append(detail)

    def drop(self, topic, reason, time_s, count=1):
        """`count` messages on `topic` refused for `reason`."""
        self.add("dropped_messages", time_s, count)
        reasons = self._by_topic.setdefault(topic, {})
        reasons[reason] = reasons.get(reason, 0) + count

    def count(self, kind):
        return self._count[kind]

    @property
    def total(self):
        return sum(self._count.values())

    def as_dict(self):
        """JSON-ready: {kind: {"count", "first_time_s"[, details]}} for every kind."""
        out = {}
        for kind in FAULT_KINDS:
            entry = {"count": self._count[kind], "first_time_s": self._first[kind]}
            if kind == "dropped_messages":
                entry["by_topic"] = {topic: dict(sorted(reasons.items()))
                                     for topic, reasons in sorted(self._by_topic.items())}
            elif kind in self._events:
                entry["events"] = list(self._events[kind])
            out[kind] = entry
        return out

    def summary(self):
        """One line: the kinds that occurred with their counts and first times."""
        parts = [f"{kind} {self._count[kind]} (first at {self._first[kind]:.1f} s)"
                 if self._first[kind] is not None else f"{kind} {self._count[kind]}"
                 for kind in FAULT_KINDS if self._count[kind]]
        return ", ".join(parts) if parts else "none"

# |tau_i| within this fraction of the bound counts as "at the bound".
AT_BOUND_TOLERANCE = 1e-6
# "On the legs": farther than this from the leg's start and end (twice the paper's rho_s).
LEG_END_MARGIN_M = 6.0


def cross_track_errors(positions, leg_start, leg_end):
    """Distance of each position from the straight line through its active leg.

    Parameters
    ----------
    positions, leg_start, leg_end : ndarray, shape (n, 3)
        Sample by sample, in one frame [m].

    Returns
    -------
    ndarray, shape (n,)
        |(p - a) - ((p - a) . e) e| with e the leg's unit direction [m]; |p - a| for a leg of zero length.
    """
    direction = leg_end - leg_start
    length = np.linalg.norm(direction, axis=1, keepdims=True)
    unit = np.divide(direction, length, out=np.zeros_like(direction), where=length > 0)
    offset = positions - leg_start
    along = np.sum(offset * unit, axis=1, keepdims=True)
    return np.linalg.norm(offset - along * unit, axis=1)


def on_the_legs(positions, leg_start, leg_end, margin):
    """Samples at least `margin` from both ends of their leg: cruising, not turning or starting."""
    return ((np.linalg.norm(positions - leg_start, axis=1) >= margin)
            & (np.linalg.norm(positions - leg_end, axis=1) >= margin))


def _rms_norm(tau):
    """RMS over samples of |tau| (all six axes), or None without samples."""
    return float(np.sqrt(np.mean(np.sum(tau ** 2, axis=1)))) if len(tau) else None


def _percentiles_ms(seconds):
    if len(seconds) == 0:
        return {"p50": None, "p99": None, "max": None}
    ms = 1e3 * np.asarray(seconds)
    return {"p50": float(np.percentile(ms, 50)), "p99": float(np.percentile(ms, 99)),
            "max": float(np.max(ms))}


def compute_metrics(*, time, eta, nu, tau, leg_start, leg_end, waypoints, reached, complete,
                    input_bound, sample_time, solve_time, status):
    """The metrics of DESIGN section 9 as a JSON-ready dict.

    Parameters
    ----------
    time : ndarray, shape (K+1,)
        Sample times t_0..t_K [s].
    eta, nu : ndarray, shape (K+1, 6)
        Pose (positions [m], ZYX angles [rad]) and body velocity (FRD [m/s], [rad/s]) per sample.
    tau : ndarray, shape (K, 6)
        Applied generalised force per sample [N, N m].
    leg_start, leg_end : ndarray, shape (K+1, 3)
        The active leg per sample, in the frame of the positions [m].
    waypoints : ndarray, shape (m, 3)
        The mission, same frame [m].
    reached : list of (int, float)
        (waypoint index, time [s]) in the order reached.
    input_bound : array_like, shape (6,)
        |tau_i| bound [N, N m].
    sample_time : float
        Ts [s]; energy is sum |nu_i tau_i| Ts, in Wh.
    solve_time : array_like, shape (K,)
        MPC step wall times [s]; `status` holds the solver's status per step.
    """
    positions = eta[:, :3]
    reach_times = dict(reached)
    closest = [float(np.min(np.linalg.norm(positions - wp, axis=1))) for wp in waypoints]
    cross_track = cross_track_errors(positions, leg_start, leg_end)
    roll_deg = np.degrees(eta[:, 3])
    tau = np.asarray(tau).reshape(-1, 6)
    at_bound = np.any(np.abs(tau) >= np.asarray(input_bound) * (1.0 - AT_BOUND_TOLERANCE), axis=1)
    controlled_nu = nu[:len(tau)]
    cruising = on_the_legs(positions, leg_start, leg_end, LEG_END_MARGIN_M)
    last = len(waypoints) - 1
    return {
        "waypoints_reached": len(reach_times),
        "waypoints_total": len(waypoints),
        "closest_approach_m": closest,
        "time_to_destination_s": float(reach_times[last]) if complete and last in reach_times else None,
        "cross_track_rms_m": float(np.sqrt(np.mean(cross_track ** 2))),
        "cross_track_max_m": float(np.max(cross_track)),
        "surge_mean_mps": float(np.mean(nu[:, 0])),
        "surge_std_mps": float(np.std(nu[:, 0])),
        "roll_mean_deg": float(np.mean(roll_deg)),
        "roll_max_abs_deg": float(np.max(np.abs(roll_deg))),
        "tau_max_abs": (np.max(np.abs(tau), axis=0) if len(tau) else np.zeros(6)).tolist(),
        "tau_at_bound_samples": int(np.sum(at_bound)),
        "solve_time_ms": _percentiles_ms(solve_time),
        "solver_status_counts": dict(Counter(status)),
        "energy_wh": float(np.sum(np.abs(controlled_nu * tau)) * sample_time / 3600.0),
        "control_effort": float(np.sum(np.abs(np.diff(tau, axis=0)))) if len(tau) > 1 else 0.0,
        "surge_mean_on_legs_mps": float(np.mean(nu[cruising, 0])) if np.any(cruising) else None,
        "surge_std_on_legs_mps": float(np.std(nu[cruising, 0])) if np.any(cruising) else None,
        # The paper: inputs "minimal except during orientation changes", made measurable.
        "tau_rms_on_legs": _rms_norm(tau[cruising[:len(tau)]]),
        "tau_rms_at_turns": _rms_norm(tau[~cruising[:len(tau)]]),
        "mission_complete": bool(complete),
        "simulated_time_s": float(time[-1]),
    }


# NEES of position, velocity and attitude: chi-square with this many degrees of freedom when consistent.
NAVIGATION_NEES_DOF = 9


def navigation_metrics(rows, refused, refusal):
    """How the navigation filter did against the true state.

    The run's mean NEES of position, velocity and attitude (chi-square with 9 degrees of freedom for a
    filter whose covariance means what it says: about 9), the share of samples and axes whose position
    error is within 2 of its sigmas (about 0.95 when consistent), the largest such error, the estimate's
    largest age [samples], and the measurements refused as older than the filter's buffer.

    Parameters
    ----------
    rows : list of (int, float, ndarray)
        Per state row: the sample the estimate is of, its NEES, its position error per NED axis in sigmas.
    refused : int
    refusal : str or None
    """
    taken_at = np.array([row[0] for row in rows])
    nees = np.array([row[1] for row in rows])
    sigmas = np.array([row[2] for row in rows])
    return {"nees_mean": float(np.mean(nees)), "nees_dof": NAVIGATION_NEES_DOF,
            "position_within_2_sigma": float(np.mean(sigmas <= 2.0)),
            "position_error_max_sigma": float(np.max(sigmas)),
            "estimate_age_max_samples": int(np.max(np.arange(len(rows)) - taken_at)),
            "refused_measurements": int(refused), "first_refusal": refusal}


def thruster_metrics(thrust, limits, allocation_clipped, planned_without=None):
    """How hard a thruster vehicle's thrusters worked, and how often a force command was clipped.

    Parameters
    ----------
    thrust : ndarray, shape (K, n)
        The thrusts delivered per input row [N].
    limits : tuple of 2 ndarray, shape (n,)
        Each thruster's reverse (<= 0) and forward (>= 0) limit [N].
    allocation_clipped : int
        The samples whose generalised-force command had a thrust clipped in its allocation B^+ tau.
    planned_without : list of (int, float), optional
        controller.thruster_telemetry: each stopped thruster the MPC learnt of from the thrusters' report, and the
        time of the first sample it planned without it [s]; None when the report is not read.

    Returns
    -------
    dict
        `largest_share_of_limit`: the largest thrust over its own limit in its direction (1: at the
        limit; never above); `samples_at_limit`: the input rows with some thruster within 1e-9 of a
        limit; `allocation_clipped_samples`; with the thrusters' report, `stops_detected` (how many thrusters
        the MPC planned without) and `first_stop_detected_s` (when it first did; None if none stopped).
    """
    reverse, forward = limits
    share = np.where(thrust >= 0.0, np.divide(thrust, forward, out=np.zeros_like(thrust), where=forward > 0.0),
                     np.divide(thrust, reverse, out=np.zeros_like(thrust), where=reverse < 0.0))
    at_limit = (thrust >= forward - 1e-9) | (thrust <= reverse + 1e-9)
    metrics = {"count": int(thrust.shape[1]), "largest_share_of_limit": float(np.max(share)),
               "samples_at_limit": int(np.sum(np.any(at_limit, axis=1))),
               "allocation_clipped_samples": int(allocation_clipped)}
    if planned_without is not None:     # only then: the rows of runs without the report keep their columns
        metrics["stops_detected"] = len(planned_without)
        metrics["first_stop_detected_s"] = min((t for _, t in planned_without), default=None)
    return metrics


def metrics_from_log(log):
    """Metrics of a RunLog of the plain loop (positions in NED, as the log keeps them)."""
    series = log.arrays()
    metrics = compute_metrics(
        time=series["time"], eta=series["eta"], nu=series["nu"], tau=series["tau"],
        leg_start=series["leg_start"], leg_end=series["leg_end"], waypoints=log.waypoints_ned,
        reached=log.reached, complete=log.complete, input_bound=log.input_bound,
        sample_time=log.sample_time, solve_time=series["solve_time"], status=log.status)
    if log.navigation:
        metrics["navigation"] = navigation_metrics(log.navigation, log.navigation_refused, log.navigation_refusal)
    if log.thrust:
        metrics["thrusters"] = thruster_metrics(np.asarray(log.thrust), log.thrust_limits, log.allocation_clipped,
                                                log.thrusters_planned_without)
    metrics["faults"] = log.faults.as_dict()
    # Not a metric: what was retuned while it flew (a run with changes is not its preset as it is).
    metrics["parameter_changes"] = [change.as_dict() for change in log.parameter_changes]
    metrics["wall_time_s"] = log.wall_time
    metrics["real_time_factor"] = metrics["simulated_time_s"] / log.wall_time if log.wall_time > 0 else None
    metrics["environment"] = log.environment   # not a metric: what a replay must match to match bit for bit
    return metrics


def failure_reason(log, mission):
    """Why a run did not complete, in words, or None if it did."""
    if log.complete:
        return None
    if log.fault:
        return log.fault
    if not log.active:
        return "no sample recorded"
    active = log.active[-1]
    distance = float(np.linalg.norm(log.eta[-1][:3] - log.waypoints_ned[active]))
    return (f"t_max reached at {log.time[-1]:.1f} s with waypoint {mission.waypoints[active].name} "
            f"active, {distance:.1f} m away")
