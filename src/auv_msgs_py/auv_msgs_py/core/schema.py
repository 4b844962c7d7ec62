"""Every parameter of the project, declared once: its type, unit, allowed range and meaning.

Its consumers are derived from this table, so that they cannot disagree:

* the cores' validation (`auv_msgs_py.core.params.Section` checks each value it reads
  against its declaration: the plain loop, the nodes after declaring, a parameter file);
* the ROS parameter descriptors of the nodes (`auv_msgs_py.ros.parameters`: type,
  description with unit and range, `floating_point_range` / `integer_range`);
* the documentation's parameter reference (docs/generate_reference.py).

Ranges are inclusive, as ROS's are. A value outside its range is refused the same way
everywhere: exit status 2 and a message naming the parameter, the value and the range.

Cross-field rules (Nu <= N, the integration step dividing Ts, a diagonal Q) stay with the
code that needs them; they are not ranges.
"""

import math
from dataclasses import dataclass, replace

# Quadratic-damping and added-mass derivatives of the vehicle file, Fossen's names and signs.
DAMPING_KEYS = ("Xuu", "Yvv", "Zww", "Yrr", "Zqq", "Mww", "Mqq", "Nvv", "Nrr", "Kpp")
ADDED_MASS_KEYS = ("Xud", "Yvd", "Zwd", "Kpd", "Mqd", "Nrd", "Yrd", "Zqd", "Mwd", "Nvd")

KINDS = ("number", "integer", "flag", "text", "vector", "schedule")


@dataclass(frozen=True)
class Declared:
    """One parameter: kind, unit, inclusive range [low, high] (None: unbounded but finite).

    For a vector, `length` is the number of elements (a tuple when several are allowed, None
    when any number of at least one is) and the range applies to each element. `dynamic`: the
    running nodes accept a change of it between two samples (DYNAMIC below); every other
    parameter is read-only once a node runs.

    Examples
    --------
    >>> radius = Declared("number", "a radius", "m", 0.0, 10.0)
    >>> radius.range_text(), radius.admits(10.0), radius.admits(10.5), radius.admits(float("nan"))
    ('in [0, 10] m', True, False, False)
    """

    kind: str
    description: str
    unit: str = "-"
    low: float = None
    high: float = None
    length: object = None
    choices: tuple = None       # text: the values allowed
    dynamic: bool = False       # writable on a running node (auv_msgs_py.core.tuning)

    def range_text(self):
        """'in [0.001, 10] s', 'one of mpc, pid' (or '' when unbounded): the words every refusal uses."""
        if self.choices:
            return "one of " + ", ".join(self.choices)
        if self.low is None and self.high is None:
            return ""
        low = "-inf" if self.low is None else _number_text(self.low)
        high = "inf" if self.high is None else _number_text(self.high)
        unit = "" if self.unit == "-" else f" {self.unit}"
        return f"in [{low}, {high}]{unit}"

    def admits(self, number):
        """True if a finite number lies within the range."""
        return (math.isfinite(number) and (self.low is None or number >= self.low)
                and (self.high is None or number <= self.high))


def _number_text(value):
    """An integer in full, a float in its shortest form."""
    return str(value) if isinstance(value, int) else f"{value:g}"


def _number(description, unit, low, high):
    return Declared("number", description, unit, low, high)


def _vector(description, unit, length, low=None, high=None):
    return Declared("vector", description, unit, low, high, length)


# The longest a navigation sensor's measurement waits between its stamp and its arrival (the plant keeps it
# that long at most): a sensor's delay, and a position fix's acoustic travel time with it, stay within it.
SENSOR_BUFFER_S = 10.0
# g_n, the g of a datasheet's ug (CGPM 1901): the unit the schema's accelerometer parameters are read in.
STANDARD_GRAVITY_MPS2 = 9.80665


def _sensor(name, rate, what):
    """What every navigation sensor declares (auv_sim.simulator.navigation_sensors): on, rate, delay, dropout, seed."""
    return {
        f"sensors.{name}.enabled": Declared("flag", f"{what}: measure and publish (off: nothing drawn, nothing "
                                                    "published)"),
        f"sensors.{name}.rate_hz": _number(f"{what}: measurements per second; on, its period must be a whole number "
                                           f"of plant.integration_step_s ({rate})", "Hz", 1e-3, 1e5),
        f"sensors.{name}.delay_s": _number(f"{what}: time from a measurement's stamp to its arrival (at most the "
                                           f"{SENSOR_BUFFER_S:g} s the plant keeps one)", "s", 0.0, SENSOR_BUFFER_S),
        f"sensors.{name}.dropout_probability": _number(f"{what}: chance a measurement is lost, independently each "
                                                       "time", "-", 0.0, 1.0),
        f"sensors.{name}.seed": Declared("integer", f"{what}: random seed of its errors (a stream of its own)", "-", 0,
                                         2**63 - 1),
    }


AUTHORS = ("a reproduction of the authors' simulation (ijimoh200/MPC-for-6DoF-AUVs, Chapter7), "
           "not physics: ")
BIG = 1e7       # a bound on magnitudes that no physical value of this vehicle comes near

PARAMETERS = {
    "sample_time_s": _number("control sample time Ts", "s", 1e-3, 10.0),
    "input_bound": _vector("|tau_i| bound per axis X Y Z K M N", "N, N m", 6, 1e-6, BIG),
    "vehicle.length_m": _number("vehicle length L", "m", 0.01, 100.0),
    "vehicle.width_m": _number("vehicle's overall width: with its length and height, the box the report and the "
                               "Foxglove layout draw it as (no part of its dynamics)", "m", 0.01, 100.0),
    "vehicle.height_m": _number("vehicle's overall height: with its length and width, the box the report and the "
                                "Foxglove layout draw it as (no part of its dynamics)", "m", 0.01, 100.0),
    "vehicle.weight_n": _number("weight W = m g of the vehicle", "N", 1e-3, BIG),
    "vehicle.buoyancy_n": _number("buoyancy B of the vehicle", "N", 1e-3, BIG),
    "vehicle.gravity_mps2": _number("gravitational acceleration g", "m/s^2", 0.1, 100.0),
    "vehicle.inertia_kgm2": _vector("inertia Ixx Iyy Izz about the point vehicle.inertia_about names", "kg m^2", 3,
                                    1e-6, BIG),
    "vehicle.inertia_about": Declared(
        "text", "origin: vehicle.inertia_kgm2 is about the body origin, as Naminow_AUV.m uses it (with the "
        "published values M_RB alone is indefinite); center_of_gravity: about the CG, moved to the origin by the "
        "parallel-axis theorem I_o = I_c - m S(r_g)^2 (M_RB > 0)", choices=("origin", "center_of_gravity")),
    "vehicle.center_of_gravity_m": _vector("centre of gravity in the body frame, FRD", "m", 3, -100.0, 100.0),
    "vehicle.center_of_buoyancy_m": _vector("centre of buoyancy in the body frame, FRD", "m", 3, -100.0, 100.0),
    **{f"vehicle.quadratic_damping.{key}": _number(f"quadratic damping derivative {key}, Fossen's sign", "SI",
                                                   -BIG, BIG) for key in DAMPING_KEYS},
    **{f"vehicle.added_mass.{key}": _number(f"added-mass derivative {key}, Fossen's sign", "SI", -BIG, BIG)
       for key in ADDED_MASS_KEYS},
    "vehicle.added_mass_sign": Declared(
        "text", "fossen: M_A = -[X_udot ...], M > 0; authors_code, " + AUTHORS + "M_A = +[X_udot ...] as in "
        "Naminow_AUV.m (M indefinite, reported, not refused)", choices=("fossen", "authors_code")),
    "vehicle.heave_restoring": Declared(
        "text", "fossen: -(W - B) cos(theta) cos(phi) in heave; authors_code, " + AUTHORS + "sin(phi) there, "
        "as in Naminow_AUV.m", choices=("fossen", "authors_code")),
    "vehicle.roll_damping": Declared(
        "text", "fossen: K_pp |p| p; authors_code, " + AUTHORS + "K_pp |q| p, as in Naminow_AUV.m",
        choices=("fossen", "authors_code")),
    "plant.integration_step_s": _number("RK4 step; divides Ts", "s", 1e-5, 10.0),
    "plant.initial_position_m": _vector("start position in map, ENU", "m", 3, -1e6, 1e6),
    "plant.initial_yaw_deg": _number("start heading in map, ENU yaw", "deg", -360.0, 360.0),
    "plant.model_error.mass_scale": _number("plant only: scale on the mass m (and weight W = m g)", "-", 0.1, 10.0),
    "plant.model_error.inertia_scale": _vector("plant only: scales on Ixx Iyy Izz, about the point "
                                               "vehicle.inertia_about names", "-", 3, 0.1, 10.0),
    "plant.model_error.added_mass_scale": _number("plant only: scale on every added-mass derivative", "-",
                                                  0.0, 10.0),
    "plant.model_error.damping_scale": _number("plant only: scale on every damping derivative", "-", 0.0, 10.0),
    "plant.model_error.center_of_gravity_offset_m": _vector("plant only: offset of the centre of gravity, FRD",
                                                            "m", 3, -1.0, 1.0),
    "plant.model_error.center_of_buoyancy_offset_m": _vector("plant only: offset of the centre of buoyancy, FRD",
                                                             "m", 3, -1.0, 1.0),
    "plant.model_error.buoyancy_offset_n": _number("plant only: offset on the buoyancy B (moves W - B)", "N",
                                                   -1e4, 1e4),
    "plant.current.speed_mps": _number("mean ocean-current speed (0 with no variation: no current)", "m/s",
                                       0.0, 5.0),
    "plant.current.direction_deg": _number("direction the current flows towards, map ENU heading", "deg",
                                           -360.0, 360.0),
    "plant.current.speed_std_mps": _number("stationary std of the speed's Gauss-Markov variation", "m/s", 0.0, 5.0),
    "plant.current.direction_std_deg": _number("stationary std of the direction's Gauss-Markov variation", "deg",
                                               0.0, 180.0),
    "plant.current.time_constant_s": _number("time constant 1/mu of the current's variation", "s", 1.0, 1e6),
    "plant.current.seed": Declared("integer", "random seed of the current's variation", "-", 0, 2**63 - 1),
    "plant.actuators.bound_scale": _vector("actuators deliver at most this share of input_bound, per axis", "-", 6,
                                           0.0, 1.0),
    "plant.actuators.time_constant_s": _vector("first-order actuator lag per axis (0: none)", "s", 6, 0.0, 100.0),
    "plant.actuators.failed_axis": Declared("integer", "axis stuck at zero from failure_time_s: 0..5 = X Y Z K M N, "
                                            "-1 none", "-", -1, 5),
    "plant.actuators.failure_time_s": _number("sim time the failed axis (or failed_thruster) stops delivering", "s",
                                              0.0, 1e7),
    "plant.actuators.thruster_loss_max": _number(
        "thrusters (vehicle.actuators.kind: thrusters): each delivers 1 - l_i of its thrust, l_i drawn uniformly in "
        "[0, this] per thruster by thruster_loss_seed (fouling, wear, a damaged propeller; 0: none)", "-", 0.0, 1.0),
    "plant.actuators.thruster_loss_seed": Declared("integer", "thrusters: random seed of the per-thruster losses", "-",
                                                   0, 2**63 - 1),
    "plant.actuators.failed_thruster": Declared("integer", "thrusters: the thruster (0-based, in the vehicle file's "
                                                "order) that delivers zero from failure_time_s; -1 none", "-", -1,
                                                1000),
    "sensors.odometry.position_noise_std_m": _vector("odometry white noise on position, map ENU", "m", 3, 0.0, 100.0),
    "sensors.odometry.attitude_noise_std_deg": _vector("odometry white noise on roll, pitch, yaw", "deg", 3,
                                                       0.0, 90.0),
    "sensors.odometry.linear_velocity_noise_std_mps": _vector("odometry white noise on linear velocity, FLU",
                                                              "m/s", 3, 0.0, 10.0),
    "sensors.odometry.angular_velocity_noise_std_degps": _vector("odometry white noise on angular velocity, FLU",
                                                                 "deg/s", 3, 0.0, 90.0),
    "sensors.odometry.position_bias_std_m": _vector("stationary std of the position bias (Gauss-Markov), map ENU",
                                                    "m", 3, 0.0, 100.0),
    "sensors.odometry.attitude_bias_std_deg": _vector("stationary std of the roll, pitch, yaw bias", "deg", 3,
                                                      0.0, 90.0),
    "sensors.odometry.bias_time_constant_s": _number("time constant of the bias", "s", 0.1, 1e6),
    "sensors.odometry.delay_samples": Declared("integer", "samples the odometry reaches the controllers late",
                                               "samples", 0, 1000),
    "sensors.odometry.seed": Declared("integer", "random seed of the navigation errors", "-", 0, 2**63 - 1),
    **_sensor("imu", "80 Hz at the presets' 0.0125 s", "IMU"),
    "sensors.imu.attitude_noise_std_deg": _vector("IMU: white noise on the AHRS's roll, pitch, yaw", "deg", 3,
                                                  0.0, 90.0),
    "sensors.imu.gyro_noise_density_degps_per_sqrt_hz": _number("IMU: gyro angle random walk (per-sample std: "
                                                                "it times sqrt(rate_hz))", "deg/s/sqrt(Hz)",
                                                                0.0, 10.0),
    "sensors.imu.gyro_bias_std_degph": _number("IMU: stationary std of each gyro axis's bias (Gauss-Markov)",
                                               "deg/h", 0.0, 1e5),
    "sensors.imu.accelerometer_noise_density_ug_per_sqrt_hz": _number(
        "IMU: accelerometer velocity random walk, in ug = 9.80665e-6 m/s^2 (per-sample std: it times sqrt(rate_hz))",
        "ug/sqrt(Hz)", 0.0, 1e5),
    "sensors.imu.accelerometer_bias_std_ug": _number("IMU: stationary std of each accelerometer axis's bias "
                                                     "(Gauss-Markov)", "ug", 0.0, 1e6),
    "sensors.imu.bias_time_constant_s": _number("IMU: time constant of the gyro and accelerometer biases", "s",
                                                0.1, 1e6),
    "sensors.imu.output": Declared(
        "text", "IMU: what each sample's rate and specific force are: point, their values at its stamp; mean, "
        "their means over the sample's period ending at its stamp (the velocity and angle increments over the "
        "period divided by it, as an IMU's decimation filter delivers them; navigation.imu_sample: mean takes them "
        "so)", choices=("point", "mean")),
    **_sensor("dvl", "5 Hz is 16 steps of 0.0125 s", "DVL"),
    "sensors.dvl.noise_std_mps": _vector("DVL: white noise on the velocity, per dvl_link axis", "m/s", 3, 0.0, 10.0),
    "sensors.dvl.bias_std_mps": _vector("DVL: stationary std of the velocity's bias (Gauss-Markov), per dvl_link "
                                        "axis", "m/s", 3, 0.0, 10.0),
    "sensors.dvl.bias_time_constant_s": _number("DVL: time constant of the bias", "s", 0.1, 1e6),
    "sensors.dvl.mounting_position_m": _vector("DVL: its origin (dvl_link's) in base_link, FLU: the lever arm "
                                               "r of v + omega x r", "m", 3, -100.0, 100.0),
    "sensors.dvl.mounting_rpy_deg": _vector("DVL: roll, pitch, yaw (ZYX) of dvl_link in base_link", "deg", 3,
                                            -360.0, 360.0),
    **_sensor("depth", "20 Hz is 4 steps of 0.0125 s", "depth sensor"),
    "sensors.depth.noise_std_pa": _number("depth sensor: white noise on the pressure", "Pa", 0.0, 1e6),
    "sensors.depth.bias_std_pa": _number("depth sensor: stationary std of the pressure's offset (Gauss-Markov)",
                                         "Pa", 0.0, 1e6),
    "sensors.depth.bias_time_constant_s": _number("depth sensor: time constant of the offset", "s", 0.1, 1e6),
    "sensors.depth.water_density_kgpm3": _number("depth sensor: water density rho of p = p_atm + rho g z",
                                                 "kg/m^3", 900.0, 1100.0),
    "sensors.depth.atmospheric_pressure_pa": _number("depth sensor: pressure p_atm at the surface", "Pa",
                                                     0.0, 2e5),
    **_sensor("usbl", "0.5 Hz is 160 steps of 0.0125 s", "USBL position fix"),
    "sensors.usbl.noise_std_m": _number("USBL: std sigma_0 of each axis's error at zero range (sigma = sigma_0 + "
                                        "k slant range)", "m", 0.0, 1e3),
    "sensors.usbl.noise_std_per_range": _number("USBL: growth k of each axis's error std per metre of slant range",
                                                "m/m", 0.0, 1.0),
    "sensors.usbl.bias_std_m": _vector("USBL: stationary std of the fix's bias (Gauss-Markov), map ENU", "m", 3,
                                       0.0, 1e3),
    "sensors.usbl.bias_time_constant_s": _number("USBL: time constant of the bias", "s", 0.1, 1e6),
    "sensors.usbl.transceiver_position_m": _vector("USBL: the transceiver's position in map, ENU", "m", 3, -1e6, 1e6),
    "sensors.usbl.sound_speed_mps": _number("USBL: speed of sound c; a fix arrives slant range / c + delay_s after "
                                            "its stamp", "m/s", 1000.0, 2000.0),
    "sensors.usbl.max_range_m": _number("USBL: slant range beyond which there is no fix; on, delay_s + max_range_m / "
                                        f"sound_speed_mps must stay within {SENSOR_BUFFER_S:g} s", "m", 1.0, 1e5),
    "waves.enabled": Declared("flag", "apply the wave disturbance"),
    "waves.seed": Declared("integer", "wave random seed", "-", 0, 2**63 - 1),
    "waves.shared_axes": Declared("flag", "one realisation on X, Y and Z, as in the paper"),
    "waves.damping_ratio": _number("wave filter damping ratio xi", "-", 1e-6, 10.0),
    "waves.peak_frequency_radps": _number("wave peak frequency w0", "rad/s", 1e-6, 100.0),
    "waves.gain": _number("wave filter gain Kw", "N", 0.0, 1e6),
    "waves.noise_std": _number("white-noise standard deviation", "-", 0.0, 1e6),
    "waves.bias_limit_n": _number("bias bound |d_i|", "N", 0.0, 1e6),
    "waves.bias_rate_std_n_per_sqrt_s": _number("Wiener bias increment intensity", "N/sqrt(s)", 0.0, 1e6),
    "guidance.mission_file": Declared("text", "mission YAML; a relative path names one auv_guidance ships",
                                      "path"),
    "guidance.mission_seed": Declared("integer", "0 flies guidance.mission_file; n > 0 the random mission of "
                                      "seed n within guidance.random_mission", "-", 0, 2**63 - 1),
    "guidance.random_mission.waypoints": Declared("integer", "waypoints of a random mission", "-", 1, 100),
    "guidance.random_mission.box_min_m": _vector("lower corner of the box a random mission stays in, ENU map",
                                                 "m", 3, -1e5, 1e5),
    "guidance.random_mission.box_max_m": _vector("upper corner of that box, ENU map", "m", 3, -1e5, 1e5),
    "guidance.random_mission.min_leg_m": _number("shortest leg of a random mission", "m", 0.1, 1e4),
    "guidance.random_mission.max_turn_deg": _number("largest turn between consecutive legs", "deg", 0.0, 180.0),
    "guidance.random_mission.max_climb_deg": _number("largest flight-path angle of a leg", "deg", 0.0, 90.0),
    "guidance.progress_file": Declared("text", "where the guidance node keeps its mission's progress "
                                       "(auv_guidance.core.progress): written as it flies, read when it starts, so "
                                       "a restarted node carries on; empty: none kept"),
    "guidance.circle_of_acceptance_m": _number("LOS circle of acceptance rho_c", "m", 1e-3, 1e3),
    "guidance.sphere_of_acceptance_m": _number("waypoint sphere of acceptance rho_s", "m", 1e-3, 1e3),
    "guidance.max_pitch_reference_deg": _number("limit on |theta_p|", "deg", 0.1, 85.0),
    "guidance.law": Declared("text", "LOS law: los, the paper's (steers at the waypoint); ilos, integral LOS "
                             "(Borhaug et al. 2008, Fossen's anti-windup form); alos, adaptive LOS (Fossen & Aguiar "
                             "2024): a constant lookahead, and a crab-angle correction per plane that removes the "
                             "cross- and vertical-track offset of an unmodelled drift (auv_guidance/core/los.py)",
                             choices=("los", "ilos", "alos")),
    "guidance.pitch_reference": Declared("text", "the reference's pitch: leg, the leg's theta_p (eq. (13), the "
                                         "paper's); level, 0, for a vehicle that climbs by heave and keeps level "
                                         "(an ROV); the LOS point is the same either way",
                                         choices=("leg", "level")),
    "guidance.lookahead_horizontal_m": _number("ilos, alos: lookahead distance Delta_h of the cross-track law", "m",
                                               0.1, 1e3),
    "guidance.lookahead_vertical_m": _number("ilos, alos: lookahead distance Delta_v of the vertical-track law", "m",
                                             0.1, 1e3),
    "guidance.ilos.kappa": _number("ilos: integral gain kappa (both planes; 0: the lookahead LOS alone)", "-",
                                   0.0, 100.0),
    "guidance.alos.gamma_horizontal_radpms": _number("alos: adaptation gain gamma_h of the horizontal crab angle",
                                                     "rad/(m s)", 0.0, 10.0),
    "guidance.alos.gamma_vertical_radpms": _number("alos: adaptation gain gamma_v of the vertical crab angle",
                                                   "rad/(m s)", 0.0, 10.0),
    "guidance.alos.max_estimate_deg": _number("alos: projection bound M on the crab-angle estimates", "deg",
                                              0.0, 89.0),
    "navigation.enabled": Declared(
        "flag", "the controllers and guidance fly on a navigation filter's estimate (an error-state Kalman filter "
        "propagated on sensors.imu, corrected by sensors.dvl, sensors.depth and sensors.usbl, each at its stamp; "
        "auv_guidance/core/navigator.py) instead of sensors.odometry; needs sensors.imu on (plain loop only)"),
    "navigation.imu_rate_hz": _number("navigation: the IMU's sample rate the filter expects (one sample's noise "
                                      "spreads over its period)", "Hz", 1e-3, 1e5),
    "navigation.dvl_bias_std_mps": _number(
        "navigation: the DVL's velocity bias the filter carries in its state, stationary std per axis of dvl_link "
        "(a first-order Gauss-Markov process; 0: not modelled, the DVL's errors taken as white; above 0 the DVL's "
        "reported covariance is taken to hold the bias's variance too, as sensors.dvl's does)", "m/s", 0.0, 10.0),
    "navigation.dvl_bias_time_constant_s": _number("navigation: time constant of the DVL's bias the filter carries",
                                                   "s", 0.1, 1e6),
    "navigation.imu_sample": Declared(
        "text", "navigation: what the filter takes an IMU sample for: point, the value at its stamp, held until "
        "the next sample; mean, the mean over the period ending at its stamp, applied over that period (an "
        "IMU of sensors.imu.output: mean)", choices=("point", "mean")),
    "navigation.gyro_noise_density_degps_per_sqrt_hz": _number("navigation: the gyro's angle random walk the filter "
                                                               "assumes", "deg/s/sqrt(Hz)", 0.0, 100.0),
    "navigation.accelerometer_noise_density_ug_per_sqrt_hz": _number(
        "navigation: the accelerometer's velocity random walk the filter assumes", "ug/sqrt(Hz)", 0.0, 1e6),
    "navigation.gyro_bias_random_walk_degph_per_sqrt_h": _number(
        "navigation: random walk of each gyro bias the filter assumes (a Gauss-Markov bias of std sigma_b and time "
        "constant T_b walks about sigma_b sqrt(2 / T_b))", "deg/h/sqrt(h)", 0.0, 1e6),
    "navigation.accelerometer_bias_random_walk_ug_per_sqrt_s": _number(
        "navigation: random walk of each accelerometer bias the filter assumes", "ug/sqrt(s)", 0.0, 1e6),
    "navigation.dvl_mounting_position_m": _vector("navigation: the DVL's origin in base_link, FLU (its lever arm)",
                                                  "m", 3, -100.0, 100.0),
    "navigation.dvl_mounting_rpy_deg": _vector("navigation: roll, pitch, yaw (ZYX) of the DVL's frame in base_link",
                                               "deg", 3, -360.0, 360.0),
    "navigation.depth_sensor_position_m": _vector("navigation: the pressure sensor's position in base_link, FLU",
                                                  "m", 3, -100.0, 100.0),
    "navigation.fix_position_m": _vector("navigation: the position fixes' transponder in base_link, FLU", "m", 3,
                                         -100.0, 100.0),
    "navigation.water_density_kgpm3": _number("navigation: water density rho of the depth z = (p - p_atm) / (rho g)",
                                              "kg/m^3", 900.0, 1100.0),
    "navigation.atmospheric_pressure_pa": _number("navigation: pressure p_atm at the surface", "Pa", 0.0, 2e5),
    "navigation.buffer_duration_s": _number("navigation: how far behind its newest event the filter keeps states, to "
                                            "fuse a late measurement where it belongs (an older one is refused)", "s",
                                            0.01, SENSOR_BUFFER_S),
    "navigation.initial_position_std_m": _number("navigation: std of the launch position the filter starts from, per "
                                                 "axis", "m", 1e-6, 1e4),
    "navigation.initial_velocity_std_mps": _number("navigation: std of the launch velocity, per axis", "m/s", 1e-6,
                                                   100.0),
    "navigation.initial_attitude_std_deg": _vector("navigation: std of the launch attitude about the body's x, y, z",
                                                   "deg", 3, 1e-6, 180.0),
    "navigation.initial_accelerometer_bias_std_ug": _number("navigation: std of the initial accelerometer bias",
                                                            "ug", 0.0, 1e6),
    "navigation.initial_gyro_bias_std_degph": _number("navigation: std of the initial gyro bias", "deg/h", 0.0, 1e6),
    "navigation.checkpoint_file": Declared("text", "where a lockstep navigation node keeps its filter and place "
                                           "in the chain (auv_guidance.core.navigation_checkpoint): written as it "
                                           "flies, read when it starts, so a respawned node carries on; empty: none "
                                           "kept"),
    "navigation.seed": Declared("integer", "navigation: random seed of the launch error the filter starts with "
                                "(drawn from its initial covariance)", "-", 0, 2**63 - 1),
    "controller.type": Declared("text", "the controller on the LOS reference: the minimax MPC (mpc.*) or "
                                "the PID baseline (controller.pid.*)", "-", choices=("mpc", "pid")),
    "controller.pid.natural_frequency_radps": _vector("PID: closed-loop natural frequency wn per axis, "
                                                      "surge sway heave roll pitch yaw", "rad/s", 6, 0.01, 20.0),
    "controller.pid.damping_ratio": _vector("PID: closed-loop damping ratio zeta per axis", "-", 6, 0.05, 5.0),
    "controller.pid.integral_time_s": _vector("PID: integral time Ti per axis (0: no integral action)", "s", 6,
                                              0.0, 1e4),
    "controller.observer.enabled": Declared("flag", "estimate the lumped force the model does not explain "
                                            "(disturbance observer) and cancel it in the feedforward, MPC or PID"),
    "controller.observer.bandwidth_radps": _vector("disturbance observer bandwidth omega per axis X Y Z K M N "
                                                   "(estimate lag 1/omega)", "rad/s", 6, 1e-3, 1e3),
    "controller.observer.delay_samples": Declared("integer", "disturbance observer: samples the odometry is late "
                                                  "(-1: sensors.odometry.delay_samples, in a scenario)", "samples",
                                                  -1, 1000),
    "controller.latency.enabled": Declared(
        "flag", "latency-aware control, MPC or PID: plan from the state predicted to the present, from each "
        "measurement's stamp through the inputs applied since, with the controller's model and the observer's "
        "estimate (a Smith predictor, auv_mpc/core/latency.py); the observer then pairs each measurement with the "
        "input at its own stamp (controller.observer.delay_samples -1 or 0; the plain loop, and the MPC node "
        "free-running, sil.lockstep: false, on odometry stamped with its time)"),
    "controller.latency.max_age_samples": Declared("integer", "latency-aware control: the oldest measurement "
                                                   "predicted over (an older one is refused)", "samples", 1, 1000),
    "controller.latency.integration_step_s": _number("latency-aware control: RK4 step of the prediction; divides Ts",
                                                     "s", 1e-5, 10.0),
    "controller.thruster_telemetry": Declared(
        "flag", "the MPC in thruster space learns from the thrusters which one stopped (one that delivers no "
        "thrust where 1 N or more was commanded, as an ESC reports its motor's speed) in the sample after, and "
        "plans without it: its limits zero, its share of the hold thrust given to the others, the sample's "
        "recorded input corrected (auv_mpc/core/thruster_faults.py; the plain loop, and the MPC node in lockstep, "
        "from /auv/thrust_applied)"),
    "controller.oracle": Declared("flag", "the controller is given the true plant: the model error applied to its "
                                  "model and chi at the velocity relative to the true current (plain loop only)"),
    "mpc.horizon": Declared("integer", "prediction horizon N", "samples", 1, 1000),
    "mpc.control_horizon": Declared("integer", "control horizon Nu (at most N)", "samples", 1, 1000),
    "mpc.q": _vector("Q: its diagonal x y z phi theta psi (6), or the 6x6 matrix row-major (36)",
                     "1/m^2, 1/rad^2", (6, 36), 0.0, 1e9),
    "mpc.r": _vector("diagonal of R on the velocity increments", "s^2/m^2, s^2/rad^2", 6, 1e-9, 1e9),
    "mpc.d_bar": _vector("disturbance bound on each predicted output", "m, rad", 6, 0.0, 1e3),
    "mpc.disturbance": Declared(
        "text", "worst_case: min over U of the max over |D| <= d_bar (the paper's minimax, eq. (26)); "
        "joint_min, " + AUTHORS + "min over U and D jointly, as fminimax over [U; D] in MM_MPC_Conf.m",
        choices=("worst_case", "joint_min")),
    "mpc.eps_abs": _number("OSQP absolute tolerance", "-", 1e-12, 1.0),
    "mpc.eps_rel": _number("OSQP relative tolerance", "-", 1e-12, 1.0),
    "mpc.max_iter": Declared("integer", "OSQP iteration limit", "-", 1, 10**7),
    "mpc.polishing": Declared("flag", "OSQP solution polishing"),
    "mpc.solver": Declared("text", "QP backend: osqp (ADMM, to eps_abs/eps_rel) or daqp (dual active set, exact)",
                           "-", choices=("osqp", "daqp")),
    "mpc.formulation": Declared(
        "text", "epigraph: the QP in the plan and one epigraph variable per predicted error, -t <= e <= t; "
        "condensed: the same minimax in the plan alone, solved on each cell of the errors' signs and the signs "
        "flipped until the sign rows' multipliers certify the optimum (auv_mpc/core/condensed.py; mpc.solver: "
        "daqp and mpc.disturbance: worst_case only)", choices=("epigraph", "condensed")),
    "mpc.daqp.primal_tolerance": _number("DAQP primal feasibility tolerance", "-", 1e-15, 1.0),
    "mpc.daqp.dual_tolerance": _number("DAQP dual feasibility tolerance", "-", 1e-15, 1.0),
    "simulation.t_max_s": _number("simulated time limit of a run (at least one sample)", "s", 1e-3, 1e7),
    "simulation.parameter_schedule": Declared(
        "schedule", "changes of dynamic parameters during the run: a list of {t_s: sim time [s], set: {dotted name: "
        "value}}, each applied at the first sample with t_k >= t_s, as a live change is (plain loop and nodes "
        "alike; auv_msgs_py.core.tuning); to a node, as its JSON text"),
    "sil.velocity_feedback": Declared(
        "text", "measured: the plant's velocity evolves by its dynamics; commanded, " + AUTHORS + "after each "
        "sample the plant's velocity is overwritten with the MPC's commanded velocity nu + dnu_0, at which "
        "the MPC also evaluates chi, as MM_MPC_Conf.m does (plain loop only)", choices=("measured", "commanded")),
    "sil.lockstep": Declared("flag", "plant waits for each wrench (true) or runs on a wall timer"),
    "sil.real_time_factor": _number("free-running speed, sim s per wall s", "-", 1e-3, 1e4),
    "sil.command_timeout_s": _number("wall time the MPC must be gone (no publisher, liveliness lost) before the "
                                     "zero-wrench fallback; a slow MPC is waited for", "s", 1e-4, 3600.0),
    "sil.resend_period_s": _number("wall time before the plant re-sends its state", "s", 1e-4, 3600.0),
    "sil.max_reference_age_s": _number("free-running: oldest reference the MPC uses", "s", 0.0, 3600.0),
    "sil.min_subscribers": Declared("integer", "plant holds t_0 until this many odometry subscribers", "-", 0, 1000),
    "sil.expected_readers": Declared(
        "text", "the readers each stream's writers wait for before a node answers its first sample (the plant "
        "closes the loop, guidance and the MPC answer; a respawned node likewise): `TOPIC=COUNT` pairs separated "
        "by spaces, as `auv-sil run` counts them (its nodes', monitor's and recorder's readers, so that no "
        "sample is published before they listen; auv_msgs_py.ros.qos); empty: wait for none"),
    "sil.tuning_file": Declared("text", "where the MPC or guidance node keeps the dynamic parameters it was tuned to "
                                "while it flies (auv_msgs_py.core.tuning): written at each change, read when it "
                                "starts, so that a respawned node flies on with them; empty: none kept"),
    "sil.exit_at_end": Declared("flag", "the plant node ends its process at the run's end (mission complete or "
                                "simulation.t_max_s), where it stops integrating, instead of idling there: "
                                "`ros2 launch auv_sim sil.launch.py` then ends with it"),
    "sil.shared_clock": Declared("flag", "lockstep: the plant announces its vehicle's sample time on its own clock "
                                 "topic instead of /clock, and publishes each sample once the graph's /clock has "
                                 "reached it (several vehicles on one clock: `auv-sil run --vehicles`, "
                                 "auv_sim.graph.shared_clock); false: the plant owns /clock"),
}


# What can change between two samples without rebuilding the world: the MPC's weights, bound, horizons
# and solver tolerances (its QP is rebuilt and set up again, its observer's state kept), the PID's
# gains (its integral kept), the observer's bandwidth, and the LOS radii, the reference's pitch and the
# current-aware laws' gains (the legs already planned stay: guidance.max_pitch_reference_deg and
# guidance.law do not change). Not the vehicle, the plant, the waves, the timing or which controller or solver flies.
DYNAMIC = (
    "mpc.q", "mpc.r", "mpc.d_bar", "mpc.horizon", "mpc.control_horizon", "mpc.eps_abs", "mpc.eps_rel",
    "mpc.max_iter", "mpc.polishing", "mpc.daqp.primal_tolerance", "mpc.daqp.dual_tolerance",
    "controller.pid.natural_frequency_radps", "controller.pid.damping_ratio", "controller.pid.integral_time_s",
    "controller.observer.bandwidth_radps",
    "guidance.circle_of_acceptance_m", "guidance.sphere_of_acceptance_m", "guidance.lookahead_horizontal_m",
    "guidance.lookahead_vertical_m", "guidance.pitch_reference", "guidance.ilos.kappa",
    "guidance.alos.gamma_horizontal_radpms", "guidance.alos.gamma_vertical_radpms", "guidance.alos.max_estimate_deg",
)
PARAMETERS = {name: replace(entry, dynamic=True) if name in DYNAMIC else entry for name, entry in PARAMETERS.items()}


# The parts of a vehicle description beyond the Naminow-D's: read by `VehicleParameters.from_section` where a
# vehicle file gives them, and absent from the shipped files (absent, each is the neutral value named, so that
# vehicle.yaml and every preset read as before). The plant and MPC nodes declare them typed and without a value
# (auv_msgs_py.ros.parameters), so that a vehicle file sets them there as it does in the plain loop. A vector of
# length None takes any number of elements (at least one): one or three per thruster.
VEHICLE_DESCRIPTION = {
    "vehicle.inertia_products_kgm2": _vector(
        "products of inertia Ixy Ixz Iyz about the point vehicle.inertia_about names, I = [[Ixx, -Ixy, -Ixz], "
        "[-Ixy, Iyy, -Iyz], [-Ixz, -Iyz, Izz]] (Fossen 2021, Ch. 3); absent: 0", "kg m^2", 3, -BIG, BIG),
    "vehicle.added_mass_matrix": _vector(
        "added-mass derivatives as the full 6x6 matrix [[X_udot, X_vdot, ...], ...], row-major, Fossen's sign, "
        "added to those of vehicle.added_mass (a vehicle described by its matrix gives those 0): M_A = -(sum), "
        "symmetric; absent: 0", "SI", 36, -BIG, BIG),
    "vehicle.linear_damping": _vector(
        "linear damping derivatives Xu Yv Zw Kp Mq Nr (6) or the 6x6 matrix row-major (36), Fossen's sign: "
        "D_L = -[...]; absent: none", "SI", (6, 36), -BIG, BIG),
    "vehicle.actuators.kind": Declared(
        "text", "generalized_force: the controller commands tau within input_bound (the default); thrusters: "
        "tau = B f from the thrusters vehicle.actuators.thruster_* describe", choices=("generalized_force",
                                                                                       "thrusters")),
    "vehicle.actuators.controlled_axes": Declared(
        "text", "thrusters: the axes the vehicle controls, letters of XYZKMN (B must have full rank on them); "
        "absent: XYZKMN"),
    "vehicle.actuators.thruster_positions_m": _vector(
        "thrusters: x y z of each thruster in turn, FRD from the body origin", "m", None, -100.0, 100.0),
    "vehicle.actuators.thruster_directions": _vector(
        "thrusters: the unit direction of each thruster's positive thrust in turn, FRD", "-", None, -1.0, 1.0),
    "vehicle.actuators.thruster_max_forward_n": _vector(
        "thrusters: the largest thrust along each thruster's direction", "N", None, 0.0, BIG),
    "vehicle.actuators.thruster_max_reverse_n": _vector(
        "thrusters: the largest reverse thrust of each thruster, as a signed thrust (<= 0)", "N", None, -BIG, 0.0),
    "vehicle.actuators.thruster_time_constants_s": _vector(
        "thrusters: first-order lag of each thruster's thrust (0: none)", "s", None, 0.0, 100.0),
}


def declared(name):
    """The declaration of a dotted parameter name; KeyError for an undeclared one.

    Examples
    --------
    >>> entry = declared("guidance.circle_of_acceptance_m")
    >>> entry.kind, entry.range_text(), entry.dynamic         # writable while a run flies
    ('number', 'in [0.001, 1000] m', True)
    >>> declared("guidance.circle_of_acceptance")
    Traceback (most recent call last):
    ...
    KeyError: 'parameter guidance.circle_of_acceptance is not declared in auv_msgs_py.core.schema'
    """
    try:
        return PARAMETERS[name] if name in PARAMETERS else VEHICLE_DESCRIPTION[name]
    except KeyError:
        raise KeyError(f"parameter {name} is not declared in auv_msgs_py.core.schema") from None
