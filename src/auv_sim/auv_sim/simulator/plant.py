"""The simulated vehicle: Fossen's 6-DoF model integrated with fixed-step RK4.

The control input and the wave force are held over each control sample (zero-order
hold); inside it the state is advanced in `substeps` RK4 steps. The vehicle is
stiff (light roll axis coupled to sway and heave), so the integration step is chosen
by a convergence check (docs/replication.md), not by habit. The actuators saturate at
the input bound: what is applied is the clipped command, and the plant says so.
Sensors faster than the control sample read the state where it exists, at the end of each
RK4 step: with `record_substeps` the plant keeps, for the last sample, the state and the
body's acceleration after each step (`SubstepStates`), without changing a bit of the integration.
"""

import math
from dataclasses import dataclass

import numpy as np

from auv_msgs_py.core.compiled_integration import COMPILED
from auv_msgs_py.core.frames import launch_eta, rotation_zyx, wrap_angle, wrap_float
from auv_msgs_py.core.params import ConfigError, Section
from auv_msgs_py.core.vehicle import Vehicle, integrate_sample
from auv_sim.simulator.actuators import ActuatorParameters
from auv_sim.simulator.current import CurrentParameters
from auv_sim.simulator.model_error import ModelError


class PlantDiverged(RuntimeError):
    """The integration produced a non-finite state (integration step too large for the model)."""


class Plant:
    """State eta (NED) and nu (FRD) of one vehicle, advanced one control sample at a time.

    Parameters
    ----------
    vehicle : Vehicle
        The plant's vehicle (with any model error applied).
    sample_time : float
        Ts, the control sample [s].
    integration_step : float
        The RK4 step h [s]; it must divide Ts into a whole number of steps.
    input_bound : array_like, shape (6,)
        The actuators' bound, ``|tau_i| <= input_bound_i``, FRD [N, N m].
    eta0 : array_like, shape (6,), optional
        Initial pose, NED position [m] and ZYX angles [rad]; None: zeros.
    nu0 : array_like, shape (6,), optional
        Initial body velocity, FRD [m/s, rad/s]; None: zeros.
    record_substeps : bool, optional
        Keep the state at the end of each RK4 step of the last sample in `substep_states` (for the
        navigation sensors); the integration is the same either way.

    Attributes
    ----------
    eta : ndarray, shape (6,)
        Pose, NED position [m] and ZYX angles [rad] (phi and psi wrapped to [-pi, pi)).
    nu : ndarray, shape (6,)
        Body velocity over ground, FRD [m/s, rad/s].
    time : float
        Sim time, the step count times Ts [s].
    substeps : int
        RK4 steps per sample, Ts / h.
    substep_states : SubstepStates or None
        With `record_substeps`, the state after each RK4 step of the last sample; else None.

    Raises
    ------
    ValueError
        When the integration step is negative or does not divide Ts into a whole number of steps (a
        step of exactly 0 raises ZeroDivisionError, from Ts / h before that check).
    """

    def __init__(self, vehicle: Vehicle, sample_time, integration_step, input_bound,
                 eta0=None, nu0=None, record_substeps=False):
        substeps = sample_time / integration_step if integration_step > 0.0 else 0.0
        if integration_step <= 0.0 or abs(substeps - round(substeps)) > 1e-9 or round(substeps) < 1:
            raise ValueError(
                f"plant.integration_step_s: {integration_step} must divide sample_time_s "
                f"{sample_time} into a whole number of steps")
        self.vehicle = vehicle
        self.sample_time = sample_time
        self.substeps = int(round(substeps))
        self.input_bound = input_bound
        self.eta = np.zeros(6) if eta0 is None else np.array(eta0, dtype=float)
        self.nu = np.zeros(6) if nu0 is None else np.array(nu0, dtype=float)
        self.time = 0.0
        self._step_count = 0
        self.record_substeps = record_substeps
        self.substep_states = None
        if vehicle.fast_path:
            COMPILED.prepare()      # the RK4's machine code loaded now, not in the first sample

    @property
    def input_bound(self):
        """The actuators' bound, FRD [N, N m], shape (6,)."""
        return self._input_bound

    @input_bound.setter
    def input_bound(self, bound):
        self._input_bound = np.asarray(bound, dtype=float)
        # saturate by np.maximum and np.minimum where np.clip's result is theirs: every bound above zero (two
        # floats that tie are then equal, of one sign; at a zero bound the sign of a zero result is np.clip's
        # loop's). The lower bound, -bound, kept for them; None where np.clip saturates.
        bounds = self._input_bound.tolist() if self._input_bound.ndim == 1 else []
        self._lower_bound = -self._input_bound if bounds and all(value > 0.0 for value in bounds) else None

    def saturate(self, tau):
        """The input the actuators can deliver: each axis clipped to the bound.

        Parameters
        ----------
        tau : array_like, shape (6,)
            Commanded generalised force, FRD [N, N m].

        Returns
        -------
        ndarray, shape (6,)
            tau clipped to +-input_bound, FRD [N, N m].
        """
        tau = np.asarray(tau, dtype=float)
        if self._lower_bound is None or tau.shape != self._input_bound.shape:
            return np.clip(tau, -self._input_bound, self._input_bound)
        saturated = np.maximum(tau, self._lower_bound)
        return np.minimum(saturated, self._input_bound, out=saturated)

    def step(self, tau, disturbance=None, current=None):
        """Advance one control sample under tau (clipped) plus a disturbance; returns applied tau.

        Parameters
        ----------
        tau : array_like, shape (6,)
            Commanded generalised force, FRD [N, N m]; clipped to the input bound, held (ZOH).
        disturbance : array_like, shape (6,), optional
            Added force (the waves), FRD [N, N m], held over the sample.
        current : array_like, shape (3,), optional
            Ocean-current velocity in NED [m/s], held over the sample. The dynamics then run on
            the relative velocity nu_r = nu - [R^T v_c; 0] (Fossen 2021, Ch. 10): M nu_r' + C(nu_r)
            nu_r + D(nu_r) nu_r + g(eta) = tau, eta' = J(eta) nu_r + [v_c; 0]. None: still water,
            exactly the integration without a current.

        Returns
        -------
        ndarray, shape (6,)
            The applied tau, the command clipped to the bound, FRD [N, N m] (the disturbance not
            included).

        Raises
        ------
        PlantDiverged
            When the state after the sample is not finite; the message says whether an indefinite M
            (`vehicle.added_mass_sign: authors_code`) or the integration step is to blame.
        """
        applied = self.saturate(np.asarray(tau, dtype=float))
        force = applied if disturbance is None else applied + disturbance
        h = self.sample_time / self.substeps
        state = np.concatenate([self.eta, self.nu])
        if current is not None:
            current = np.asarray(current, dtype=float)
            state[6:9] -= rotation_zyx(*self.eta[3:6]).T @ current        # nu_r = nu - nu_c
        trace = [] if self.record_substeps else None
        self.substep_states = None
        start = state
        state = integrate_sample(self.vehicle, state, force, h, self.substeps, trace)
        values = state.tolist()
        if not all(map(math.isfinite, values)):     # before the current's terms: rotation_zyx(inf) raises
            if not self.vehicle.smallest_mass_eigenvalue > 0.0:
                raise PlantDiverged(
                    f"plant state not finite after t = {self.time:.2f} s: M = M_RB + M_A is indefinite "
                    f"(smallest eigenvalue {self.vehicle.smallest_mass_eigenvalue:.4g}, "
                    "vehicle.added_mass_sign: authors_code), so the dynamics have unstable modes")
            raise PlantDiverged(
                f"plant state not finite after t = {self.time:.2f} s: the integration step "
                f"{h} s is too large for this vehicle (see the convergence check in docs/replication.md)")
        if current is not None:
            # The constant term v_c of eta' integrates exactly to v_c Ts (the derivative does not
            # depend on position); the ground velocity is nu_r + nu_c at the sample's end attitude.
            state[:3] += current * self.sample_time
            state[6:9] += rotation_zyx(*state[3:6]).T @ current
        state[3] = wrap_float(values[3])      # phi and psi: the current's terms leave the angles as they are
        state[5] = wrap_float(values[5])
        if trace is not None:
            self.substep_states = SubstepStates.from_trace(trace, self.sample_time, current, start)
        self.eta, self.nu = state[:6], state[6:]
        self._step_count += 1
        # Time from the step count, not by accumulation: the same stamps in every run.
        self.time = self._step_count * self.sample_time
        return applied

    def overwrite_velocity(self, nu):
        """Set the velocity state to nu (FRD): the authors' simulation, not physics.

        `MM_MPC_Conf.m` (ijimoh200/MPC-for-6DoF-AUVs, Chapter7) replaces the vehicle's velocity
        with the controller's commanded velocity at the top of every sample (`x(:,k) =
        awgn([x(1:6,k); u_],100)`); the plain loop does it with `sil.velocity_feedback: commanded`.

        Parameters
        ----------
        nu : array_like, shape (6,)
            The new body velocity, FRD [m/s, rad/s].
        """
        self.nu = np.array(nu, dtype=float)

    def mechanical_energy(self):
        """Kinetic plus potential energy of the state (Vehicle.kinetic_energy, potential_energy).

        Returns
        -------
        float
            T(nu) + V(eta) [J], V defined up to a constant; nu is the velocity over ground.
        """
        return self.vehicle.kinetic_energy(self.nu) + self.vehicle.potential_energy(self.eta)


@dataclass(frozen=True)
class SubstepStates:
    """The true motion at the end of each RK4 step of one sample: what a sensor faster than Ts reads.

    Row j (0 to substeps - 1) is the state at t_k + (j + 1) h, the last row the sample's end state.

    Attributes
    ----------
    eta : ndarray, shape (substeps, 6)
        Pose, NED position [m] and ZYX angles [rad] (phi and psi wrapped to [-pi, pi)).
    nu : ndarray, shape (substeps, 6)
        Body velocity over ground, FRD [m/s, rad/s].
    acceleration : ndarray, shape (substeps, 3)
        The body origin's acceleration in the (flat, non-rotating) NED frame, resolved in FRD,
        a^b = R^T d/dt(R v) = v_dot + omega x v [m/s^2], with the derivative the sample's force gives
        at the step's end (the left limit where the force steps at a sample boundary). In a current
        (constant over the sample, irrotational) it is v_r_dot + omega x v_r of the velocity relative
        to the water, v = v_r + R^T v_c (Fossen 2021, Ch. 10): R v = R v_r + v_c, whose derivative
        loses v_c.
    mean_acceleration : ndarray, shape (substeps, 3)
        a^b's mean over each step, what an integrating IMU's velocity increment over it measures:
        the integrated velocity's change over the step divided by h (exact to the integration) plus
        the trapezoid of omega x v over it [m/s^2]. Unlike `acceleration`, it holds the force's step
        at a sample boundary where it happened.
    mean_down : ndarray, shape (substeps, 3)
        The down axis (NED's z) in the body, R^T e_z, averaged over each step by the trapezoid: the
        mean gravity in the body is g times it.
    mean_rate : ndarray, shape (substeps, 3)
        The body rate's mean over each step, by the trapezoid [rad/s].
    """

    eta: np.ndarray
    nu: np.ndarray
    acceleration: np.ndarray
    mean_acceleration: np.ndarray = None
    mean_down: np.ndarray = None
    mean_rate: np.ndarray = None

    @classmethod
    def from_trace(cls, trace, sample_time, current, start):
        """The rows of a sample's (state, derivative) pairs, one per RK4 step (vehicle.integrate_sample).

        Inside the integration the velocity is relative to the water and the position lacks the
        current's drift; both are added back as the sample's end does (Plant.step), the drift
        v_c t over the time t from the sample's start.

        Parameters
        ----------
        trace : list of (state, derivative)
            After each step: [eta; nu_r] (12,) and its derivative [eta_dot; nu_r_dot] (12,).
        sample_time : float
            Ts [s].
        current : ndarray, shape (3,) or None
            The current's velocity over the sample, NED [m/s].
        start : ndarray, shape (12,)
            The state the integration started from, [eta; nu_r] (the step before the first).

        Returns
        -------
        SubstepStates
        """
        states = np.array([x for x, _ in trace], dtype=float)
        derivatives = np.array([d for _, d in trace], dtype=float)
        linear, angular = states[:, 6:9], states[:, 9:12]
        acceleration = derivatives[:, 6:9] + np.cross(angular, linear)
        # Each step's means, from the states at its two ends (the first step's start is `start`).
        ends = np.vstack([np.asarray(start, dtype=float), states])
        turning = np.cross(ends[:, 9:12], ends[:, 6:9])
        mean_acceleration = (np.diff(ends[:, 6:9], axis=0) * (len(trace) / sample_time)
                             + 0.5 * (turning[:-1] + turning[1:]))
        phi, theta = ends[:, 3], ends[:, 4]
        down = np.column_stack([-np.sin(theta), np.cos(theta) * np.sin(phi), np.cos(theta) * np.cos(phi)])
        mean_down = 0.5 * (down[:-1] + down[1:])
        mean_rate = 0.5 * (ends[:-1, 9:12] + ends[1:, 9:12])
        if current is not None:
            count = len(trace)
            for j, row in enumerate(states):
                row[:3] += current * (sample_time * ((j + 1) / count))     # at the end: exactly Ts
                row[6:9] += rotation_zyx(*row[3:6]).T @ current
        states[:, 3] = wrap_angle(states[:, 3])
        states[:, 5] = wrap_angle(states[:, 5])
        return cls(states[:, :6], states[:, 6:], acceleration, mean_acceleration, mean_down, mean_rate)


@dataclass(frozen=True)
class PlantSetup:
    """What `plant.*` says: the integration, the start, and how the plant differs from the model.

    Attributes
    ----------
    integration_step : float
        RK4 step [s], dividing Ts.
    initial_eta : ndarray, shape (6,)
        Start pose, NED [m] and ZYX angles [rad].
    model_error : ModelError
        The plant's vehicle against the nominal one.
    actuators : ActuatorParameters
        What the actuators deliver of each command.
    current : CurrentParameters
        The ocean current the plant flies in.
    """

    integration_step: float         # RK4 step [s], dividing Ts
    initial_eta: np.ndarray         # start pose, NED [m] and ZYX angles [rad]
    model_error: ModelError         # the plant's vehicle against the nominal one
    actuators: ActuatorParameters   # what the actuators deliver of each command
    current: CurrentParameters      # the ocean current the plant flies in


def read_plant(section: Section, sample_time):
    """PlantSetup from `plant.*`.

    Parameters
    ----------
    section : Section
        The `plant` section of a parameter file: integration_step_s, initial_position_m (map ENU [m]),
        initial_yaw_deg (ENU heading [deg], level attitude), model_error, actuators, current.
    sample_time : float
        Ts [s].

    Returns
    -------
    PlantSetup
        The start converted to NED eta.

    Raises
    ------
    ConfigError
        When integration_step_s does not divide Ts into a whole number of steps, or a key is missing
        or unknown.
    """
    model_error = ModelError.from_section(section.section("model_error"))
    actuators = ActuatorParameters.from_section(section.section("actuators"))
    current = CurrentParameters.from_section(section.section("current"))
    integration_step = section.number("integration_step_s")
    substeps = sample_time / integration_step
    if abs(substeps - round(substeps)) > 1e-9:
        raise ConfigError(f"plant.integration_step_s: {integration_step} must divide "
                          f"sample_time_s = {sample_time} into a whole number of steps")
    start = launch_eta(section.vector("initial_position_m"), section.number("initial_yaw_deg"))
    section.finish()
    return PlantSetup(integration_step, start, model_error, actuators, current)
