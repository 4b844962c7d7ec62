"""3-D line-of-sight guidance (paper Sec. 3.1), in the NED frame of the dynamics.

From the vehicle position and the active waypoint p (the paper's equation numbers)::

    psi_d = atan2(y_p - y, x_p - x)                                    eq. (6)
    (x_los, y_los) = (x, y) + rho_c (cos psi_d, sin psi_d)             eqs. (7a)-(7b): on the circle
    theta_0 = atan2(z_p - z, horizontal distance)                      eq. (10)
    z_los = z + tan(theta_0) rho_c                                     eq. (11)

the switching test inside the sphere of acceptance rho_s, eq. (12), and the orientation of the
current leg (previous waypoint, or the start, to p), eq. (13)::

    psi_p = atan2(dy, dx),  theta_p = -atan(dz / horizontal length),  roll 0.

The reference is y_ref = [x_los y_los z_los 0 theta_p psi_p], eq. (14), or with theta_p = 0 for a
vehicle flown level (`guidance.pitch_reference: level`, not in the paper: an ROV that climbs by heave;
the LOS point is the same). A waypoint is reached
inside the sphere of acceptance rho_s; after the last one the mission is complete
and the reference holds the destination.

Where the paper's formulas have no value the behaviour is defined here:

  * a waypoint straight above or below (zero horizontal distance): the LOS point is
    the waypoint's horizontal position, and z_los never passes the waypoint's depth
    (abs(z_los - z) <= abs(z_p - z), which also bounds tan(theta_0) rho_c near the axis);
  * a vertical leg: psi_p keeps the previous leg's heading (or the start heading);
    abs(theta_p) is limited to max_pitch_reference, away from the ZYX singularity.

Current-aware laws (`guidance.law`; `los` above is the paper's and the default). The paper's law
steers at the waypoint: its bearing is the LOS law psi_d = pi_h - atan(y_e / Delta) with the
lookahead Delta the distance still to go, so a drift that the MPC does not model (a current, or
this vehicle's sinking on a descending leg) leaves a cross- and vertical-track error that the law
never removes. `ilos` and `alos` use the errors of the vehicle from the leg, in the path frame of
Fossen & Aguiar (2024), e = R_y(pi_v)^T R_z(pi_h)^T (p - p_start) = [x_e y_e z_e] with
pi_h = psi_p and pi_v the leg's flight-path angle (theta_p before its limit), a constant
lookahead Delta_h, Delta_v [m], and a state per plane that the laws integrate once per sample Ts::

  ILOS, Borhaug, Pavlov & Pettersen (2008) with Fossen's (2021, Handbook Ch. 12) anti-windup
  form, in both planes (y_int, z_int in m):
    chi_d   = pi_h - atan((y_e + kappa y_int) / Delta_h),   y_int' = Delta_h y_e / (Delta_h^2 + (y_e + kappa y_int)^2)
    gamma_d = pi_v + atan((z_e + kappa z_int) / Delta_v),   z_int' = Delta_v z_e / (Delta_v^2 + (z_e + kappa z_int)^2)
  ALOS, Fossen (2023, IEEE TCST, 2-D) and Fossen & Aguiar (2024, Automatica, 3-D), the crab-angle
  estimates projected onto |beta_hat|, |alpha_hat| <= M [rad; gamma in rad/(m s)]:
    chi_d   = pi_h - beta_hat - atan(y_e / Delta_h),    beta_hat'  = gamma_h Delta_h y_e / sqrt(Delta_h^2 + y_e^2)
    gamma_d = pi_v + alpha_hat + atan(z_e / Delta_v),   alpha_hat' = gamma_v Delta_v z_e / sqrt(Delta_v^2 + z_e^2)

Each state advances by forward Euler, x[k+1] = x[k] + Ts x'(e[k], x[k]), after the reference of
sample k is made with x[k] (Fossen's MSS ILOSpsi/ALOS3D do the same).

How they enter eq. (14): the course chi_d and the flight-path angle gamma_d (up positive) take
the places of the bearing psi_d and of -theta_0 in eqs. (7) and (11), so the LOS point is::

    (x_los, y_los, z_los) = (x + rho_c cos chi_d, y + rho_c sin chi_d, z - rho_c tan gamma_d),

abs(gamma_d) limited to max_pitch_reference, and the orientation reference stays the leg's,
[0 theta_p psi_p] of eq. (13) (theta_p = 0 flown level), as in the paper, where psi_d, too, enters the
LOS point only. The correction must move the LOS point: the MPC tracks the position, and a drift that its model does
not have leaves a lag behind the LOS point that only a point placed upstream removes. This
vehicle is fully actuated and needs no crab angle to hold a course; the laws' beta and alpha turn
the direction of the LOS point, where an underactuated vehicle would turn its nose (why the
angles are not turned too: docs/architecture.md, current-aware guidance).
Two cases fall back to the paper's reference, the states held: a leg steeper than
max_pitch_reference (the LOS point cannot climb as steeply as the leg), and a vehicle past its
waypoint along the leg without having entered its sphere (the constant lookahead would fly on
along the line; the paper's law turns back to the waypoint). The states are kept across waypoint
switches, as in Fossen's implementations: the drift they estimate belongs to the current and the
vehicle, not to the leg, and the laws converge from any initial estimate (ALOS: uniformly
semiglobally exponentially stable, Fossen & Aguiar), so a leg starts from the last estimate
rather than from zero; a new mission starts them at 0.
"""

import math
from dataclasses import dataclass

import numpy as np

from auv_msgs_py.core.frames import float_list
from auv_msgs_py.core.params import ConfigError, Section
from auv_msgs_py.core.tuning import Tuning

LAWS = ("los", "ilos", "alos")
PITCH_REFERENCES = ("leg", "level")     # guidance.pitch_reference: the leg's theta_p (eq. (13)), or 0
NO_STATE = (0.0, 0.0)       # the laws' states (horizontal, vertical) at a mission's start


@dataclass(frozen=True)
class LosParameters:
    """`guidance.*`: the LOS geometry, the law, and the current-aware laws' gains (module docstring).

    Attributes
    ----------
    circle_of_acceptance : float
        rho_c, the radius of the circle about the vehicle on which the LOS point lies, eqs. (7a)-(7b) [m].
    sphere_of_acceptance : float
        rho_s, the radius within which a waypoint is reached, eq. (12) [m].
    max_pitch_reference : float
        Bound on abs(theta_p) and, for ilos and alos, on abs(gamma_d) [rad] (read in degrees).
    law : str
        One of LAWS: "los" (the paper's, the default), "ilos" or "alos".
    pitch_reference : str
        One of PITCH_REFERENCES: "leg", the reference's pitch is the leg's theta_p (eq. (13), the
        paper's); "level", it is 0, for a vehicle that climbs by heave and keeps level (an ROV with
        vertical thrusters). The LOS point is the same either way.
    lookahead_horizontal, lookahead_vertical : float
        Delta_h and Delta_v of ilos and alos [m].
    kappa : float
        ILOS integral gain [-]. The update y_int' = Delta_h y_e / (Delta_h^2 + (y_e + kappa y_int)^2)
        (Fossen's form) has a dimensionless rate, so y_int [m] and kappa [-] hold with an implied
        factor of 1 m/s on it.
    gamma_horizontal, gamma_vertical : float
        ALOS adaptation gains gamma_h and gamma_v [rad/(m s)].
    max_estimate : float
        ALOS projection bound M on abs(beta_hat) and abs(alpha_hat) [rad] (read in degrees).
    sample_time : float
        Ts, the period of update(): the laws' states advance once per update [s].
    """

    circle_of_acceptance: float = 0.5      # rho_c, m
    sphere_of_acceptance: float = 3.0      # rho_s, m
    max_pitch_reference: float = np.radians(60.0)
    law: str = "los"                       # one of LAWS
    pitch_reference: str = "leg"           # one of PITCH_REFERENCES
    lookahead_horizontal: float = 3.0      # Delta_h, m (ilos, alos)
    lookahead_vertical: float = 3.0        # Delta_v, m (ilos, alos)
    kappa: float = 1.0                     # ILOS integral gain kappa, -
    gamma_horizontal: float = 0.11         # ALOS adaptation gain gamma_h, rad/(m s)
    gamma_vertical: float = 0.11           # ALOS adaptation gain gamma_v, rad/(m s)
    max_estimate: float = math.radians(30.0)   # ALOS projection bound M on |beta_hat|, |alpha_hat|, rad
    sample_time: float = 0.1               # Ts, s: the laws' states advance once per update

    def __post_init__(self):
        # The schema refuses these in a file; a LosParameters made in code is checked here, so that a misspelt
        # choice does not fly another law or reference.
        if self.law not in LAWS:
            raise ValueError(f"law: expected one of {', '.join(LAWS)}, got {self.law!r}")
        if self.pitch_reference not in PITCH_REFERENCES:
            raise ValueError(f"pitch_reference: expected one of {', '.join(PITCH_REFERENCES)}, got "
                             f"{self.pitch_reference!r}")

    @classmethod
    def from_section(cls, section: Section, sample_time):
        """Read `guidance.*` (lengths in m, angles in deg: converted to rad).

        Parameters
        ----------
        section : Section
            The `guidance` section of a parameter file.
        sample_time : float
            Ts of the control loop [s].

        Returns
        -------
        LosParameters
        """
        ilos, alos = section.section("ilos"), section.section("alos")
        params = cls(
            circle_of_acceptance=section.number("circle_of_acceptance_m"),
            sphere_of_acceptance=section.number("sphere_of_acceptance_m"),
            max_pitch_reference=np.radians(
                section.number("max_pitch_reference_deg")),
            law=section.text("law"),
            pitch_reference=section.text("pitch_reference"),
            lookahead_horizontal=section.number("lookahead_horizontal_m"),
            lookahead_vertical=section.number("lookahead_vertical_m"),
            kappa=ilos.number("kappa"),
            gamma_horizontal=alos.number("gamma_horizontal_radpms"),
            gamma_vertical=alos.number("gamma_vertical_radpms"),
            max_estimate=math.radians(alos.number("max_estimate_deg")),
            sample_time=sample_time,
        )
        ilos.finish()
        alos.finish()
        section.finish()
        return params


# The keys of `guidance.*` LosParameters reads (the others name the mission: read_mission's).
LOS_KEYS = ("circle_of_acceptance_m", "sphere_of_acceptance_m", "max_pitch_reference_deg", "law", "pitch_reference",
            "lookahead_horizontal_m", "lookahead_vertical_m", "ilos", "alos")


def guidance_tuning(parameters, sample_time, schedule=()):
    """The Tuning of the LOS parameters (auv_msgs_py.core.tuning), owned by the "guidance" node.

    Parameters
    ----------
    parameters : dict
        Dotted name -> value of the run (all but `guidance.*`'s LOS_KEYS are left out).
    sample_time : float
        Ts [s].
    schedule : sequence of ScheduledChange, optional
        The run's `simulation.parameter_schedule`.

    Returns
    -------
    Tuning
        Its reader gives LosParameters, checked as the run's were; LosGuidance.retune takes them.
    """
    def read(nested):
        return LosParameters.from_section(Section(nested).section("guidance"), sample_time)
    values = {name: value for name, value in parameters.items()
              if name.startswith("guidance.") and name.split(".")[1] in LOS_KEYS}
    return Tuning("guidance", values, read, schedule)


def parse_length(text, vehicle_length, field):
    """'0.75', 'L/4' or '0.25L' to metres; ConfigError naming `field` otherwise.

    Parameters
    ----------
    text : str or float
        Metres, 'L/k' (L divided by k) or 'kL' (k times L; 'L' alone is L); spaces ignored.
    vehicle_length : float
        L [m].
    field : str
        The parameter's name, for the error message.

    Returns
    -------
    float
        The length [m].

    Raises
    ------
    ConfigError
        When `text` is none of these forms (or divides by zero).
    """
    raw = str(text).strip().replace(" ", "")
    try:
        if raw.upper().startswith("L/"):
            return vehicle_length / float(raw[2:])
        if raw.upper().endswith("L"):
            return vehicle_length * float(raw[:-1] or 1.0)
        return float(raw)
    except (ValueError, ZeroDivisionError):
        raise ConfigError(f"{field}: expected metres or a fraction of L such as 'L/6', got {text!r}") from None


def leg_orientation(start, end, previous_yaw, max_pitch):
    """Pitch and yaw of a straight leg: the paper's eq. (13).

    Parameters
    ----------
    start, end : array_like, shape (3,)
        The leg's ends in NED [m].
    previous_yaw : float
        Heading kept when the leg is vertical (no horizontal direction) [rad].
    max_pitch : float
        Bound on abs(theta_p), away from the ZYX singularity [rad].

    Returns
    -------
    (theta_p, psi_p) : tuple of float
        theta_p = -atan(dz / horizontal length), clipped; psi_p = atan2(dy, dx) [rad].
    """
    delta = np.asarray(end) - np.asarray(start)
    horizontal = np.hypot(delta[0], delta[1])
    yaw = np.arctan2(delta[1], delta[0]) if horizontal > 1e-9 else previous_yaw
    pitch = -np.arctan2(delta[2], horizontal)
    return float(np.clip(pitch, -max_pitch, max_pitch)), float(yaw)


class LosGuidance:
    """Waypoint manager and LOS law; call update(eta) once per control sample.

    Parameters
    ----------
    params : LosParameters
        The law and its parameters.
    waypoints_ned : array_like, shape (n, 3)
        The mission's waypoints in NED [m], the last the destination (reshaped to (n, 3)).

    Attributes
    ----------
    waypoints : ndarray, shape (n, 3)
        The waypoints, NED [m].
    active : int
        Index of the waypoint being flown to; n once the mission is complete.
    reached : list of int
        Indices of the waypoints reached, in the order they were reached.
    state : tuple of 2 float
        The law's states (horizontal, vertical) the next update uses: ilos (y_int, z_int) [m],
        alos (beta_hat, alpha_hat) [rad]; (0, 0) under los.
    """

    def __init__(self, params: LosParameters, waypoints_ned):
        self.params = params
        self.set_mission(waypoints_ned)

    def retune(self, params: LosParameters):
        """Fly on with new radii, gains and pitch reference from the next update; the legs already planned, the
        waypoints reached and the laws' states stay (guidance.law and max_pitch_reference_deg,
        which the legs depend on, are not dynamic).

        Parameters
        ----------
        params : LosParameters
            From guidance_tuning's reader.
        """
        self.params = params

    def set_mission(self, waypoints_ned):
        """Replace the mission; the next update's position becomes the start of leg 0.

        Parameters
        ----------
        waypoints_ned : array_like, shape (n, 3)
            The new waypoints, NED [m] (reshaped to (n, 3)); the law's states restart at 0.
        """
        self.waypoints = np.array(waypoints_ned, dtype=float).reshape(-1, 3)
        self.active = 0
        self.reached = []            # indices, in the order they were reached
        self._legs = None            # per waypoint: (start point, theta_p, psi_p)
        # ilos: (y_int, z_int) [m]; alos: (beta_hat, alpha_hat) [rad]; what the next update uses.
        self.state = NO_STATE

    def resume(self, first_pose_ned, reached_count, state=NO_STATE):
        """Continue the mission as a guidance that started at `first_pose_ned` (eta of its first
        update), has reached the first `reached_count` waypoints and holds the law's `state`: the
        same legs, the same active waypoint, the same next reference (core.progress); all of
        them reached: the mission complete, holding the destination.

        Parameters
        ----------
        first_pose_ned : array_like, shape (6,)
            eta of the first update, NED [m] and ZYX [rad]; its position and yaw psi plan the legs.
        reached_count : int
            How many waypoints, from the first, were reached.
        state : array_like, shape (2,)
            The law's (horizontal, vertical) states: ilos [m], alos [rad]; NO_STATE by default.

        Raises
        ------
        ValueError
            When `reached_count` is negative or more than the mission's waypoints.
        """
        if not 0 <= reached_count <= len(self.waypoints):
            raise ValueError(f"{reached_count} waypoints reached of {len(self.waypoints)}")
        self._plan_legs(np.array(first_pose_ned[:3], dtype=float), float(first_pose_ned[5]))
        self.reached = list(range(reached_count))
        self.active = reached_count
        self.state = tuple(float(v) for v in state)

    @property
    def complete(self):
        return self.active >= len(self.waypoints)

    def active_leg(self):
        """(start, end) of the leg being flown (the last leg once complete), NED.

        Returns
        -------
        start, end : ndarray, shape (3,)
            The leg's ends, NED [m]; before the first update, which plans the legs, start is the
            waypoint itself.
        """
        index = min(self.active, len(self.waypoints) - 1)
        start = self._legs[index][0] if self._legs else self.waypoints[index]
        return start, self.waypoints[index]

    def _plan_legs(self, position, yaw):
        legs, start, previous_yaw = [], position.copy(), yaw
        for target in self.waypoints:
            pitch, leg_yaw = leg_orientation(start, target, previous_yaw, self.params.max_pitch_reference)
            legs.append((start, pitch, leg_yaw))
            start, previous_yaw = target, leg_yaw
        self._legs = legs

    def update(self, eta):
        """Switch waypoints (eq. (12)) and return this sample's reference (eq. (14)).

        Parameters
        ----------
        eta : array_like, shape (6,)
            The measured pose [x y z phi theta psi]: NED position [m], ZYX Euler angles [rad].

        Returns
        -------
        y_ref : ndarray, shape (6,)
            [x_los y_los z_los 0 theta_p psi_p] in NED [m] and [rad]; after the last waypoint,
            the destination with the last leg's orientation.
        """
        position = np.asarray(eta[:3], dtype=float)
        if self._legs is None:
            self._plan_legs(position, float(eta[5]))
        rho_s = self.params.sphere_of_acceptance
        while not self.complete and _distance(self.waypoints[self.active], position) <= rho_s:
            self.reached.append(self.active)
            self.active += 1
        if self.complete:
            _, pitch, yaw = self._legs[-1]
            return np.array([*self.waypoints[-1], 0.0, self._pitch_reference(pitch), yaw])
        start, pitch, yaw = self._legs[self.active]
        pitch = self._pitch_reference(pitch)
        target = self.waypoints[self.active]
        if self.params.law != "los":
            reference = self._current_aware_reference(position, start, target, pitch, yaw)
            if reference is not None:
                return reference
        return np.array([*self.los_point(position, target), 0.0, pitch, yaw])

    def _pitch_reference(self, leg_pitch):
        """The reference's pitch: the leg's theta_p (eq. (13)), or 0 for a vehicle flown level [rad]."""
        return 0.0 if self.params.pitch_reference == "level" else leg_pitch

    def _current_aware_reference(self, position, start, target, pitch, yaw):
        """The ILOS or ALOS reference of this sample (module docstring), the state advanced to the
        next sample's; None where the paper's reference is flown instead, the state held.

        Parameters
        ----------
        position : ndarray, shape (3,)
            The vehicle, NED [m].
        start, target : ndarray, shape (3,)
            The active leg's ends, NED [m].
        pitch, yaw : float
            The reference's pitch (the leg's theta_p, limited, or 0: guidance.pitch_reference) and
            psi_p = pi_h, eq. (13) [rad].

        Returns
        -------
        y_ref : ndarray, shape (6,) or None
            [x_los y_los z_los 0 theta_p psi_p], NED [m] and [rad].
        """
        p = self.params
        (x, y, z), (sx, sy, sz), (tx, ty, tz) = (float_list(v) for v in (position, start, target))
        dx, dy, dz = tx - sx, ty - sy, tz - sz
        path_pitch = -math.atan2(dz, math.hypot(dx, dy))        # pi_v, before its limit
        if abs(path_pitch) > p.max_pitch_reference:
            return None
        # e = R_y(pi_v)^T R_z(pi_h)^T (p - p_start): along-, cross- and vertical-track errors [m].
        ox, oy, oz = x - sx, y - sy, z - sz
        cos_h, sin_h, cos_v, sin_v = math.cos(yaw), math.sin(yaw), math.cos(path_pitch), math.sin(path_pitch)
        ahead = cos_h * ox + sin_h * oy
        cross = -sin_h * ox + cos_h * oy
        vertical = sin_v * ahead + cos_v * oz
        if cos_v * ahead - sin_v * oz >= math.sqrt(dx * dx + dy * dy + dz * dz):
            return None
        delta_h, delta_v, ts = p.lookahead_horizontal, p.lookahead_vertical, p.sample_time
        if p.law == "ilos":
            (y_int, z_int), kappa = self.state, p.kappa
            course = yaw - math.atan((cross + kappa * y_int) / delta_h)
            climb = path_pitch + math.atan((vertical + kappa * z_int) / delta_v)
            self.state = (y_int + ts * delta_h * cross / (delta_h ** 2 + (cross + kappa * y_int) ** 2),
                          z_int + ts * delta_v * vertical / (delta_v ** 2 + (vertical + kappa * z_int) ** 2))
        else:
            (beta_hat, alpha_hat), bound = self.state, p.max_estimate
            course = yaw - beta_hat - math.atan(cross / delta_h)
            climb = path_pitch + alpha_hat + math.atan(vertical / delta_v)
            beta_hat += ts * p.gamma_horizontal * delta_h * cross / math.hypot(delta_h, cross)
            alpha_hat += ts * p.gamma_vertical * delta_v * vertical / math.hypot(delta_v, vertical)
            self.state = (min(max(beta_hat, -bound), bound), min(max(alpha_hat, -bound), bound))
        rho_c, limit = p.circle_of_acceptance, p.max_pitch_reference
        climb = min(max(climb, -limit), limit)
        return np.array([x + rho_c * math.cos(course), y + rho_c * math.sin(course),
                         z - rho_c * math.tan(climb), 0.0, pitch, yaw])

    def los_point(self, position, target):
        """The LOS point: eqs. (6)-(7) horizontally, eqs. (10)-(11) in depth.

        Parameters
        ----------
        position, target : ndarray, shape (3,)
            The vehicle and the active waypoint, NED [m].

        Returns
        -------
        (x_los, y_los, z_los) : tuple of float
            On the circle of acceptance rho_c along the bearing psi_d; at the depth of the slope
            to the target (tan(theta_0) rho_c = rho_c dz / horizontal distance), never past the
            target's depth; straight above or below the target, its horizontal position [m].
        """
        rho_c = self.params.circle_of_acceptance
        (x, y, z), (tx, ty, tz) = float_list(position), float_list(target)
        dx, dy, dz = tx - x, ty - y, tz - z
        horizontal = float(np.hypot(dx, dy))
        if horizontal > 1e-9:
            bearing = np.arctan2(dy, dx)
            x_los = x + rho_c * float(np.cos(bearing))
            y_los = y + rho_c * float(np.sin(bearing))
            vertical, bound = rho_c * dz / horizontal, abs(dz)
            # np.clip's float on Python floats where a tie is between equal floats of one sign; its own at a zero bound.
            vertical = min(max(vertical, -bound), bound) if bound > 0.0 else float(np.clip(vertical, -bound, bound))
        else:
            x_los, y_los, vertical = tx, ty, dz
        return x_los, y_los, z + vertical


def _distance(point, position):
    """|point - position| as np.linalg.norm computes it (the square root of numpy's dot, whose summation is
    the BLAS's), without its per-call checks.

    Parameters
    ----------
    point, position : ndarray, shape (3,)
        NED [m].

    Returns
    -------
    float
        The distance [m].
    """
    offset = point - position
    return math.sqrt(offset.dot(offset))
