"""Navigation sensors at their own rates: an IMU, a DVL, a depth sensor and USBL position fixes.

What a vehicle's navigation gets instead of its state: each sensor reads the plant's true motion
at its own rate, adds its own errors, and its measurement reaches the vehicle's computer some time
after it was taken. `sensors.imu.*`, `sensors.dvl.*`, `sensors.depth.*` and `sensors.usbl.*` each
give a sensor's rate, delay, dropout probability, noise, bias and seed; each is off by default, and
a sensor that is off draws nothing and changes nothing (the odometry sensor, auv_sim.simulator.sensors,
stays what the controllers fly on).

  * **When.** The plant's state exists at the end of each RK4 step (Plant.substep_states), so a
    sensor's period must be a whole number m of integration steps: it measures at t = n h for every
    n divisible by m (the first one period after t_0). With the presets' h = 0.0125 s (80 Hz, chosen
    by the integration's convergence check, docs/replication.md) the IMU's default rate is 80 Hz: a
    100 Hz IMU needs `plant.integration_step_s: 0.01` (or 0.005), which changes every trajectory
    and is left to the user who wants it, with `sensors.imu.rate_hz: 100`.
  * **Stamp and arrival.** A measurement is stamped with the time it describes; it arrives at
    stamp + delay (for a position fix, the acoustic travel time slant range / c plus the delay of
    processing and telemetry), and the plant hands it over with the first sample boundary at or
    after its arrival, so late and in order of arrival. Nothing waits longer than
    SENSOR_BUFFER_S (refused at configuration).
  * **Errors.** White noise, and a bias that follows a first-order Gauss-Markov process per
    measurement, b_{i+1} = a b_i + sqrt(1 - a^2) sigma_b w_i with a = exp(-P / T_b) for the
    sensor's period P, started from its stationary distribution N(0, sigma_b^2) (Fossen 2021,
    Ch. 13-14: the sensors' bias models; sigma_b is what datasheets call bias instability).
    A measurement is lost with the dropout probability, independently per measurement.
  * **Reproducible.** Each sensor draws from a stream of its own, numpy's generator seeded with
    [stream, seed], the same number of draws per measurement whether it is lost or not: a seed
    gives one realisation, and a sensor's errors do not depend on which other sensors are on.

Every measurement reports the variance of its error, the white noise's plus the bias's stationary
variance, per element (what the odometry's covariance holds, auv_sim.simulator.sensors).
Frames are the dynamics' (NED, FRD, ZYX angles), except the DVL's own, dvl_link, mounted in
base_link (FLU) as a static transform would place it; auv_msgs_py.ros.navigation_messages turns
them into REP 103/105 messages.
"""

import math
from dataclasses import dataclass

import numpy as np

from auv_msgs_py.core.clock import sample_ns
from auv_msgs_py.core.frames import enu_to_ned, frd_to_flu, rotation_zyx, wrap_angle
from auv_msgs_py.core.params import ConfigError, Section
from auv_msgs_py.core.schema import SENSOR_BUFFER_S, STANDARD_GRAVITY_MPS2

# Each sensor's own random stream: numpy's generator seeded with [stream, seed].
STREAMS = {"imu": 1, "dvl": 2, "depth": 3, "usbl": 4}
NAVIGATION_SENSORS = tuple(STREAMS)


def _gauss_markov_keep(period_s, time_constant_s):
    """a = exp(-P / T_b): what a first-order Gauss-Markov bias keeps of itself over one period."""
    return math.exp(-period_s / time_constant_s)


@dataclass(frozen=True)
class ImuParameters:
    """`sensors.imu.*`: an AHRS's attitude, a gyro's rates and an accelerometer's specific force.

    The defaults are an Xsens MTi-1-series IMU's (gyro: noise density 0.007 deg/s/sqrt(Hz), in-run
    bias instability 10 deg/h; accelerometer: 120 ug/sqrt(Hz), 0.03 mg, its datasheet's sensor
    specifications) and an MTi-30 AHRS's attitude (dynamic roll and pitch 0.5 deg RMS, heading
    1.0 deg RMS; Xsens MTi User Manual MT0605P, Sec. 4.3). The IMU sits at the body origin with
    base_link's axes. The per-sample noise std is the density times sqrt(rate) (white noise of
    that density sampled at that rate).

    Attributes
    ----------
    enabled : bool
        Measure at all (off by default).
    rate_hz : float
        Measurements per second: 80 Hz, the presets' integration rate (module docstring).
    delay_s : float
        Stamp to arrival [s]: 0, an IMU's output is stamped at its time of validity and reaches the
        computer within milliseconds.
    dropout_probability : float
        Chance a measurement is lost: 0 (no datasheet gives one).
    attitude_noise : tuple of 3 float
        White-noise std on roll, pitch, yaw [rad] (read in degrees): 0.5, 0.5, 1.0 deg, the MTi-30's.
    gyro_noise_density : float
        Angle random walk [rad/s/sqrt(Hz)] (read in deg/s/sqrt(Hz)): 0.007 deg/s/sqrt(Hz).
    gyro_bias : float
        Stationary std of each axis's rate bias [rad/s] (read in deg/h): 10 deg/h.
    accelerometer_noise_density : float
        Velocity random walk [m/s^2/sqrt(Hz)] (read in ug/sqrt(Hz), g_n = 9.80665 m/s^2): 120 ug/sqrt(Hz).
    accelerometer_bias : float
        Stationary std of each axis's specific-force bias [m/s^2] (read in ug): 30 ug.
    bias_time_constant : float
        T_b of the gyro and accelerometer biases [s]: 300 s, an assumption (datasheets give the
        instability, not its correlation time; sensors.odometry uses the same).
    output : str
        "point": each sample's rate and specific force are their values at its stamp; "mean": their
        means over the period ending at its stamp, the angle and velocity increments over the period
        divided by it (what an IMU's decimation filter outputs: the motion between two samples is in
        them, which a point sample misses when the thrust steps at a sample boundary).
    seed : int
        The IMU's seed.

    Examples
    --------
    >>> imu = ImuParameters()
    >>> round(math.degrees(imu.gyro_noise_std()), 4), round(imu.accelerometer_noise_std(), 4)  # deg/s, m/s^2
    (0.0626, 0.0105)
    """

    enabled: bool = False
    rate_hz: float = 80.0
    delay_s: float = 0.0
    dropout_probability: float = 0.0
    attitude_noise: tuple = tuple(math.radians(v) for v in (0.5, 0.5, 1.0))
    gyro_noise_density: float = math.radians(0.007)
    gyro_bias: float = math.radians(10.0) / 3600.0
    accelerometer_noise_density: float = 120e-6 * STANDARD_GRAVITY_MPS2
    accelerometer_bias: float = 30e-6 * STANDARD_GRAVITY_MPS2
    bias_time_constant: float = 300.0
    output: str = "point"
    seed: int = 1

    @classmethod
    def from_section(cls, section: Section):
        """Read `sensors.imu.*` (angles in deg, rates in deg/s and deg/h, accelerations in ug).

        Parameters
        ----------
        section : Section
            The `sensors.imu` section.

        Returns
        -------
        ImuParameters
        """
        params = cls(
            **_common(section),
            attitude_noise=tuple(math.radians(v) for v in section.vector("attitude_noise_std_deg")),
            gyro_noise_density=math.radians(section.number("gyro_noise_density_degps_per_sqrt_hz")),
            gyro_bias=math.radians(section.number("gyro_bias_std_degph")) / 3600.0,
            accelerometer_noise_density=section.number("accelerometer_noise_density_ug_per_sqrt_hz")
            * 1e-6 * STANDARD_GRAVITY_MPS2,
            accelerometer_bias=section.number("accelerometer_bias_std_ug") * 1e-6 * STANDARD_GRAVITY_MPS2,
            bias_time_constant=section.number("bias_time_constant_s"),
            output=section.text("output"))
        section.finish()
        return params

    def gyro_noise_std(self):
        """The rate noise's std per sample [rad/s]: density sqrt(rate)."""
        return self.gyro_noise_density * math.sqrt(self.rate_hz)

    def accelerometer_noise_std(self):
        """The specific force's noise std per sample [m/s^2]: density sqrt(rate)."""
        return self.accelerometer_noise_density * math.sqrt(self.rate_hz)


@dataclass(frozen=True)
class DvlParameters:
    """`sensors.dvl.*`: a Doppler velocity log's bottom-track velocity, in its own frame dvl_link.

    The defaults follow a Water Linked DVL A50 (Water Linked's documentation): 5 Hz, its ping rate
    at 1.5-14 m altitude (range mode 2, 5-6 Hz), and its long-term accuracy of +-0.1 cm/s as the bias.

    Attributes
    ----------
    enabled : bool
        Measure at all (off by default).
    rate_hz : float
        Pings per second: 5 Hz.
    delay_s : float
        Stamp to arrival [s]: 0.1 s, the low end of the 0.1-0.3 s a DVL's velocity is old when it
        arrives (issue 28); the A50 reports when each velocity was valid and when it was sent, so a
        vehicle can measure its own.
    dropout_probability : float
        Chance a ping gives no velocity (bottom lock lost, fewer than three beams): 0 (it depends on
        the bottom and the water, not on the instrument).
    noise : tuple of 3 float
        White-noise std per dvl_link axis [m/s]: 0.01 m/s, an assumption (the A50's specification gives
        the long-term accuracy; each report carries its own figure of merit instead).
    bias : tuple of 3 float
        Stationary std of the bias per dvl_link axis [m/s]: 0.001 m/s, the A50's long-term accuracy.
    bias_time_constant : float
        T_b [s]: 300 s (an assumption).
    mounting_position : tuple of 3 float
        The DVL's origin in base_link, FLU [m]: under the hull at the centre of gravity, 1.378 m aft
        of the body origin (vehicle.yaml) and 0.15 m below the axis (an assumption: vehicle.yaml gives no
        hull radius).
    mounting_rotation : tuple of 3 float
        Roll, pitch, yaw of dvl_link in base_link, ZYX [rad] (read in degrees): 0, its axes base_link's.
    seed : int
        The DVL's seed.

    Examples
    --------
    >>> dvl = DvlParameters(mounting_position=(-1.0, 0.0, 0.0))
    >>> dvl.velocity_in_dvl_frame(np.array([1.0, 0.0, 0.0, 0.0, 0.0, 0.1])).round(6).tolist()  # yawing: v + w x r
    [1.0, 0.1, 0.0]
    """

    enabled: bool = False
    rate_hz: float = 5.0
    delay_s: float = 0.1
    dropout_probability: float = 0.0
    noise: tuple = (0.01,) * 3
    bias: tuple = (0.001,) * 3
    bias_time_constant: float = 300.0
    mounting_position: tuple = (-1.378, 0.0, -0.15)
    mounting_rotation: tuple = (0.0, 0.0, 0.0)
    seed: int = 1

    @classmethod
    def from_section(cls, section: Section):
        """Read `sensors.dvl.*` (the mounting's angles in degrees).

        Parameters
        ----------
        section : Section
            The `sensors.dvl` section.

        Returns
        -------
        DvlParameters
        """
        params = cls(
            **_common(section),
            noise=tuple(section.vector("noise_std_mps")),
            bias=tuple(section.vector("bias_std_mps")),
            bias_time_constant=section.number("bias_time_constant_s"),
            mounting_position=tuple(section.vector("mounting_position_m")),
            mounting_rotation=tuple(math.radians(v) for v in section.vector("mounting_rpy_deg")))
        section.finish()
        return params

    def velocity_in_dvl_frame(self, nu):
        """The velocity over ground of the DVL's origin, in dvl_link: R_m^T (v + omega x r).

        The lever arm r moves the point the DVL measures at (Fossen 2021, Ch. 14: a velocity aid
        away from the navigation origin); R_m is dvl_link's attitude in base_link. Computed in FLU,
        a rotation of FRD (by pi about x), where the cross product is the same.

        Parameters
        ----------
        nu : ndarray, shape (6,)
            Body velocity over ground, FRD [m/s, rad/s].

        Returns
        -------
        ndarray, shape (3,)
            The DVL's velocity in dvl_link [m/s].
        """
        linear, angular = frd_to_flu(nu[:3]), frd_to_flu(nu[3:])
        point = linear + np.cross(angular, self.mounting_position)
        return rotation_zyx(*self.mounting_rotation).T @ point


@dataclass(frozen=True)
class DepthParameters:
    """`sensors.depth.*`: a pressure sensor at the body origin, p = p_atm + rho g z (z the NED depth).

    The defaults follow a TE MS5837-30BA (as in Blue Robotics' Bar30; its datasheet): a resolution
    of 0.2 mbar (20 Pa, 2 mm of water) at its finest oversampling (OSR 8192), where one pressure and
    one temperature conversion each take under 20 ms.

    Attributes
    ----------
    enabled : bool
        Measure at all (off by default).
    rate_hz : float
        Readings per second: 20 Hz (two conversions under 20 ms each allow 25 Hz).
    delay_s : float
        Stamp to arrival [s]: 0.04 s, the two conversions.
    dropout_probability : float
        Chance a reading is lost: 0.
    noise : float
        White-noise std [Pa]: 20 Pa, the resolution.
    bias : float
        Stationary std of the offset [Pa]: 0, the offset zeroed at the surface before a dive.
    bias_time_constant : float
        T_b [s]: 300 s (an assumption).
    water_density : float
        rho [kg/m^3]: 1025, seawater (Fossen 2021, Ch. 4).
    atmospheric_pressure : float
        p_atm at the surface [Pa]: 101325, the standard atmosphere (ISO 2533).
    seed : int
        The depth sensor's seed.

    Examples
    --------
    >>> depth = DepthParameters()
    >>> depth.pressure(10.0, gravity=9.8)                 # 10 m down: one atmosphere and 100 kPa of water
    201775.0
    >>> depth.depth(depth.pressure(10.0, gravity=9.8), gravity=9.8)
    10.0
    """

    enabled: bool = False
    rate_hz: float = 20.0
    delay_s: float = 0.04
    dropout_probability: float = 0.0
    noise: float = 20.0
    bias: float = 0.0
    bias_time_constant: float = 300.0
    water_density: float = 1025.0
    atmospheric_pressure: float = 101325.0
    seed: int = 1

    @classmethod
    def from_section(cls, section: Section):
        """Read `sensors.depth.*`.

        Parameters
        ----------
        section : Section
            The `sensors.depth` section.

        Returns
        -------
        DepthParameters
        """
        params = cls(
            **_common(section),
            noise=section.number("noise_std_pa"),
            bias=section.number("bias_std_pa"),
            bias_time_constant=section.number("bias_time_constant_s"),
            water_density=section.number("water_density_kgpm3"),
            atmospheric_pressure=section.number("atmospheric_pressure_pa"))
        section.finish()
        return params

    def pressure(self, depth_m, gravity):
        """p = p_atm + rho g z [Pa] at depth z [m] (NED z, positive down) under gravity g [m/s^2]."""
        return self.atmospheric_pressure + self.water_density * gravity * depth_m

    def depth(self, pressure_pa, gravity):
        """z = (p - p_atm) / (rho g) [m]: the depth a pressure [Pa] says, the inverse of `pressure`."""
        return (pressure_pa - self.atmospheric_pressure) / (self.water_density * gravity)


@dataclass(frozen=True)
class UsblParameters:
    """`sensors.usbl.*`: USBL-like position fixes in map, from a transceiver at a fixed point.

    A fix's error std per axis grows with the slant range rho: sigma = sigma_0 + k rho. The defaults
    lie between a survey-grade system's 0.1 % of slant range (EvoLogics' S2C R USBL) and a low-cost one's
    +-2 deg of bearing, about 3.5 % of range (Cerulean's ROV Locator at 110 m): k = 1 %. A fix arrives
    rho / c + delay after the transponder replied: sound's one-way trip and then the fix computed at
    the surface and sent back to the vehicle by acoustic modem (Sonardyne's telemetry schemes run at
    100-9000 bit/s: a fix of a few hundred bits at 400 bit/s takes about 0.5 s).

    Attributes
    ----------
    enabled : bool
        Fix at all (off by default).
    rate_hz : float
        Fixes per second: 0.5 Hz, one interrogation every 2 s (Tritech's MicronNav modems' typical
        update).
    delay_s : float
        Processing and telemetry on top of the acoustic travel time [s]: 0.5 s.
    dropout_probability : float
        Chance an interrogation gives no fix: 0 (it depends on the acoustics of the site).
    noise : float
        sigma_0, the std at zero range [m]: 0.1 m (an assumption: the range's own error and the
        transceiver's position).
    noise_per_range : float
        k, the std's growth per metre of slant range [m/m]: 0.01.
    bias : tuple of 3 float
        Stationary std of the bias on x y z, map ENU [m]: 0 (a calibrated transceiver's alignment).
    bias_time_constant : float
        T_b [s]: 300 s (an assumption).
    transceiver_position : tuple of 3 float
        Where the transceiver is, map ENU [m]: the origin, at the surface.
    sound_speed : float
        c [m/s]: 1500, the nominal speed of sound in seawater (the A50's too).
    max_range : float
        Beyond this slant range no fix [m]: 1000 m (Sonardyne's Mini-Ranger 2: survey to 1000 m
        water depth).
    seed : int
        The USBL's seed.

    Examples
    --------
    >>> usbl = UsblParameters()
    >>> usbl.noise_std(100.0), usbl.travel_time(1500.0)   # 100 m away: 1.1 m; 1.5 km: 1 s of sound
    (1.1, 1.0)
    """

    enabled: bool = False
    rate_hz: float = 0.5
    delay_s: float = 0.5
    dropout_probability: float = 0.0
    noise: float = 0.1
    noise_per_range: float = 0.01
    bias: tuple = (0.0,) * 3
    bias_time_constant: float = 300.0
    transceiver_position: tuple = (0.0,) * 3
    sound_speed: float = 1500.0
    max_range: float = 1000.0
    seed: int = 1

    @classmethod
    def from_section(cls, section: Section):
        """Read `sensors.usbl.*`.

        Parameters
        ----------
        section : Section
            The `sensors.usbl` section.

        Returns
        -------
        UsblParameters
        """
        params = cls(
            **_common(section),
            noise=section.number("noise_std_m"),
            noise_per_range=section.number("noise_std_per_range"),
            bias=tuple(section.vector("bias_std_m")),
            bias_time_constant=section.number("bias_time_constant_s"),
            transceiver_position=tuple(section.vector("transceiver_position_m")),
            sound_speed=section.number("sound_speed_mps"),
            max_range=section.number("max_range_m"))
        section.finish()
        return params

    def noise_std(self, slant_range):
        """sigma = sigma_0 + k rho [m] per axis at slant range rho [m]."""
        return self.noise + self.noise_per_range * slant_range

    def travel_time(self, slant_range):
        """rho / c [s]: sound's trip over the slant range rho [m]."""
        return slant_range / self.sound_speed


def _common(section):
    """What every sensor has: enabled, rate, delay, dropout probability, seed."""
    return {"enabled": section.flag("enabled"), "rate_hz": section.number("rate_hz"),
            "delay_s": section.number("delay_s"), "dropout_probability": section.number("dropout_probability"),
            "seed": section.integer("seed")}


@dataclass(frozen=True)
class NavigationSensorConfig:
    """The four sensors' parameters, read and checked by `read_navigation_sensors`.

    Attributes
    ----------
    imu : ImuParameters
    dvl : DvlParameters
    depth : DepthParameters
    usbl : UsblParameters

    Examples
    --------
    >>> NavigationSensorConfig().enabled()                   # all off by default
    {}
    >>> list(NavigationSensorConfig(dvl=DvlParameters(enabled=True)).enabled())
    ['dvl']
    """

    imu: ImuParameters = ImuParameters()
    dvl: DvlParameters = DvlParameters()
    depth: DepthParameters = DepthParameters()
    usbl: UsblParameters = UsblParameters()

    def enabled(self):
        """{name: parameters} of the sensors that are on, in NAVIGATION_SENSORS' order."""
        return {name: getattr(self, name) for name in NAVIGATION_SENSORS if getattr(self, name).enabled}


def read_navigation_sensors(section: Section, integration_step):
    """Read and check `sensors.imu`, `sensors.dvl`, `sensors.depth` and `sensors.usbl`.

    A sensor that is on must measure at a whole number of integration steps, and a position fix
    must arrive within SENSOR_BUFFER_S even from its farthest range; a sensor that is off is read
    (its values in their ranges) but not held to either rule.

    Parameters
    ----------
    section : Section
        The `sensors` section (its `odometry` is read elsewhere).
    integration_step : float
        The plant's RK4 step h [s].

    Returns
    -------
    NavigationSensorConfig

    Raises
    ------
    ConfigError
        Naming the first parameter that is missing, out of its range, or breaks a rule: a period
        that is not a whole number of integration steps, a fix that could arrive later than the
        buffer keeps.

    Examples
    --------
    >>> from auv_msgs_py.core.params import load_parameter_file, package_config
    >>> shipped = load_parameter_file(package_config("auv_msgs_py") / "defaults.yaml")
    >>> sensors = shipped["sensors"]
    >>> sensors["imu"]["enabled"] = True
    >>> read_navigation_sensors(Section(sensors, "sensors"), 0.0125).imu.rate_hz
    80.0
    >>> read_navigation_sensors(Section(sensors, "sensors"), 0.1)           # the authors' step: 10 Hz at most
    Traceback (most recent call last):
    ...
    auv_msgs_py.core.params.ConfigError: sensors.imu.rate_hz: 80 Hz is a period of 0.0125 s, not a whole number of \
plant.integration_step_s = 0.1 s (sensors read the plant's state at its integration steps: 10, 5, 3.333, 2.5 Hz, ...)
    """
    config = NavigationSensorConfig(
        imu=ImuParameters.from_section(section.section("imu")),
        dvl=DvlParameters.from_section(section.section("dvl")),
        depth=DepthParameters.from_section(section.section("depth")),
        usbl=UsblParameters.from_section(section.section("usbl")))
    for name, params in config.enabled().items():
        period_steps(params.rate_hz, integration_step, f"sensors.{name}.rate_hz")
    usbl = config.usbl
    latest = usbl.delay_s + usbl.travel_time(usbl.max_range)
    if usbl.enabled and latest > SENSOR_BUFFER_S:
        raise ConfigError(
            f"sensors.usbl.max_range_m: {usbl.max_range:g} m puts a fix {latest:g} s after its stamp "
            f"(sensors.usbl.delay_s {usbl.delay_s:g} s + range / sensors.usbl.sound_speed_mps "
            f"{usbl.sound_speed:g} m/s), beyond the {SENSOR_BUFFER_S:g} s the plant keeps a measurement")
    return config


def period_steps(rate_hz, integration_step, field):
    """A sensor's period 1 / rate as a whole number of integration steps.

    Parameters
    ----------
    rate_hz : float
        The sensor's rate [Hz].
    integration_step : float
        The plant's RK4 step h [s].
    field : str
        The parameter named in a refusal.

    Returns
    -------
    int
        m = 1 / (rate h), at least 1.

    Raises
    ------
    ConfigError
        When 1 / (rate h) is not a whole number (to 1e-9): the rates allowed are 1 / (m h).

    Examples
    --------
    >>> period_steps(5.0, 0.0125, "sensors.dvl.rate_hz"), period_steps(100.0, 0.005, "sensors.imu.rate_hz")
    (16, 2)
    """
    steps = 1.0 / (rate_hz * integration_step)
    if abs(steps - round(steps)) > 1e-9 or round(steps) < 1:
        allowed = ", ".join(f"{1.0 / (m * integration_step):.4g}" for m in range(1, 5))
        raise ConfigError(
            f"{field}: {rate_hz:g} Hz is a period of {1.0 / rate_hz:g} s, not a whole number of "
            f"plant.integration_step_s = {integration_step:g} s (sensors read the plant's state at its "
            f"integration steps: {allowed} Hz, ...)")
    return int(round(steps))


@dataclass(frozen=True)
class ImuMeasurement:
    """One IMU output: an AHRS attitude, the gyro's rates and the accelerometer's specific force.

    Attributes
    ----------
    stamp_ns : int
        When it was taken [ns].
    arrival_ns : int
        When it reaches the vehicle's computer, stamp + delay [ns].
    attitude : ndarray, shape (3,)
        Roll, pitch, yaw: ZYX angles of FRD in NED [rad], wrapped to [-pi, pi).
    angular_rate : ndarray, shape (3,)
        omega + b_g + w_g, FRD [rad/s].
    specific_force : ndarray, shape (3,)
        f = a - g + b_a + w_a, FRD [m/s^2]: the body origin's acceleration less gravity, g^b =
        R^T [0, 0, g] (NED down). At rest, level: [0, 0, -g], the reaction to gravity, up (+g on
        FLU's z, as sensor_msgs/Imu carries it).
    attitude_variance, angular_rate_variance, specific_force_variance : ndarray, shape (3,)
        Their errors' variances per element [rad^2, rad^2/s^2, m^2/s^4]: noise plus the biases'
        stationary variance.
    """

    stamp_ns: int
    arrival_ns: int
    attitude: np.ndarray
    angular_rate: np.ndarray
    specific_force: np.ndarray
    attitude_variance: np.ndarray
    angular_rate_variance: np.ndarray
    specific_force_variance: np.ndarray


@dataclass(frozen=True)
class DvlMeasurement:
    """One DVL ping: the velocity over ground of the DVL's origin, in dvl_link.

    Attributes
    ----------
    stamp_ns, arrival_ns : int
        When it was taken; when it arrives [ns].
    velocity : ndarray, shape (3,)
        R_m^T (v + omega x r) + b + w, dvl_link [m/s] (DvlParameters.velocity_in_dvl_frame).
    variance : ndarray, shape (3,)
        Its error's variance per axis [m^2/s^2].
    """

    stamp_ns: int
    arrival_ns: int
    velocity: np.ndarray
    variance: np.ndarray


@dataclass(frozen=True)
class PressureMeasurement:
    """One depth-sensor reading: the absolute pressure at the body origin.

    Attributes
    ----------
    stamp_ns, arrival_ns : int
        When it was taken; when it arrives [ns].
    pressure : float
        p_atm + rho g z + b + w [Pa] (DepthParameters.pressure).
    variance : float
        Its error's variance [Pa^2].
    """

    stamp_ns: int
    arrival_ns: int
    pressure: float
    variance: float


@dataclass(frozen=True)
class PositionFix:
    """One USBL fix: the body origin's position, late by the acoustic travel time and processing.

    Attributes
    ----------
    stamp_ns : int
        When the transponder replied: the position's time [ns].
    arrival_ns : int
        stamp + slant range / c + delay [ns].
    position : ndarray, shape (3,)
        NED [m].
    variance : ndarray, shape (3,)
        Its error's variance per NED axis [m^2]: (sigma_0 + k rho)^2 at the true slant range plus the bias's.
    slant_range : float
        rho, from the transceiver [m].
    """

    stamp_ns: int
    arrival_ns: int
    position: np.ndarray
    variance: np.ndarray
    slant_range: float


class _Sensor:
    """A sensor's stream, bias and period: `measure` is each kind's model."""

    def __init__(self, params, stream, integration_step, bias_std):
        self.params = params
        self.period_steps = period_steps(params.rate_hz, integration_step, f"sensors.{stream}.rate_hz")
        self._rng = np.random.default_rng([STREAMS[stream], params.seed])
        self._bias_std = np.asarray(bias_std, dtype=float)
        self._keep = _gauss_markov_keep(self.period_steps * integration_step, params.bias_time_constant)
        self._bias = self._bias_std * self._rng.standard_normal(self._bias_std.shape)    # stationary start
        self._delay_ns = int(round(params.delay_s * 1e9))

    def _draw(self, noise_size):
        """(lost, unit normals) for one measurement, and the bias it carries (advanced after it)."""
        lost = self._rng.random() < self.params.dropout_probability
        white = self._rng.standard_normal(noise_size)
        bias = self._bias
        self._bias = self._keep * bias + math.sqrt(1.0 - self._keep ** 2) * self._bias_std * \
            self._rng.standard_normal(self._bias_std.shape)
        return lost, white, bias


class Imu(_Sensor):
    """The IMU's model (Fossen 2021, Ch. 14): omega_m = omega + b_g + w_g, f_m = R^T (a^n - g^n) + b_a + w_a,
    the attitude with white noise.

    Parameters
    ----------
    params : ImuParameters
    integration_step : float
        h [s].
    gravity : float
        g [m/s^2], the plant's (vehicle.gravity_mps2).

    Examples
    --------
    At rest and level, the specific force is the reaction to gravity, up (FRD's -z):

    >>> still = Imu(ImuParameters(gyro_bias=0.0, accelerometer_bias=0.0, accelerometer_noise_density=0.0),
    ...             integration_step=0.0125, gravity=9.8)
    >>> still.measure(0, np.zeros(6), np.zeros(6), np.zeros(3)).specific_force.tolist()
    [0.0, 0.0, -9.8]
    """

    def __init__(self, params: ImuParameters, integration_step, gravity):
        super().__init__(params, "imu", integration_step, [params.gyro_bias] * 3 + [params.accelerometer_bias] * 3)
        self._gravity = gravity
        self._attitude_std = np.asarray(params.attitude_noise)
        self._white_std = np.array([params.gyro_noise_std()] * 3 + [params.accelerometer_noise_std()] * 3)
        rate_variance = params.gyro_noise_std() ** 2 + params.gyro_bias ** 2
        force_variance = params.accelerometer_noise_std() ** 2 + params.accelerometer_bias ** 2
        self._variances = (np.square(self._attitude_std), np.full(3, rate_variance), np.full(3, force_variance))
        self._sums = np.zeros(9)        # output: mean: the step means since the last sample (rate, a, down)
        self._steps = 0

    def add_step(self, mean_acceleration, mean_down, mean_rate):
        """Take one integration step's means into the sample to come (`output: mean`; SubstepStates)."""
        self._sums += np.concatenate([mean_rate, mean_acceleration, mean_down])
        self._steps += 1

    def _period_means(self):
        """(rate, specific force) averaged over the steps since the last sample, f = mean(a) - g mean(R^T e_z)."""
        means = self._sums / self._steps
        self._sums, self._steps = np.zeros(9), 0
        return means[:3], means[3:6] - self._gravity * means[6:9]

    def specific_force(self, eta, acceleration):
        """f = a - g^b, FRD [m/s^2]: a the body origin's acceleration (SubstepStates), g^b = R^T [0, 0, g]."""
        gravity_body = rotation_zyx(*eta[3:6]).T @ np.array([0.0, 0.0, self._gravity])
        return acceleration - gravity_body

    def measure(self, stamp_ns, eta, nu, acceleration):
        """The IMU's output for the true motion at `stamp_ns`, or None if it is lost.

        Parameters
        ----------
        stamp_ns : int
            Its time [ns].
        eta, nu : ndarray, shape (6,)
            The true pose (NED, ZYX) and velocity over ground (FRD).
        acceleration : ndarray, shape (3,)
            The body origin's acceleration, FRD [m/s^2].

        Returns
        -------
        ImuMeasurement or None
            With `output: mean` the rate and the specific force are the means over the steps taken
            since the last sample (`add_step`), the attitude the one at the stamp.
        """
        if self.params.output == "mean":
            rate, force = self._period_means()
        else:
            rate, force = nu[3:], self.specific_force(eta, acceleration)
        lost, white, bias = self._draw(9)
        if lost:
            return None
        noise = white[3:] * self._white_std
        return ImuMeasurement(
            stamp_ns, stamp_ns + self._delay_ns, wrap_angle(eta[3:6] + white[:3] * self._attitude_std),
            rate + bias[:3] + noise[:3], force + bias[3:] + noise[3:], *self._variances)


class Dvl(_Sensor):
    """The DVL's model: the lever-armed velocity in dvl_link, bias and white noise.

    Parameters
    ----------
    params : DvlParameters
    integration_step : float
        h [s].

    Examples
    --------
    >>> ideal = Dvl(DvlParameters(noise=(0.0,) * 3, bias=(0.0,) * 3, mounting_position=(0.0,) * 3), 0.0125)
    >>> ideal.measure(0, np.array([0.5, 0.1, 0.0, 0.0, 0.0, 0.0])).velocity.tolist()    # FRD sway -> FLU -y
    [0.5, -0.1, 0.0]
    """

    def __init__(self, params: DvlParameters, integration_step):
        super().__init__(params, "dvl", integration_step, params.bias)
        self._noise_std = np.asarray(params.noise)
        self._variance = np.square(self._noise_std) + np.square(self._bias_std)

    def measure(self, stamp_ns, nu):
        """The ping's velocity for the true nu (FRD) at `stamp_ns`, or None if it is lost."""
        lost, white, bias = self._draw(3)
        if lost:
            return None
        velocity = self.params.velocity_in_dvl_frame(nu) + bias + white * self._noise_std
        return DvlMeasurement(stamp_ns, stamp_ns + self._delay_ns, velocity, self._variance)


class DepthSensor(_Sensor):
    """The depth sensor's model: p_atm + rho g z, an offset and white noise.

    Parameters
    ----------
    params : DepthParameters
    integration_step : float
        h [s].
    gravity : float
        g [m/s^2], the plant's.

    Examples
    --------
    >>> exact = DepthSensor(DepthParameters(noise=0.0), 0.0125, gravity=9.8)
    >>> exact.measure(0, np.array([0.0, 0.0, 10.0, 0.0, 0.0, 0.0])).pressure
    201775.0
    """

    def __init__(self, params: DepthParameters, integration_step, gravity):
        super().__init__(params, "depth", integration_step, [params.bias])
        self._gravity = gravity
        self._variance = params.noise ** 2 + params.bias ** 2

    def measure(self, stamp_ns, eta):
        """The reading for the true pose eta (NED) at `stamp_ns`, or None if it is lost."""
        lost, white, bias = self._draw(1)
        if lost:
            return None
        pressure = self.params.pressure(eta[2], self._gravity) + bias[0] + white[0] * self.params.noise
        return PressureMeasurement(stamp_ns, stamp_ns + self._delay_ns, float(pressure), self._variance)


class Usbl(_Sensor):
    """The USBL's model: the position in NED, noise growing with the slant range, late by rho / c + delay.

    Parameters
    ----------
    params : UsblParameters
    integration_step : float
        h [s].

    Examples
    --------
    >>> usbl = Usbl(UsblParameters(noise=0.0, noise_per_range=0.0), 0.0125)
    >>> fix = usbl.measure(0, np.array([40.0, 30.0, 0.0, 0.0, 0.0, 0.0]))    # 50 m from the transceiver
    >>> fix.position.tolist(), fix.slant_range, fix.arrival_ns                 # 50 / 1500 s + 0.5 s later
    ([40.0, 30.0, 0.0], 50.0, 533333333)
    """

    def __init__(self, params: UsblParameters, integration_step):
        bias_ned = enu_to_ned(params.bias)
        super().__init__(params, "usbl", integration_step, np.abs(bias_ned))
        self._transceiver = enu_to_ned(params.transceiver_position)

    def measure(self, stamp_ns, eta):
        """The fix of the true pose eta (NED) at `stamp_ns`; None if it is lost or out of range."""
        lost, white, bias = self._draw(3)
        slant_range = float(np.linalg.norm(eta[:3] - self._transceiver))
        if lost or slant_range > self.params.max_range:
            return None
        sigma = self.params.noise_std(slant_range)
        arrival = stamp_ns + int(round((self.params.delay_s + self.params.travel_time(slant_range)) * 1e9))
        return PositionFix(stamp_ns, arrival, eta[:3] + bias + white * sigma,
                           np.full(3, sigma ** 2) + np.square(self._bias_std), slant_range)


class NavigationSensors:
    """The sensors that are on, sampled over each sample's integration steps, handed over as they arrive.

    Parameters
    ----------
    config : NavigationSensorConfig
    sample_time : float
        Ts [s].
    integration_step : float
        h [s], dividing Ts.
    gravity : float
        g [m/s^2], the plant's.

    Examples
    --------
    A DVL at 5 Hz in a plant at 80 Hz and Ts = 0.1 s: a ping every other sample, 0.1 s late, so each
    handed over one sample after it was taken:

    >>> from auv_sim.simulator.plant import SubstepStates
    >>> sensors = NavigationSensors(NavigationSensorConfig(dvl=DvlParameters(enabled=True)), 0.1, 0.0125, 9.8)
    >>> still = SubstepStates(np.zeros((8, 6)), np.zeros((8, 6)), np.zeros((8, 3)))
    >>> [[m.stamp_ns for m in sensors.sample(k, still)] for k in range(5)]
    [[], [], [200000000], [], [400000000]]
    """

    def __init__(self, config: NavigationSensorConfig, sample_time, integration_step, gravity):
        self.sample_time = sample_time
        self.substeps = int(round(sample_time / integration_step))
        on = config.enabled()
        self.imu = Imu(on["imu"], integration_step, gravity) if "imu" in on else None
        self.dvl = Dvl(on["dvl"], integration_step) if "dvl" in on else None
        self.depth = DepthSensor(on["depth"], integration_step, gravity) if "depth" in on else None
        self.usbl = Usbl(on["usbl"], integration_step) if "usbl" in on else None
        self._pending = []          # (arrival_ns, order taken, measurement): taken, not yet handed over
        self._taken = 0

    def _measure(self, step, stamp, states, j):
        """Every measurement due at the integration step `step` (counted from t_0), the end of row j of `states`."""
        due = []
        eta, nu, acceleration = states.eta[j], states.nu[j], states.acceleration[j]
        if self.imu and self.imu.params.output == "mean":
            self.imu.add_step(states.mean_acceleration[j], states.mean_down[j], states.mean_rate[j])
        if self.imu and step % self.imu.period_steps == 0:
            due.append(self.imu.measure(stamp, eta, nu, acceleration))
        if self.dvl and step % self.dvl.period_steps == 0:
            due.append(self.dvl.measure(stamp, nu))
        if self.depth and step % self.depth.period_steps == 0:
            due.append(self.depth.measure(stamp, eta))
        if self.usbl and step % self.usbl.period_steps == 0:
            due.append(self.usbl.measure(stamp, eta))
        return [measurement for measurement in due if measurement is not None]

    def sample(self, k, states):
        """Measure over sample k's integration steps; what has arrived by its end, t_{k+1}.

        Parameters
        ----------
        k : int
            The sample just integrated, [t_k, t_{k+1}).
        states : SubstepStates
            The true motion at the end of each of its integration steps.

        Returns
        -------
        list of ImuMeasurement, DvlMeasurement, PressureMeasurement, PositionFix
            Every measurement (of this sample or an earlier one) whose arrival is at or before t_{k+1},
            in order of arrival (of sampling for equal arrivals; at one instant: IMU, DVL, depth, USBL).
        """
        start, end = sample_ns(k, self.sample_time), sample_ns(k + 1, self.sample_time)
        n = self.substeps
        for j in range(n):
            stamp = start + ((end - start) * (j + 1) + n // 2) // n
            for measurement in self._measure(k * n + j + 1, stamp, states, j):
                self._pending.append((measurement.arrival_ns, self._taken, measurement))
                self._taken += 1
        self._pending.sort(key=lambda entry: entry[:2])
        arrived = [entry for entry in self._pending if entry[0] <= end]
        self._pending = self._pending[len(arrived):]
        return [measurement for _, _, measurement in arrived]
