"""Which controller flies the LOS reference: the paper's minimax MPC, or the PID baseline, and
what its feedforward cancels.

`controller.type` chooses (`mpc` by default, so every existing result is unchanged); the plain
loop, the MPC node and the campaigns read the controller's parameters with `read_controller` and
build it with `build_controller`, so all fly the same one. Either answers solve(eta, nu, y_ref)
with an object carrying tau, status, iterations, solve_time, fallback, restarted and
worst_case_cost.

Both cancel the model's chi(eta, nu) = C(nu) nu + D(nu) nu + g(eta) in their feedforward.
Two switches change what is cancelled, each off by default (the controller is then the plain
one, the same object and the same numbers):

  * `controller.observer.enabled`: chi - d_hat, d_hat the lumped force a disturbance observer
    estimates (auv_mpc.core.observer): what the plant does beyond the model is cancelled too;
  * `controller.oracle`: the controller is given the true plant, its vehicle model with the
    plant's model error applied (by the caller, who builds it with that vehicle) and chi at the
    velocity relative to the true current, nu_r = nu - [R(Theta)^T v_c; 0] (Fossen 2021,
    Ch. 10), so that a campaign can tell "no controller on this model could" from "this
    controller did not". It leaves out the current's term M d/dt(R^T v_c) while the vehicle
    turns (nu_r' differs from nu' by it), and it knows neither the waves nor the actuators:
    a bound on what model knowledge buys, not on what any controller could do.

`controller.latency.enabled` (off by default) makes either controller plan from the state
predicted to the present from each measurement's stamp (auv_mpc.core.latency), its feedforward
corrected as above: present(eta, nu, measured_at, now) gives that state, then solve plans from it.
"""

from dataclasses import dataclass, field

import numpy as np

from auv_mpc.core.latency import LatencyAwareController, LatencyParameters, StatePredictor
from auv_mpc.core.minimax import MinimaxMpc, MpcParameters
from auv_mpc.core.observer import DisturbanceObserver, ObserverParameters
from auv_mpc.core.pid import PidAutopilot, PidParameters
from auv_mpc.core.thruster_faults import unmade_force
from auv_msgs_py.core.frames import rotation_zyx
from auv_msgs_py.core.params import ConfigError, Section, read_timing
from auv_msgs_py.core.tuning import Tuning
from auv_msgs_py.core.vehicle import Vehicle, VehicleParameters

# The sections a controller's Tuning holds: what MpcParameters and ControllerChoice read.
TUNED_SECTIONS = ("mpc", "controller")


@dataclass(frozen=True)
class ControllerChoice:
    """`controller.*`: which controller, and what its feedforward cancels (module docstring).

    Attributes
    ----------
    kind : str
        "mpc" or "pid".
    pid : PidParameters
        The PID's gains (read and checked even when unused).
    observer : ObserverParameters
        The disturbance observer's switch, bandwidths [rad/s] and delay [samples].
    oracle : bool
        Given the true plant (model error, current): plain loop only.
    latency : LatencyParameters
        Plan from the state predicted to the present (auv_mpc.core.latency).
    thruster_telemetry : bool
        The MPC in thruster space plans without a thruster that reports it stopped
        (auv_mpc.core.thruster_faults).
    """

    kind: str                   # "mpc" or "pid"
    pid: PidParameters
    observer: ObserverParameters = field(default_factory=ObserverParameters)
    oracle: bool = False        # given the true plant (model error, current): plain loop only
    latency: LatencyParameters = field(default_factory=LatencyParameters)   # controller.latency.*
    thruster_telemetry: bool = False    # controller.thruster_telemetry: plan without a stopped thruster

    @classmethod
    def from_section(cls, section: Section, sample_time, input_bound, odometry_delay=None):
        """Read `controller.*` (the PID's gains and the observer's are read and checked even when
        unused); `odometry_delay`: sensors.odometry.delay_samples, where the caller knows it.

        Parameters
        ----------
        section : Section
            The `controller` section of a parameter file.
        sample_time : float
            Ts of the control loop [s].
        input_bound : array_like, shape (6,)
            The vehicle's input bound, FRD [N, N m].
        odometry_delay : int, optional
            sensors.odometry.delay_samples [samples].

        Returns
        -------
        ControllerChoice

        Raises
        ------
        ConfigError
            For a missing or unknown key, or observer delay_samples -1 without `odometry_delay`.
        """
        latency = LatencyParameters.from_section(section.section("latency"), sample_time)
        choice = cls(kind=section.text("type"),
                     pid=PidParameters.from_section(section.section("pid"), sample_time, input_bound),
                     observer=ObserverParameters.from_section(section.section("observer"), odometry_delay,
                                                              stamped=latency.enabled),
                     oracle=section.flag("oracle"), latency=latency,
                     thruster_telemetry=section.flag("thruster_telemetry"))
        section.finish()
        return choice

    def check_vehicle(self, vehicle: VehicleParameters):
        """Refuse a choice the vehicle cannot take: the thrusters' report needs the MPC on thrusters.

        Parameters
        ----------
        vehicle : VehicleParameters
            The controller's model, whose `actuators` are its thrusters (None: a generalised-force box).

        Raises
        ------
        ConfigError
            Naming controller.thruster_telemetry, for it on the PID or on a vehicle with a generalised-force box.
        """
        if self.thruster_telemetry and (self.kind != "mpc" or vehicle.actuators is None):
            raise ConfigError("controller.thruster_telemetry: true needs the MPC (controller.type: mpc) on a vehicle "
                              "with thrusters (vehicle.actuators.kind: thrusters), which plans each thruster's thrust; "
                              f"this is controller.type: {self.kind} on a vehicle with "
                              f"{'a generalised-force box' if vehicle.actuators is None else 'thrusters'}")

    def build(self, vehicle: Vehicle, mpc: MpcParameters):
        """The controller object, for one vehicle model (the nominal one, or the oracle's true one).

        Parameters
        ----------
        vehicle : Vehicle
            The controller's model.
        mpc : MpcParameters
            The MPC's parameters; their sample_time is also the observer's Ts.

        Returns
        -------
        MinimaxMpc or PidAutopilot or CorrectedFeedforward or LatencyAwareController
            The plain controller when neither the observer, the oracle nor latency-aware control is
            on; a LatencyAwareController around it with `controller.latency.enabled`; otherwise a
            CorrectedFeedforward around it.
        """
        self.check_vehicle(vehicle.params)
        inner = MinimaxMpc(vehicle, mpc) if self.kind == "mpc" else PidAutopilot(vehicle, self.pid)
        if not (self.observer.enabled or self.oracle or self.latency.enabled):
            return inner
        observer = (DisturbanceObserver(vehicle.mass, self.observer.bandwidth, mpc.sample_time,
                                        self.observer.delay_samples) if self.observer.enabled else None)
        if self.latency.enabled:
            return LatencyAwareController(inner, observer, StatePredictor(vehicle, mpc.sample_time, self.latency))
        return CorrectedFeedforward(inner, observer)


class CorrectedFeedforward:
    """A controller whose feedforward is chi at the velocity relative to the current (when it is
    given one: the oracle), less the observer's estimate (when it has an observer).

    solve(eta, nu, y_ref, current_ned=None): as the plain controller's, `current_ned` the
    current's velocity in NED [m/s] (3,). `estimate` is the observer's newest d_hat (FRD [N, N m]),
    zeros without an observer.

    Parameters
    ----------
    inner : MinimaxMpc or PidAutopilot
        The controller whose feedforward is replaced.
    observer : DisturbanceObserver, optional
        None: no estimate is subtracted.
    """

    def __init__(self, inner, observer=None):
        self.inner = inner
        self.vehicle = inner.vehicle
        self.params = inner.params
        self.observer = observer

    @property
    def estimate(self):
        """The observer's newest d_hat, FRD [N, N m], an ndarray of shape (6,); zeros without one."""
        return np.zeros(6) if self.observer is None else self.observer.estimate

    def solve(self, eta, nu, y_ref, current_ned=None):
        """One step of the inner controller with the corrected feedforward chi(eta, nu_r) - d_hat.

        Parameters
        ----------
        eta : array_like, shape (6,)
            Measured pose, NED position [m] and ZYX angles [rad].
        nu : array_like, shape (6,)
            Measured body velocity, FRD [m/s, rad/s]; the observer differences this one.
        y_ref : array_like, shape (6,)
            The reference, NED [m] and ZYX angles [rad].
        current_ned : array_like, shape (3,), optional
            The current's velocity v_c, NED [m/s]: chi is taken at nu_r = nu - [R(Theta)^T v_c; 0].
            None: at nu.

        Returns
        -------
        MpcResult or PidResult
            The inner controller's result; its tau, FRD [N, N m], is what the observer records as
            applied.
        """
        eta, nu = np.asarray(eta, dtype=float), np.asarray(nu, dtype=float)
        relative = nu
        if current_ned is not None:
            relative = nu.copy()
            relative[:3] -= rotation_zyx(*eta[3:6]).T @ np.asarray(current_ned, dtype=float)
        chi = self.vehicle.chi(eta, relative)
        feedforward = chi if self.observer is None else chi - self.observer.update(nu, chi)
        result = self.inner.solve(eta, nu, y_ref, feedforward=feedforward)
        if self.observer is not None:
            self.observer.applied(result.tau)
        return result

    def take_thruster_report(self, commanded, delivered):
        """The thrusters' report of the sample just solved (MinimaxMpc.take_thruster_report): a thruster
        newly stopped is planned without from now on, and the observer's record of that sample's input
        loses the thrust it did not make.

        Returns
        -------
        frozenset of int
            The thrusters newly stopped.
        """
        newly = self.inner.take_thruster_report(commanded, delivered)
        if newly and self.observer is not None:
            self.observer.correct_last_input(unmade_force(self.vehicle.params.actuators, newly, commanded))
        return newly


def controller_tuning(parameters, sample_time, input_bound, odometry_delay=None, schedule=()):
    """The Tuning of a controller's parameters (auv_msgs_py.core.tuning), owned by the "mpc" node.

    Parameters
    ----------
    parameters : dict
        Dotted name -> value of the run (the other sections are left out).
    sample_time : float
        Ts [s].
    input_bound : array_like, shape (6,)
        FRD [N, N m].
    odometry_delay : int, optional
        sensors.odometry.delay_samples, for an observer delay of -1.
    schedule : sequence of ScheduledChange, optional
        The run's `simulation.parameter_schedule`.

    Returns
    -------
    Tuning
        Its reader gives (MpcParameters, ControllerChoice), checked as the run's were.
    """
    def read(nested):
        root = Section(nested)
        return (MpcParameters.from_section(root.section("mpc"), sample_time, input_bound),
                ControllerChoice.from_section(root.section("controller"), sample_time, input_bound, odometry_delay))
    values = {name: value for name, value in parameters.items() if name.split(".")[0] in TUNED_SECTIONS}
    return Tuning("mpc", values, read, schedule)


def retuned(controller, parsed, changes):
    """The controller that flies on from this sample after `changes` (controller_tuning's take).

    What changed is rebuilt and nothing else: a change of mpc.* builds the MPC again from the new
    MpcParameters, its QP's constant data assembled and its backend set up anew (so its next solve
    is a fresh controller's on the same state); controller.pid.* gives the PID new gains, its integral
    kept; controller.observer.bandwidth_radps refilters the observer, its estimate kept.

    Parameters
    ----------
    controller : MinimaxMpc or PidAutopilot or CorrectedFeedforward
        The controller flying until now (ControllerChoice.build).
    parsed : tuple of (MpcParameters, ControllerChoice)
        The parameters from this sample on.
    changes : list of ParameterChange
        What changed.

    Returns
    -------
    MinimaxMpc or PidAutopilot or CorrectedFeedforward
        Of the same kind as `controller`.
    """
    mpc, choice = parsed
    names = {change.name for change in changes}
    wrapped = isinstance(controller, (CorrectedFeedforward, LatencyAwareController))
    inner = controller.inner if wrapped else controller
    if isinstance(inner, MinimaxMpc) and any(name.startswith("mpc.") for name in names):
        stopped = inner.stopped
        inner = MinimaxMpc(inner.vehicle, mpc)
        if stopped:
            inner.stop_thrusters(stopped)       # a thruster that stopped stays out of the plan
    if isinstance(inner, PidAutopilot) and any(name.startswith("controller.pid.") for name in names):
        inner = inner.retuned(choice.pid)
    if not wrapped:
        return inner
    if controller.observer is not None and "controller.observer.bandwidth_radps" in names:
        controller.observer.retune(choice.observer.bandwidth)
    if isinstance(controller, LatencyAwareController):
        return controller.around(inner)         # its inputs, prediction and observer kept
    return CorrectedFeedforward(inner, controller.observer)


@dataclass(frozen=True)
class ControllerSetup:
    """What a controller is built from: the model, the timing and bound it shares with the plant, the
    MPC's parameters and the choice of controller, read once by `read_controller`.

    Attributes
    ----------
    vehicle : VehicleParameters
        The controller's model: the nominal vehicle.
    sample_time : float
        Ts [s].
    input_bound : ndarray, shape (6,)
        The vehicle's input bound, FRD [N, N m].
    mpc : MpcParameters
        The MPC's weights, horizons, bound and solver (read and checked for the PID too).
    choice : ControllerChoice
        Which controller, and what its feedforward cancels.
    odometry_delay : int or None
        sensors.odometry.delay_samples, what an observer delay of -1 stood for.
    """

    vehicle: VehicleParameters
    sample_time: float
    input_bound: np.ndarray
    mpc: MpcParameters
    choice: ControllerChoice
    odometry_delay: int = None

    def tuning(self, parameters, schedule=()):
        """The controller's Tuning (controller_tuning) over the run's dotted `parameters`, every entry
        of `schedule` checked now as it will be taken (a ConfigError names the first it refuses)."""
        tuning = controller_tuning(parameters, self.sample_time, self.input_bound, self.odometry_delay, schedule)
        tuning.check_schedule()
        return tuning


def read_controller(root: Section, odometry_delay=None):
    """Read and check what the controller needs: `vehicle.*`, `sample_time_s`, `input_bound`, `mpc.*` and
    `controller.*` (the plain loop's scenario and the MPC node alike).

    Parameters
    ----------
    root : Section
        The run's parameters, at the top.
    odometry_delay : int, optional
        sensors.odometry.delay_samples, for an observer delay of -1.

    Returns
    -------
    ControllerSetup

    Raises
    ------
    ConfigError
        Naming the first parameter that is missing, unknown, out of its range, or breaks a rule across
        fields (M not positive definite, Nu > N, ...).
    """
    vehicle = VehicleParameters.from_section(root.section("vehicle"))
    Vehicle(vehicle)                        # refuses an M = M_RB + M_A that is not positive definite
    sample_time, input_bound = read_timing(root)
    mpc = MpcParameters.from_section(root.section("mpc"), sample_time, input_bound)
    choice = ControllerChoice.from_section(root.section("controller"), sample_time, input_bound, odometry_delay)
    choice.check_vehicle(vehicle)
    return ControllerSetup(vehicle, sample_time, np.array(input_bound), mpc, choice, odometry_delay)


def build_controller(setup: ControllerSetup, vehicle: Vehicle = None):
    """The controller of `setup` (ControllerChoice.build), on the nominal model or on `vehicle` (the
    oracle's: the plant's own).

    Returns
    -------
    MinimaxMpc or PidAutopilot or CorrectedFeedforward

    Examples
    --------
    The paper's MPC (auv_msgs_py's vehicle and defaults), 10 m short of its reference in surge:

    >>> from auv_msgs_py.core.params import deep_merge, load_parameter_file, package_config
    >>> shipped = package_config("auv_msgs_py")
    >>> files = [load_parameter_file(shipped / name) for name in ("vehicle.yaml", "defaults.yaml")]
    >>> setup = read_controller(Section(deep_merge(*files)), odometry_delay=0)
    >>> controller = build_controller(setup)
    >>> type(controller).__name__, setup.mpc.horizon
    ('MinimaxMpc', 10)
    >>> result = controller.solve(np.zeros(6), np.zeros(6), np.array([10.0, 0, 0, 0, 0, 0]))
    >>> bool(np.all(np.abs(result.tau) <= setup.input_bound)), bool(result.tau[0] > 0)
    (True, True)
    """
    return setup.choice.build(Vehicle(setup.vehicle) if vehicle is None else vehicle, setup.mpc)
