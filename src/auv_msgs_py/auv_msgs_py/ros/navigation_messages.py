"""The navigation sensors' measurements as REP 103/105 messages, and back, checked.

The plant node publishes what auv_sim.simulator.navigation_sensors measures, in the dynamics'
frames there (NED, FRD, ZYX angles), as standard messages: sensor_msgs/Imu in base_link (the IMU
sits at the body origin), geometry_msgs/TwistWithCovarianceStamped in dvl_link,
sensor_msgs/FluidPressure in base_link, geometry_msgs/PoseWithCovarianceStamped in map (ENU).
Each header.stamp is the time the measurement was taken, not the time it was sent. Each
covariance is diagonal and holds the variances of the measurement's errors (noise plus the bias's
stationary variance); what a message has room for but the sensor does not measure (a DVL's angular
velocity, a position fix's orientation) is zero with UNMEASURED_VARIANCE. A standard deviation has
no sign, so the variances of roll, pitch and yaw and of FRD's axes are FLU's as they are.

The readers check a message as auv_msgs_py.ros.conversions checks the loop's own (finite values,
within the physical bounds, the expected frame), raise BadMessage naming the field, and return the
measurement in the dynamics' frames: what a navigation filter's node hands its core.
"""

import numpy as np
from diagnostic_msgs.msg import DiagnosticStatus
from geometry_msgs.msg import PoseWithCovarianceStamped, TwistWithCovarianceStamped
from sensor_msgs.msg import FluidPressure, Imu, TimeReference

from auv_msgs_py.core.bounds import ANGULAR_VELOCITY_LIMIT_RADPS, LINEAR_VELOCITY_LIMIT_MPS, POSITION_LIMIT_M
from auv_msgs_py.core.frames import (
    BODY_FRAME,
    DVL_FRAME,
    MAP_FRAME,
    enu_to_ned,
    eta_to_pose_enu,
    flu_to_frd,
    frd_to_flu,
    ned_to_enu,
    pose_enu_to_eta,
)
from auv_msgs_py.ros.conversions import (
    HARDWARE_ID,
    BadMessage,
    _finite,
    _frame,
    _quaternion,
    _set_xyz,
    _xyz,
    stamp_ns,
    time_msg,
)
from auv_msgs_py.ros.wire import diagnostic_array_data, read_diagnostic_array

# The variance of what a message carries but the sensor does not measure [rad^2, rad^2/s^2]:
# a standard deviation of 1000, nothing known.
UNMEASURED_VARIANCE = 1.0e6


def _diagonal(variances, size):
    """A size x size row-major covariance with `variances` on its diagonal."""
    values = [0.0] * (size * size)
    values[::size + 1] = [float(v) for v in variances]
    return values


def _variances(covariance, size, field, count=None):
    """The first `count` diagonal entries of a row-major covariance, checked finite and >= 0."""
    values = _finite(list(covariance)[::size + 1][:count or size], field)
    if any(value < 0.0 for value in values):
        raise BadMessage(field, f"a negative variance ({values})", "negative variance")
    return np.array(values)


def imu_msg(stamp, attitude, angular_rate, specific_force, attitude_variance, angular_rate_variance,
            specific_force_variance):
    """sensor_msgs/Imu in base_link from an IMU measurement in NED/FRD.

    Parameters
    ----------
    stamp : int
        When it was taken [ns].
    attitude : array_like, shape (3,)
        Roll, pitch, yaw of FRD in NED [rad]: the orientation of base_link in map.
    angular_rate, specific_force : array_like, shape (3,)
        FRD [rad/s], [m/s^2]; carried in FLU (at rest the specific force is +g on z).
    attitude_variance, angular_rate_variance, specific_force_variance : array_like, shape (3,)
        The variances of their errors [rad^2, rad^2/s^2, m^2/s^4].

    Returns
    -------
    Imu
    """
    msg = Imu()
    msg.header.stamp = time_msg(stamp)
    msg.header.frame_id = BODY_FRAME
    _, quaternion = eta_to_pose_enu([0.0, 0.0, 0.0, *attitude])
    msg.orientation.x, msg.orientation.y, msg.orientation.z, msg.orientation.w = (float(q) for q in quaternion)
    msg.orientation_covariance = _diagonal(attitude_variance, 3)
    _set_xyz(msg.angular_velocity, frd_to_flu(angular_rate))
    msg.angular_velocity_covariance = _diagonal(angular_rate_variance, 3)
    _set_xyz(msg.linear_acceleration, frd_to_flu(specific_force))
    msg.linear_acceleration_covariance = _diagonal(specific_force_variance, 3)
    return msg


def imu_from_msg(msg):
    """An Imu message back in the dynamics' frames, checked.

    Returns
    -------
    stamp : int
        [ns].
    attitude : ndarray, shape (3,)
        Roll, pitch, yaw of FRD in NED [rad].
    angular_rate, specific_force : ndarray, shape (3,)
        FRD [rad/s], [m/s^2].
    variances : tuple of 3 ndarray, shape (3,)
        Of the attitude, the rate and the specific force.

    Raises
    ------
    BadMessage
        Naming the field that is not finite, out of bounds, a zero quaternion or another frame.
    """
    _frame(msg.header.frame_id, BODY_FRAME)
    orientation = msg.orientation
    quaternion = _quaternion([orientation.x, orientation.y, orientation.z, orientation.w], "orientation")
    rate = _finite(_xyz(msg.angular_velocity), "angular_velocity", ANGULAR_VELOCITY_LIMIT_RADPS, "rad/s")
    force = _finite(_xyz(msg.linear_acceleration), "linear_acceleration")
    variances = (_variances(msg.orientation_covariance, 3, "orientation_covariance"),
                 _variances(msg.angular_velocity_covariance, 3, "angular_velocity_covariance"),
                 _variances(msg.linear_acceleration_covariance, 3, "linear_acceleration_covariance"))
    attitude = pose_enu_to_eta([0.0, 0.0, 0.0], quaternion)[3:]
    return stamp_ns(msg.header.stamp), attitude, flu_to_frd(rate), flu_to_frd(force), variances


def dvl_msg(stamp, velocity, variance):
    """geometry_msgs/TwistWithCovarianceStamped in dvl_link from a DVL ping.

    Parameters
    ----------
    stamp : int
        When it was pinged [ns].
    velocity : array_like, shape (3,)
        The DVL's velocity over ground in dvl_link [m/s].
    variance : array_like, shape (3,)
        Its error's variance per axis [m^2/s^2].

    Returns
    -------
    TwistWithCovarianceStamped
        The angular velocity zero, with UNMEASURED_VARIANCE.
    """
    msg = TwistWithCovarianceStamped()
    msg.header.stamp = time_msg(stamp)
    msg.header.frame_id = DVL_FRAME
    _set_xyz(msg.twist.twist.linear, velocity)
    msg.twist.covariance = _diagonal([*variance, *[UNMEASURED_VARIANCE] * 3], 6)
    return msg


def dvl_from_msg(msg):
    """A DVL message back: (stamp [ns], velocity in dvl_link [m/s] (3,), variance [m^2/s^2] (3,)), checked."""
    _frame(msg.header.frame_id, DVL_FRAME)
    velocity = _finite(_xyz(msg.twist.twist.linear), "twist.twist.linear", LINEAR_VELOCITY_LIMIT_MPS, "m/s")
    return stamp_ns(msg.header.stamp), np.array(velocity), _variances(msg.twist.covariance, 6, "twist.covariance", 3)


def pressure_msg(stamp, pressure, variance):
    """sensor_msgs/FluidPressure in base_link: the absolute pressure [Pa] at the body origin, its variance [Pa^2]."""
    msg = FluidPressure()
    msg.header.stamp = time_msg(stamp)
    msg.header.frame_id = BODY_FRAME
    msg.fluid_pressure = float(pressure)
    msg.variance = float(variance)
    return msg


def pressure_from_msg(msg):
    """A FluidPressure message back: (stamp [ns], pressure [Pa], variance [Pa^2]), checked."""
    _frame(msg.header.frame_id, BODY_FRAME)
    pressure, variance = _finite([msg.fluid_pressure, msg.variance], "fluid_pressure")
    if variance < 0.0:
        raise BadMessage("variance", f"negative ({variance})", "negative variance")
    return stamp_ns(msg.header.stamp), pressure, variance


def position_fix_msg(stamp, position, variance):
    """geometry_msgs/PoseWithCovarianceStamped in map from a position fix in NED.

    Parameters
    ----------
    stamp : int
        The position's time, when the vehicle replied [ns]; the message goes out when the fix arrives.
    position : array_like, shape (3,)
        NED [m]; carried in ENU.
    variance : array_like, shape (3,)
        Its error's variance per NED axis [m^2]; carried in ENU's order.

    Returns
    -------
    PoseWithCovarianceStamped
        The orientation the identity, with UNMEASURED_VARIANCE.
    """
    msg = PoseWithCovarianceStamped()
    msg.header.stamp = time_msg(stamp)
    msg.header.frame_id = MAP_FRAME
    _set_xyz(msg.pose.pose.position, ned_to_enu(position))
    msg.pose.pose.orientation.w = 1.0
    north, east, down = (float(v) for v in variance)
    msg.pose.covariance = _diagonal([east, north, down, *[UNMEASURED_VARIANCE] * 3], 6)
    return msg


def position_fix_from_msg(msg):
    """A position-fix message back: (stamp [ns], position NED [m] (3,), variance per NED axis [m^2] (3,)), checked."""
    _frame(msg.header.frame_id, MAP_FRAME)
    position = _finite(_xyz(msg.pose.pose.position), "pose.pose.position", POSITION_LIMIT_M, "m")
    east, north, down = _variances(msg.pose.covariance, 6, "pose.covariance", 3)
    return stamp_ns(msg.header.stamp), enu_to_ned(position), np.array([north, east, down])


# The lockstep chain with navigation (auv_msgs_py.ros.topics: SENSOR_HANDOVER, NAVIGATION_EPOCH). DDS orders
# the samples of one topic, not those of several: the handover names what a sample brought on every
# sensor topic, so that the navigation node fuses exactly that, in the plant's order, however the
# topics interleave on their way.
HANDOVER_STATUS = "sensors"
EPOCH_SOURCE = "navigation"


def handover_data(stamp, entries):
    """The plant's handover of sample `stamp` [ns], a diagnostic_msgs/DiagnosticArray, serialized.

    Parameters
    ----------
    stamp : int
        The sample's time [ns].
    entries : sequence of (str, int)
        The measurements handed over since the sample before, in the order the plant measured them:
        each its topic and its header.stamp [ns].
    """
    values = {str(index): f"{topic} {measured}" for index, (topic, measured) in enumerate(entries)}
    return diagnostic_array_data(stamp, [(DiagnosticStatus.OK, HANDOVER_STATUS, f"{len(entries)} measurements",
                                          HARDWARE_ID, values)])


def read_handover(data):
    """(sample stamp [ns], [(topic, stamp [ns])] in order) of a serialized handover; BadMessage naming the
    field for any other."""
    stamp, statuses = read_diagnostic_array(data)
    if len(statuses) != 1 or statuses[0].name != HANDOVER_STATUS:
        raise BadMessage("status", f"not one '{HANDOVER_STATUS}' status", "not a handover")
    values = statuses[0].values
    entries = []
    for index in range(len(values)):
        topic, _, measured = values.get(str(index), "").partition(" ")
        if not topic or not measured.isdigit():
            raise BadMessage(f"status[0].values[{index}]", f"{values.get(str(index))!r} is not 'topic stamp_ns'",
                             "not a handover")
        entries.append((topic, int(measured)))
    return stamp, entries


def epoch_msg(stamp, estimate_stamp):
    """sensor_msgs/TimeReference: the estimate stamped `estimate_stamp` [ns] serves the sample `stamp` [ns]."""
    msg = TimeReference(source=EPOCH_SOURCE)
    msg.header.stamp = time_msg(stamp)
    msg.time_ref = time_msg(estimate_stamp)
    return msg


def epoch_from_msg(msg):
    """(sample stamp [ns], estimate stamp [ns]) of a TimeReference, checked: the estimate is not of the future."""
    present, estimate = stamp_ns(msg.header.stamp), stamp_ns(msg.time_ref)
    if estimate > present:
        raise BadMessage("time_ref", f"{estimate * 1e-9:.3f} s is after the sample's {present * 1e-9:.3f} s",
                         "in the future")
    return present, estimate
