"""The vehicle's navigation as the controllers meet it: the filter, started at the launch or at its
first fix, run on the sensors' measurements as they arrive, and read at each sample.

`navigation.*` configures the error-state Kalman filter of auv_guidance.core.navigation with what a
vehicle's navigation knows of its sensors: their noise (the IMU's datasheet densities, its biases'
random walks), their mounting in base_link (REP 103's FLU, as sensors.* and a URDF give it) and the
water. `read_navigation` reads and checks the section and `Navigator` is the running navigation, one
builder for the plain loop and a node alike.

The start, one of two:

  * **At the launch** (the plain loop): a vehicle's navigation has converged before its mission
    begins (at the surface, on a GNSS fix and its AHRS). The filter starts at t_0 from the launch
    state, the plant's initial pose and velocity, less an error drawn from the filter's own initial
    covariance (navigation.initial_*_std, seeded by navigation.seed): its error is then what its
    covariance says, from the first sample on (the standard Monte-Carlo start of a consistency
    test, Bar-Shalom, Li and Kirubarajan 2001, "Estimation with Applications to Tracking and
    Navigation", Ch. 5: the consistency of state estimators). Until the IMU's first sample the
    filter holds what an IMU at rest at the launch attitude reads: -g turned into the body, no rate.
  * **At its first position fix** (the navigation node, knowing nothing of a launch; and a
    respawned node): the filter keeps what arrives and starts at the first fix stamped at or after
    an IMU sample, with the AHRS's attitude (sensor_msgs/Imu's orientation, `AttitudeReading`) and
    the DVL's velocity turned into NED (zero without one), each the last stamped at or before the
    fix (a fix arrives late, the vehicle has moved on since), with the initial covariances; it is
    current at once (the samples since the fix are applied).

At each sample k the controllers get the estimate at the newest sample boundary that the IMU's
samples have reached, with its stamp: with an IMU whose samples arrive at once (sensors.imu.delay_s
0) that is t_k itself, so the estimate is of the present and a late DVL velocity or USBL fix has
been fused where it belongs, by the filter's re-propagation; with a late IMU it is older, and
latency-aware control (controller.latency) predicts it to the present from its stamp.

A measurement older than the filter's buffer cannot be fused: it is counted in `refused`, the first
refusal's message kept (it names the measurement's stamp and the buffer), and the run goes on.
"""

import math
from dataclasses import dataclass

import numpy as np

from auv_guidance.core.navigation import NavigationFilter, StaleMeasurementError
from auv_guidance.core.navigation_measurements import DvlVelocity, ImuSample, PositionFix
from auv_guidance.core.navigation_parameters import NavigationParameters
from auv_guidance.core.navigation_state import ATTITUDE, POSITION, VELOCITY, NominalState, error_state, injected
from auv_msgs_py.core.clock import sample_ns
from auv_msgs_py.core.frames import (
    quaternion_from_euler,
    quaternion_from_rotation,
    rotation_from_quaternion,
    rotation_zyx,
)
from auv_msgs_py.core.params import Section
from auv_msgs_py.core.schema import STANDARD_GRAVITY_MPS2

# The launch error's own random stream, apart from every sensor's (auv_sim.simulator.navigation_sensors).
LAUNCH_STREAM = 5
# The error state's pose and velocity blocks: what the consistency check (NEES) is taken over.
POSE_AND_VELOCITY = np.r_[POSITION, VELOCITY, ATTITUDE]


@dataclass(frozen=True)
class NavigationSetup:
    """`navigation.*`, read and checked.

    Attributes
    ----------
    enabled : bool
        Whether the controllers fly on the filter's estimate.
    filter : NavigationParameters
        The filter's noise model, sensor geometry (body FRD) and buffer.
    initial_position_std : float
        Std of the launch position per NED axis [m].
    seed : int
        The launch error's seed.
    checkpoint_file : str
        Where a lockstep navigation node keeps its state for a respawn ('' for none;
        auv_guidance.core.navigation_checkpoint).
    """

    enabled: bool
    filter: NavigationParameters
    initial_position_std: float
    seed: int
    checkpoint_file: str = ""


def read_navigation(section: Section, gravity):
    """Read `navigation.*` (angles in degrees, IMU noise in datasheet units, positions in base_link FLU).

    Parameters
    ----------
    section : Section
        The `navigation` section.
    gravity : float
        g [m/s^2], the vehicle's (vehicle.gravity_mps2): the world the filter's IMU measures in.

    Returns
    -------
    NavigationSetup

    Raises
    ------
    ConfigError
        For a missing, unknown or out-of-range key, naming it.

    Examples
    --------
    >>> from auv_msgs_py.core.params import Section
    >>> values = {"enabled": True, "imu_rate_hz": 100.0, "gyro_noise_density_degps_per_sqrt_hz": 0.01,
    ...           "accelerometer_noise_density_ug_per_sqrt_hz": 100.0, "gyro_bias_random_walk_degph_per_sqrt_h": 1.0,
    ...           "accelerometer_bias_random_walk_ug_per_sqrt_s": 1.0, "dvl_mounting_position_m": [-1.0, 0.0, -0.2],
    ...           "imu_sample": "point", "dvl_bias_std_mps": 0.0, "dvl_bias_time_constant_s": 300.0,
    ...           "dvl_mounting_rpy_deg": [0.0, 0.0, 0.0], "depth_sensor_position_m": [0.0, 0.0, 0.0],
    ...           "fix_position_m": [0.0, 0.0, 0.0], "water_density_kgpm3": 1025.0,
    ...           "atmospheric_pressure_pa": 101325.0, "buffer_duration_s": 3.0, "initial_position_std_m": 0.5,
    ...           "initial_velocity_std_mps": 0.05, "initial_attitude_std_deg": [0.5, 0.5, 1.0],
    ...           "initial_accelerometer_bias_std_ug": 30.0, "initial_gyro_bias_std_degph": 10.0, "seed": 1,
    ...           "checkpoint_file": ""}
    >>> setup = read_navigation(Section(values, "navigation"), gravity=9.8)
    >>> setup.filter.dvl_lever_arm, round(setup.filter.gyro_noise_std, 6)     # FRD; 0.01 deg/s/sqrt(Hz) at 100 Hz
    ((-1.0, 0.0, 0.2), 0.001745)
    """
    rate = section.number("imu_rate_hz")
    ug = 1e-6 * STANDARD_GRAVITY_MPS2
    degph = math.radians(1.0) / 3600.0
    dvl_rpy = [math.radians(v) for v in section.vector("dvl_mounting_rpy_deg")]
    # base_link (FLU) -> FRD is a rotation by pi about x: a position's y and z change sign, and the DVL's
    # frame, placed in FLU by roll-pitch-yaw, is R_bd = R_x(pi) R_flu(rpy) in FRD.
    to_frd = np.diag([1.0, -1.0, -1.0])
    dvl_rotation = to_frd @ rotation_zyx(*dvl_rpy)
    filter_parameters = NavigationParameters(
        accelerometer_noise_std=section.number("accelerometer_noise_density_ug_per_sqrt_hz") * ug * math.sqrt(rate),
        gyro_noise_std=math.radians(section.number("gyro_noise_density_degps_per_sqrt_hz")) * math.sqrt(rate),
        gyro_bias_random_walk=section.number("gyro_bias_random_walk_degph_per_sqrt_h") * degph / math.sqrt(3600.0),
        accelerometer_bias_random_walk=section.number("accelerometer_bias_random_walk_ug_per_sqrt_s") * ug,
        imu_period_s=1.0 / rate,
        dvl_orientation=tuple(quaternion_from_rotation(dvl_rotation).tolist()),
        dvl_lever_arm=tuple(to_frd @ section.vector("dvl_mounting_position_m")),
        depth_lever_arm=tuple(to_frd @ section.vector("depth_sensor_position_m")),
        fix_lever_arm=tuple(to_frd @ section.vector("fix_position_m")),
        water_density=section.number("water_density_kgpm3"),
        atmospheric_pressure=section.number("atmospheric_pressure_pa"),
        buffer_duration_s=section.number("buffer_duration_s"),
        initial_velocity_std=section.number("initial_velocity_std_mps"),
        initial_attitude_std=tuple(math.radians(v) for v in section.vector("initial_attitude_std_deg")),
        initial_accelerometer_bias_std=section.number("initial_accelerometer_bias_std_ug") * ug,
        initial_gyro_bias_std=section.number("initial_gyro_bias_std_degph") * degph,
        gravity=gravity, imu_sample=section.text("imu_sample"), dvl_bias_std=section.number("dvl_bias_std_mps"),
        dvl_bias_time_constant_s=section.number("dvl_bias_time_constant_s"))
    setup = NavigationSetup(enabled=section.flag("enabled"), filter=filter_parameters,
                            initial_position_std=section.number("initial_position_std_m"),
                            seed=section.integer("seed"), checkpoint_file=section.text("checkpoint_file"))
    section.finish()
    return setup


@dataclass(frozen=True)
class AttitudeReading:
    """An AHRS's attitude at a stamp (sensor_msgs/Imu's orientation): what a navigation started at its
    first fix takes its attitude from.

    Attributes
    ----------
    stamp_ns : int
        When it was measured [ns].
    attitude : ndarray, shape (4,)
        q of FRD in NED, [x y z w].
    """

    stamp_ns: int
    attitude: np.ndarray


class Navigator:
    """The navigation filter run for the controllers (module docstring).

    Parameters
    ----------
    setup : NavigationSetup
    sample_time : float
        Ts [s]: the estimate is read at sample boundaries.
    launch_eta : array_like, shape (6,), optional
        The launch pose, NED [m] and ZYX angles [rad]; None: start at the first position fix.
    launch_nu : array_like, shape (6,), optional
        The launch body velocity, FRD [m/s, rad/s].

    Attributes
    ----------
    filter : NavigationFilter
    refused : int
        Measurements older than the buffer, not fused.
    refusal : str or None
        The first refusal's message.
    """

    def __init__(self, setup: NavigationSetup, sample_time, launch_eta=None, launch_nu=None):
        self.sample_time = sample_time
        self.filter = NavigationFilter(setup.filter)
        self.refused = 0
        self.refusal = None
        self._newest_imu_ns = None      # the newest IMU sample's stamp [ns]
        self._given = None              # (estimate, taken_at) last given: an epoch's estimate is given once
        # Until the filter starts at its first fix: the attitudes, IMU samples and DVL velocities of
        # the buffer's span, to start it with the ones of the fix's own time.
        self._attitudes, self._rates, self._velocities = [], [], []
        self._span_ns = int(round(setup.filter.buffer_duration_s * 1e9))
        if launch_eta is not None:
            self._launch(setup, launch_eta, launch_nu)

    def _launch(self, setup, launch_eta, launch_nu):
        """Start at t_0 from the launch state less an error drawn from the initial covariance."""
        parameters = setup.filter
        rng = np.random.default_rng([LAUNCH_STREAM, setup.seed])
        launch_eta, launch_nu = np.asarray(launch_eta, dtype=float), np.asarray(launch_nu, dtype=float)
        rotation = rotation_zyx(*launch_eta[3:6])
        truth = NominalState(launch_eta[:3], rotation @ launch_nu[:3],
                             np.asarray(quaternion_from_euler(*launch_eta[3:6])))
        launch_error = np.concatenate([rng.normal(0.0, setup.initial_position_std, 3),
                                       rng.normal(0.0, parameters.initial_velocity_std, 3),
                                       rng.normal(0.0, 1.0, 3) * np.asarray(parameters.initial_attitude_std),
                                       np.zeros(6)])
        # The estimate x with truth = x (+) dx: x = truth (+) (-dx) (q = q_t (x) Exp(-dtheta), exactly).
        start = NominalState.from_values(injected(truth.values(), -launch_error))
        fix = PositionFix(0, start.position + start.rotation() @ np.asarray(parameters.fix_lever_arm),
                          np.eye(3) * setup.initial_position_std ** 2)
        at_rest = ImuSample(0, rotation.T @ [0.0, 0.0, -parameters.gravity], launch_nu[3:6])
        self.filter.initialise(fix, start.attitude, start.velocity, held=at_rest)
        self._newest_imu_ns = 0         # the launch's stamp, t_0

    def _keep(self, kept, measurement):
        """Keep `measurement` among `kept` (stamp order) for a start at the first fix, the buffer's span."""
        if self.filter.initialised:
            kept.clear()
            return
        kept.append(measurement)
        kept.sort(key=lambda item: item.stamp_ns)
        while kept[-1].stamp_ns - kept[0].stamp_ns > self._span_ns:
            kept.pop(0)

    @property
    def initialised(self):
        """True once the filter has an estimate (at once when started at the launch)."""
        return self.filter.initialised

    def _first_fix(self, fix):
        """Start at `fix` with the attitude, rate and DVL velocity nearest before its stamp (a fix arrives
        late: the newest ones are of a vehicle that has moved on), if an IMU sample is held before it."""
        attitude = _latest_before(self._attitudes, fix.stamp_ns)
        sample = _latest_before(self._rates, fix.stamp_ns)
        if attitude is None or sample is None:
            return
        parameters = self.filter.parameters
        rotation = np.array(rotation_from_quaternion(attitude.attitude))
        velocity = np.zeros(3)
        dvl = _latest_before(self._velocities, fix.stamp_ns)
        if dvl is not None:                 # v = R (R_bd v_dvl - w x r_dvl), the DVL model inverted
            lever = np.cross(sample.angular_rate, parameters.dvl_lever_arm)
            velocity = rotation @ (parameters.dvl_rotation @ np.asarray(dvl.velocity) - lever)
        self.filter.initialise(fix, attitude.attitude, velocity)

    def take(self, measurements):
        """Propagate on the IMU samples and fuse the aids among `measurements`, in their order.

        Parameters
        ----------
        measurements : iterable of ImuSample, DvlVelocity, DepthPressure, PositionFix, AttitudeReading
            The filter's inputs, each with its own stamp, as they arrived (an AttitudeReading serves a start
            at the first fix only).
        """
        for measurement in measurements:
            try:
                if isinstance(measurement, AttitudeReading):
                    self._keep(self._attitudes, measurement)
                elif isinstance(measurement, ImuSample):
                    self.filter.add_imu(measurement)
                    self._newest_imu_ns = max(self._newest_imu_ns or 0, measurement.stamp_ns)
                    self._keep(self._rates, measurement)
                else:
                    if isinstance(measurement, DvlVelocity):
                        self._keep(self._velocities, measurement)
                    self.filter.fuse(measurement)
                    if isinstance(measurement, PositionFix) and not self.filter.initialised:
                        self._first_fix(measurement)
            except StaleMeasurementError as error:
                self.refused += 1
                self.refusal = self.refusal or str(error)

    def estimate(self):
        """The estimate at the newest sample boundary the IMU's samples have reached, and that sample
        (an aid stamped after the newest IMU sample is fused, but the estimate is not carried past the
        IMU: beyond it, latency-aware control's model predicts better than a held IMU sample).

        Each boundary's estimate is given as it was when the IMU first reached it, again until the IMU
        reaches the next: a navigation publishes each epoch once (an aid fused later into an epoch
        already given improves the next one). So one stamp always means one estimate, which is what
        lets the lockstep graph pair the navigation node's estimate with the sample it serves by its
        stamp (auv_guidance.navigation_node).

        Returns
        -------
        estimate : NavigationEstimate or None
            Its eta (NED [m], ZYX angles [rad]) and nu (FRD [m/s, rad/s]) are what the controllers fly on;
            None before the filter is initialised, or while the IMU has not reached a boundary at or after its
            first fix (over DDS a fix can arrive before the IMU samples taken before it).
        taken_at : int or None
            The sample it is of [samples] (its age is the present sample less this).
        """
        if not self.filter.initialised:
            return None, None
        taken_at = self._newest_imu_ns // sample_ns(1, self.sample_time)
        if sample_ns(taken_at, self.sample_time) < self.filter.oldest_stamp_ns:
            return None, None
        if self._given is None or self._given[1] != taken_at:
            self._given = (self.filter.estimate(sample_ns(taken_at, self.sample_time)), taken_at)
        return self._given


def _latest_before(kept, stamp_ns):
    """The last of `kept` (stamp order) stamped at or before `stamp_ns`; None if there is none."""
    earlier = [item for item in kept if item.stamp_ns <= stamp_ns]
    return earlier[-1] if earlier else None


def pose_and_velocity_nees(estimate, eta, nu):
    """The normalised estimation error squared of position, velocity and attitude against the truth.

    Over the error state's first nine elements (dp, dv, dtheta) and their marginal covariance: chi-square
    with 9 degrees of freedom for a consistent filter (Bar-Shalom et al. 2001, Ch. 5). The biases
    are left out: the plant's sensors hold theirs, and what the controllers fly on is the pose and velocity.

    Parameters
    ----------
    estimate : NavigationEstimate
    eta : array_like, shape (6,)
        The true pose at the estimate's stamp, NED [m] and ZYX angles [rad].
    nu : array_like, shape (6,)
        The true body velocity there, FRD [m/s, rad/s].

    Returns
    -------
    nees : float
    position_error_sigmas : ndarray, shape (3,)
        |dp_i| / sqrt(P_ii) per NED axis: within 2 for about 95 % of the samples of a consistent filter.

    Examples
    --------
    >>> from auv_guidance.core.navigation import NavigationEstimate
    >>> state = NominalState(np.zeros(3), np.zeros(3), np.array([0.0, 0.0, 0.0, 1.0]))
    >>> estimate = NavigationEstimate(0, state, np.eye(15), np.zeros(6), np.zeros(6), np.eye(6), np.eye(6))
    >>> nees, sigmas = pose_and_velocity_nees(estimate, [1.0, 0.0, 0.0, 0.0, 0.0, 0.0], np.zeros(6))
    >>> nees, sigmas.tolist()                                               # 1 sigma north
    (1.0, [1.0, 0.0, 0.0])
    """
    eta, nu = np.asarray(eta, dtype=float), np.asarray(nu, dtype=float)
    truth = NominalState(eta[:3], rotation_zyx(*eta[3:6]) @ nu[:3], np.asarray(quaternion_from_euler(*eta[3:6])),
                         estimate.state.accelerometer_bias, estimate.state.gyro_bias)
    error = error_state(estimate.state, truth)[POSE_AND_VELOCITY]
    covariance = estimate.covariance[np.ix_(POSE_AND_VELOCITY, POSE_AND_VELOCITY)]
    return (float(error @ np.linalg.solve(covariance, error)),
            np.abs(error[:3]) / np.sqrt(covariance.diagonal()[:3]))
