"""3-D line-of-sight guidance (paper Sec. 3.1), in the NED frame of the dynamics.

From the vehicle position and the active waypoint p (the paper's equation numbers):
    psi_d = atan2(y_p - y, x_p - x)                                    eq. (6)
    (x_los, y_los) = (x, y) + rho_c (cos psi_d, sin psi_d)             eqs. (7a)-(7b): on the circle
    theta_0 = atan2(z_p - z, horizontal distance)                      eq. (10)
    z_los = z + tan(theta_0) rho_c                                     eq. (11)
the switching test inside the sphere of acceptance rho_s, eq. (12), and the orientation of the
current leg (previous waypoint, or the start, to p), eq. (13):
    psi_p = atan2(dy, dx),  theta_p = -atan(dz / horizontal length),  roll 0.
The reference is y_ref = [x_los y_los z_los 0 theta_p psi_p], eq. (14). A waypoint is reached
inside the sphere of acceptance rho_s; after the last one the mission is complete
and the reference holds the destination.

Where the paper's formulas have no value the behaviour is defined here:
  * a waypoint straight above or below (zero horizontal distance): the LOS point is
    the waypoint's horizontal position, and z_los never passes the waypoint's depth
    (|z_los - z| <= |z_p - z|, which also bounds tan(theta_0) rho_c near the axis);
  * a vertical leg: psi_p keeps the previous leg's heading (or the start heading);
    |theta_p| is limited to max_pitch_reference, away from the ZYX singularity.
"""

from dataclasses import dataclass

import numpy as np

from auv_msgs_py.core.params import ConfigError, Section


@dataclass(frozen=True)
class LosParameters:
    circle_of_acceptance: float = 0.5      # rho_c, m
    sphere_of_acceptance: float = 3.0      # rho_s, m
    max_pitch_reference: float = np.radians(60.0)

    @classmethod
    def from_section(cls, section: Section):
        params = cls(
            circle_of_acceptance=section.number("circle_of_acceptance_m"),
            sphere_of_acceptance=section.number("sphere_of_acceptance_m"),
            max_pitch_reference=np.radians(
                section.number("max_pitch_reference_deg")),
        )
        section.finish()
        return params


def parse_length(text, vehicle_length, field):
    """'0.75', 'L/4' or '0.25L' to metres; ConfigError naming `field` otherwise."""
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
        Bound on |theta_p|, away from the ZYX singularity [rad].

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
    """Waypoint manager and LOS law; call update(eta) once per control sample."""

    def __init__(self, params: LosParameters, waypoints_ned):
        self.params = params
        self.set_mission(waypoints_ned)

    def set_mission(self, waypoints_ned):
        """Replace the mission; the next update's position becomes the start of leg 0."""
        self.waypoints = np.array(waypoints_ned, dtype=float).reshape(-1, 3)
        self.active = 0
        self.reached = []            # indices, in the order they were reached
        self._legs = None            # per waypoint: (start point, theta_p, psi_p)

    def resume(self, first_pose_ned, reached_count):
        """Continue the mission as a guidance that started at `first_pose_ned` (eta of its first
        update) and has reached the first `reached_count` waypoints: the same legs, the same
        active waypoint (core.progress); all of them: the mission complete, holding the destination."""
        if not 0 <= reached_count <= len(self.waypoints):
            raise ValueError(f"{reached_count} waypoints reached of {len(self.waypoints)}")
        self._plan_legs(np.array(first_pose_ned[:3], dtype=float), float(first_pose_ned[5]))
        self.reached = list(range(reached_count))
        self.active = reached_count

    @property
    def complete(self):
        return self.active >= len(self.waypoints)

    def active_leg(self):
        """(start, end) of the leg being flown (the last leg once complete), NED."""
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
        while not self.complete and np.linalg.norm(self.waypoints[self.active] - position) <= rho_s:
            self.reached.append(self.active)
            self.active += 1
        if self.complete:
            _, pitch, yaw = self._legs[-1]
            return np.array([*self.waypoints[-1], 0.0, pitch, yaw])
        _, pitch, yaw = self._legs[self.active]
        return np.array([*self.los_point(position, self.waypoints[self.active]), 0.0, pitch, yaw])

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
        dx, dy, dz = target - position
        horizontal = np.hypot(dx, dy)
        if horizontal > 1e-9:
            bearing = np.arctan2(dy, dx)
            x_los = position[0] + rho_c * np.cos(bearing)
            y_los = position[1] + rho_c * np.sin(bearing)
            vertical = np.clip(rho_c * dz / horizontal, -abs(dz), abs(dz))
        else:
            x_los, y_los, vertical = target[0], target[1], dz
        return x_los, y_los, position[2] + vertical
