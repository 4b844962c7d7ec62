"""Actuators that deliver less than the controller asks: a weaker bound, a lag, a failed axis.

`plant.actuators.*`, applied to each commanded generalised force before the plant integrates
it (and held over the sample like every input):

  * bound: each axis saturates at bound_scale_i times the controller's assumed ``|tau_i|`` bound;
  * lag: a first-order response tau' = (tau_cmd - tau) / T_i per axis, discretised exactly over
    one sample, tau_k = a tau_{k-1} + (1 - a) tau_cmd,k with a = exp(-Ts / T_i) (T_i = 0: none);
  * failure: from `failure_time_s` on, the axis `failed_axis` (0..5: X Y Z K M N) delivers zero.

At the neutral values (scales 1, no lag, failed_axis -1) the command passes through unchanged,
so every trajectory stays what it was.

A vehicle with thrusters (`vehicle.actuators.kind: thrusters`, auv_msgs_py.core.actuators) has
`Thrusters` instead: the command is a thrust per thruster, each saturated to its own limits and
lagged by its own time constant in the same exact discretisation, and the force is tau = B u of
the thrusts delivered. Its faults are per thruster, not per axis: each thruster delivers 1 - l_i of
its thrust (`thruster_loss_max`: l_i drawn uniformly in [0, thruster_loss_max] by
`thruster_loss_seed`), and from `failure_time_s` on the thruster `failed_thruster` delivers zero;
the controller knows of neither.
"""

import math
from dataclasses import dataclass

import numpy as np

from auv_msgs_py.core.params import Section

AXES = ("X", "Y", "Z", "K", "M", "N")
# The per-thruster losses' own random stream (the navigation sensors have 1-4, the launch error 5).
THRUSTER_LOSS_STREAM = 6


@dataclass(frozen=True)
class ActuatorParameters:
    """`plant.actuators.*`: the actuators' bound, lag and failure (module docstring).

    Attributes
    ----------
    bound_scale : tuple of 6 float
        The share of the controller's input bound each axis delivers at most [-].
    time_constant : tuple of 6 float
        The first-order lag T_i per axis [s]; 0: none.
    failed_axis : int
        -1: none; 0..5: X Y Z K M N.
    failure_time : float
        Sim time from which the failed axis (or thruster) delivers zero [s].
    thruster_loss_max : float
        With thrusters: the largest share of its thrust a thruster loses [-] (0: none).
    thruster_loss_seed : int
        The seed of the per-thruster losses.
    failed_thruster : int
        With thrusters: -1 none; else the thruster (0-based) that fails at `failure_time`.

    Examples
    --------
    >>> ActuatorParameters().neutral, ActuatorParameters(failed_axis=5).neutral
    (True, False)
    """

    bound_scale: tuple = (1.0,) * 6     # of the controller's input bound [-]
    time_constant: tuple = (0.0,) * 6   # first-order lag T_i [s]; 0: none
    failed_axis: int = -1               # -1: none; 0..5: X Y Z K M N
    failure_time: float = 0.0           # sim time from which the failed axis delivers zero [s]
    thruster_loss_max: float = 0.0      # with thrusters: the largest share of thrust lost [-]
    thruster_loss_seed: int = 1
    failed_thruster: int = -1           # with thrusters: -1 none; else the one that fails at failure_time

    @classmethod
    def from_section(cls, section: Section):
        """Read `plant.actuators.*` (bound_scale, time_constant_s [s], failed_axis, failure_time_s [s]).

        Parameters
        ----------
        section : Section
            The `plant.actuators` section of a parameter file.

        Returns
        -------
        ActuatorParameters
        """
        params = cls(bound_scale=tuple(section.vector("bound_scale")),
                     time_constant=tuple(section.vector("time_constant_s")),
                     failed_axis=section.integer("failed_axis"), failure_time=section.number("failure_time_s"),
                     thruster_loss_max=section.number("thruster_loss_max"),
                     thruster_loss_seed=section.integer("thruster_loss_seed"),
                     failed_thruster=section.integer("failed_thruster"))
        section.finish()
        return params

    @property
    def neutral(self):
        """No fault of any kind: every command passes as it is."""
        return self.axes_neutral and self.thrusters_neutral

    @property
    def axes_neutral(self):
        """No per-axis fault (bound, lag, failed axis): what a generalised-force box can have."""
        return (self.bound_scale, self.time_constant, self.failed_axis) == (
            ActuatorParameters.bound_scale, ActuatorParameters.time_constant, ActuatorParameters.failed_axis)

    @property
    def thrusters_neutral(self):
        """No per-thruster fault (loss, failed thruster): what a thruster vehicle can have."""
        return self.thruster_loss_max == 0.0 and self.failed_thruster < 0


class Actuators:
    """The force the actuators deliver over each sample, for the command of that sample.

    Parameters
    ----------
    params : ActuatorParameters
        Bound scales, lags and failure.
    input_bound : array_like, shape (6,)
        The controller's input bound, FRD [N, N m].
    sample_time : float
        Ts [s]: the lag advances by a = exp(-Ts / T_i) per sample.

    Attributes
    ----------
    bound : ndarray, shape (6,)
        The delivered bound, bound_scale times input_bound, FRD [N, N m].

    Examples
    --------
    >>> command, bound = np.array([2500.0, 100.0, 0.0, 0.0, 0.0, 0.0]), np.full(6, 2000.0)
    >>> Actuators(ActuatorParameters(), bound, sample_time=0.1).deliver(command, time=0.0) is command   # neutral
    True
    >>> weak = Actuators(ActuatorParameters(bound_scale=(0.5,) * 6), bound, sample_time=0.1)
    >>> weak.deliver(command, time=0.0).tolist()              # at most half the controller's bound
    [1000.0, 100.0, 0.0, 0.0, 0.0, 0.0]
    >>> slow = Actuators(ActuatorParameters(time_constant=(1.0,) * 6), bound, sample_time=0.1)
    >>> [round(float(slow.deliver(command, t)[1]), 2) for t in (0.0, 0.1, 0.2)]   # 100 (1 - exp(-(k + 1) Ts / T))
    [9.52, 18.13, 25.92]
    >>> failed = Actuators(ActuatorParameters(failed_axis=0, failure_time=10.0), bound, sample_time=0.1)
    >>> float(failed.deliver(command, 9.9)[0]), float(failed.deliver(command, 10.0)[0])
    (2000.0, 0.0)
    """

    def __init__(self, params: ActuatorParameters, input_bound, sample_time):
        self.params = params
        self._neutral = params.axes_neutral
        self.bound = np.asarray(params.bound_scale) * np.asarray(input_bound, dtype=float)
        self._keep = np.array([math.exp(-sample_time / t) if t > 0.0 else 0.0 for t in params.time_constant])
        self._delivered = np.zeros(6)

    def deliver(self, command, time):
        """The delivered tau (FRD [N, N m]) for `command` at sim time `time` [s].

        Parameters
        ----------
        command : array_like, shape (6,)
            The commanded generalised force, FRD [N, N m].
        time : float
            Sim time of the sample [s] (the failure applies from failure_time on, less 1e-9 s).

        Returns
        -------
        ndarray, shape (6,)
            The delivered force, FRD [N, N m]: the command clipped to `bound`, through the lag, the
            failed axis zero. At neutral parameters, `command` itself, unclipped (the plant clips it).
        """
        if self._neutral:
            return command
        target = np.clip(command, -self.bound, self.bound)
        self._delivered = self._keep * self._delivered + (1.0 - self._keep) * target
        if self.params.failed_axis >= 0 and time >= self.params.failure_time - 1e-9:
            self._delivered[self.params.failed_axis] = 0.0
        return self._delivered.copy()


class Thrusters:
    """The thrusts a thruster vehicle's thrusters deliver over each sample, and the force they make.

    Each commanded thrust is clipped to its thruster's [reverse_i, forward_i], then follows with the
    first-order lag of its time constant T_i as `Actuators` lags an axis (module docstring: u_k = a
    u_{k-1} + (1 - a) u_cmd,k, a = exp(-Ts / T_i); T_i = 0: none), and the sample's generalised force
    is tau = B u_k (Fossen 2021, Sec. 11.2), held over the sample.

    Parameters
    ----------
    layout : ThrusterLayout
        The thrusters, their limits and time constants, and B.
    sample_time : float
        Ts [s].
    faults : ActuatorParameters, optional
        Its per-thruster losses and failure (module docstring); None: none.

    Attributes
    ----------
    allocation : ndarray, shape (6, n)
        B [N/N, N m/N].
    efficiency : ndarray, shape (n,)
        1 - l_i, the share of its thrust each thruster delivers [-].

    Examples
    --------
    >>> from auv_msgs_py.core.actuators import Thruster, ThrusterLayout
    >>> pair = ThrusterLayout((Thruster((0.0, 0.2, 0.0), (1.0, 0.0, 0.0), 50.0, -40.0, 1.0),
    ...                        Thruster((0.0, -0.2, 0.0), (1.0, 0.0, 0.0), 50.0, -40.0, 0.0)), "XN")
    >>> thrusters = Thrusters(pair, sample_time=0.1)
    >>> thrusters.deliver(np.array([80.0, -80.0])).round(2).tolist()   # clipped to 50 and -40; the first lags
    [4.76, -40.0]
    >>> thrust = thrusters.deliver(np.array([80.0, -80.0]))            # 50 (1 - exp(-2 Ts / T)), -40
    >>> (thrusters.force(thrust).round(2) + 0.0).tolist()             # X = sum, N = -0.2 u_1 + 0.2 u_2
    [-30.94, 0.0, 0.0, 0.0, 0.0, -9.81]
    """

    def __init__(self, layout, sample_time, faults=None):
        self.layout = layout
        self.allocation = layout.allocation_matrix()
        self._keep = np.array([math.exp(-sample_time / thruster.time_constant) if thruster.time_constant > 0.0
                               else 0.0 for thruster in layout.thrusters])
        self._delivered = np.zeros(len(layout.thrusters))
        self._faults = None if faults is None or faults.thrusters_neutral else faults
        count = len(layout.thrusters)
        self.efficiency = np.ones(count)
        if self._faults is not None:
            rng = np.random.default_rng([THRUSTER_LOSS_STREAM, faults.thruster_loss_seed])
            self.efficiency = 1.0 - rng.uniform(0.0, faults.thruster_loss_max, count)

    def deliver(self, command, time=0.0):
        """The thrusts delivered over this sample [N] (n,) for the commanded ones `command` [N] (n,) at sim
        time `time` [s]: each clipped and lagged, then its share `efficiency`, the failed one zero."""
        target = self.layout.saturate(np.asarray(command, dtype=float))
        self._delivered = self._keep * self._delivered + (1.0 - self._keep) * target
        if self._faults is None:
            return self._delivered.copy()
        delivered = self.efficiency * self._delivered
        if self._faults.failed_thruster >= 0 and time >= self._faults.failure_time - 1e-9:
            delivered[self._faults.failed_thruster] = 0.0
        return delivered

    def force(self, thrust):
        """tau = B u, FRD [N, N m] (6,), of the thrusts `thrust` [N] (n,)."""
        return self.allocation @ thrust
