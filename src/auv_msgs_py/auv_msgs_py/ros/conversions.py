"""numpy <-> ROS messages: the checks every node applies to what it receives, and the messages
built as objects (times, the mission's Path, the mission status, the diagnostics' values).

Incoming: a message's fields are checked one by one; anything unusable (NaN/inf, a zero-norm
quaternion, an unexpected frame_id) raises BadMessage naming the field, so that the node can
drop it, say why, and count it. The lockstep loop's own messages (odometry, reference, wrench)
travel as CDR bytes, written and read by auv_msgs_py.ros.wire with these same checks; outgoing,
the dynamics' NED/FRD quantities become REP 103/105 messages (map ENU, base_link FLU).
"""

import math
from dataclasses import dataclass

import numpy as np
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticStatus, KeyValue
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Path

from auv_msgs_py.core.bounds import (
    ANGULAR_VELOCITY_LIMIT_RADPS,
    FORCE_LIMIT_N,
    LINEAR_VELOCITY_LIMIT_MPS,
    POSITION_LIMIT_M,
)
from auv_msgs_py.core.clock import stamp_parts
from auv_msgs_py.core.frames import (
    BODY_FRAME,
    MAP_FRAME,
    body_6d_flu_to_frd,
    pose_enu_to_eta,
    state_from_enu_flu,
)

# How a node reports the messages it refused, on /diagnostics: `drop TOPIC | REASON` = its
# cumulative count, and the stamp of its first refusal (auv_sim.recording.run_assembler reads them back).
DROP_PREFIX = "drop "
FIRST_DROP_KEY = "dropped.first_stamp_ns"


class BadMessage(ValueError):
    """A received message that cannot be used; `field` names the offending field.

    `kind` is a short fixed category (not finite, out of bounds, ...): with the field it is
    the reason a drop is counted under, so that counts do not split on the offending values.
    """

    def __init__(self, field, problem, kind=None):
        super().__init__(f"{field}: {problem}")
        self.field = field
        self.reason = f"{field}: {kind or problem}"


# The largest mission a Path may carry: a 10,000-pose Path at 5 Hz slowed the graph tenfold.
MAX_MISSION_WAYPOINTS = 1000


def time_msg(nanoseconds):
    sec, nanosec = stamp_parts(nanoseconds)
    return Time(sec=sec, nanosec=nanosec)


def stamp_ns(stamp):
    return stamp.sec * 1_000_000_000 + stamp.nanosec


def _finite(values, field, limit=None, unit=""):
    """Finite values, each within +-limit (the declared physical bounds of auv_msgs_py.core.bounds),
    as a list of floats. Checked on the Python floats: for 3 or 4 values that is several times
    quicker than numpy's reductions, and every message of the graph passes here; the frame
    conversions take the floats as they are (auv_msgs_py.core.frames)."""
    values = [float(v) for v in values]
    if not all(map(math.isfinite, values)):
        raise BadMessage(field, f"not finite ({values})", "not finite")
    if limit is not None and any(abs(v) > limit for v in values):
        raise BadMessage(field, f"beyond +-{limit:g} {unit} ({values})", "out of bounds")
    return values


def _frame(frame_id, expected, field="header.frame_id"):
    if frame_id != expected:
        raise BadMessage(field, f"expected '{expected}', got '{frame_id}'", "unexpected frame")


def _xyz(vec):
    return [vec.x, vec.y, vec.z]


def _set_xyz(vec, values):
    vec.x, vec.y, vec.z = (float(v) for v in values)


def _quaternion(values, field):
    """A checked quaternion [x y z w] as a list of floats."""
    values = _finite(values, field)
    with np.errstate(over="ignore"):
        norm = np.linalg.norm(values)     # as frames.rotation_from_quaternion normalises it
    if norm < 1e-9:
        raise BadMessage(field, "quaternion of zero norm", "zero-norm quaternion")
    if not math.isfinite(norm):
        raise BadMessage(field, f"quaternion of norm beyond float64 ({values})", "not finite")
    return values


def odometry_state(frame_id, child_frame_id, position, orientation, linear, angular):
    """(eta NED, nu FRD) from an Odometry's fields (position ENU, orientation [x y z w], twist
    FLU), checked: the one check of an Odometry, as an object or as bytes (auv_msgs_py.ros.wire)."""
    _frame(frame_id, MAP_FRAME)
    _frame(child_frame_id, BODY_FRAME, "child_frame_id")
    position = _finite(position, "pose.pose.position", POSITION_LIMIT_M, "m")
    quat = _quaternion(orientation, "pose.pose.orientation")
    linear = _finite(linear, "twist.twist.linear", LINEAR_VELOCITY_LIMIT_MPS, "m/s")
    angular = _finite(angular, "twist.twist.angular", ANGULAR_VELOCITY_LIMIT_RADPS, "rad/s")
    return state_from_enu_flu(position, quat, linear, angular)


def reference_state(frame_id, position, orientation):
    """y_ref (NED, ZYX angles) from a PoseStamped's fields (position ENU, orientation [x y z w]), checked."""
    _frame(frame_id, MAP_FRAME)
    position = _finite(position, "pose.position", POSITION_LIMIT_M, "m")
    return pose_enu_to_eta(position, _quaternion(orientation, "pose.orientation"))


def wrench_state(frame_id, force, torque):
    """tau (FRD) from a WrenchStamped's fields (force and torque in base_link FLU), checked."""
    _frame(frame_id, BODY_FRAME)
    force = _finite(force, "wrench.force", FORCE_LIMIT_N, "N")
    torque = _finite(torque, "wrench.torque", FORCE_LIMIT_N, "N m")
    return body_6d_flu_to_frd(force + torque)


def thrust_state(frame_id, names, effort, expected_names=None):
    """The thrusts [N] of a sensor_msgs/JointState of thruster setpoints (its names and efforts), checked: in
    base_link, naming the thrusters `expected_names` in their order (any names when None: a listener's
    reading of the plant's own record), one finite effort each within FORCE_LIMIT_N."""
    _frame(frame_id, BODY_FRAME)
    if expected_names is not None and tuple(names) != tuple(expected_names):
        raise BadMessage("name", f"expected the thrusters {list(expected_names)}, got {list(names)}",
                         "unexpected thrusters")
    if len(effort) != len(names):
        raise BadMessage("effort", f"{len(effort)} thrusts for {len(names)} thrusters", "wrong length")
    return np.array(_finite(effort, "effort", FORCE_LIMIT_N, "N"))


def path_msg(points_enu, stamp):
    """A mission as a Path in map (positions only; orientation identity)."""
    msg = Path()
    msg.header.stamp = time_msg(stamp)
    msg.header.frame_id = MAP_FRAME
    for point in points_enu:
        pose = PoseStamped()
        pose.header = msg.header
        _set_xyz(pose.pose.position, point)
        pose.pose.orientation.w = 1.0
        msg.poses.append(pose)
    return msg


def points_from_path(msg):
    """The waypoints (ENU) of a checked Path; the mission's own validation comes after."""
    _frame(msg.header.frame_id, MAP_FRAME)
    if not msg.poses:
        raise BadMessage("poses", "empty path", "empty")
    if len(msg.poses) > MAX_MISSION_WAYPOINTS:
        raise BadMessage("poses", f"{len(msg.poses)} poses, more than the {MAX_MISSION_WAYPOINTS} a mission may have",
                         "too many waypoints")
    points = []
    for index, pose in enumerate(msg.poses):
        if pose.header.frame_id not in ("", MAP_FRAME):
            raise BadMessage(f"poses[{index}].header.frame_id",
                             f"expected '{MAP_FRAME}', got '{pose.header.frame_id}'", "unexpected frame")
        points.append(tuple(_finite(_xyz(pose.pose.position), f"poses[{index}].pose.position",
                                    POSITION_LIMIT_M, "m")))
    return points


HARDWARE_ID = "auv"
# The MPC's record of each solve names the reference it solved for (y_ref NED/ZYX, full precision) and
# that reference's stamp: the run log falls back on it for a sample whose /auv/reference it lacks.
REFERENCE_KEY, REFERENCE_STAMP_KEY = "y_ref", "reference_stamp_ns"
# A node's record of the parameters it changed at a sample: the JSON list of ParameterChange.as_dict()
# (auv_msgs_py.core.tuning), on a /diagnostics status of that stamp.
PARAMETER_CHANGES_KEY = "parameter_changes"
# A thruster vehicle flown by a controller that commands a generalised force (the PID): the MPC node's record
# of each solve says whether allocating it to the thrusters had to clip a thrust (the run log counts them).
ALLOCATION_CLIPPED_KEY = "allocation_clipped"
# controller.thruster_telemetry: the MPC node's record of each solve names the thrusters it planned without
# (their indices, space-separated; empty when none has stopped): the run log takes the first solve of each.
THRUSTERS_STOPPED_KEY = "thrusters_stopped"


def reference_text(y_ref):
    """y_ref as a diagnostic value: its six floats, each as repr writes it (exact)."""
    return " ".join(repr(float(v)) for v in y_ref)


def reference_from_text(text):
    """y_ref back from reference_text; ValueError for anything else."""
    values = [float(v) for v in text.split()]
    if len(values) != 6:
        raise ValueError(f"a reference has 6 values, got {len(values)}")
    return np.array(values)


def value_text(value):
    """A diagnostic value as text: floats at full precision (repr round-trips), the rest as str."""
    return repr(float(value)) if isinstance(value, (float, np.floating)) else str(value)


def status(node_name, level, message, values=None):
    """A DiagnosticStatus with key/value pairs (floats at full precision)."""
    return DiagnosticStatus(level=level, name=node_name, message=message, hardware_id=HARDWARE_ID,
                            values=[KeyValue(key=k, value=value_text(v)) for k, v in (values or {}).items()])


@dataclass(frozen=True)
class MissionProgress:
    """What /auv/mission_status carries: the mission and how far the vehicle is along it.

    Positions in map (ENU) [m]; stamps in integer nanoseconds of sim time.
    """

    stamp: int                  # the odometry sample this status belongs to
    active: int                 # index of the active waypoint (== len(names) once complete)
    complete: bool
    names: tuple                # waypoint names, in mission order
    waypoints_enu: np.ndarray   # (n, 3)
    reached: tuple              # (waypoint index, stamp) in the order reached
    leg_start: np.ndarray       # (3,) start of the active leg
    leg_end: np.ndarray         # (3,) end of the active leg


def mission_status_values(progress: MissionProgress):
    """The key/value pairs of a /auv/mission_status status (`waypoint.0.name`, `reached.1.stamp_ns`, ...),
    one key per value, so that a name holding a comma or a semicolon stays one value. The status's own
    stamp is the DiagnosticArray's header.stamp, not one of them."""
    values = {"active": progress.active, "complete": progress.complete, "waypoints_total": len(progress.names)}
    for index, (name, point) in enumerate(zip(progress.names, progress.waypoints_enu)):
        values[f"waypoint.{index}.name"] = name
        values.update({f"waypoint.{index}.{axis}": float(v) for axis, v in zip("xyz", point)})
    for order, (index, stamp) in enumerate(progress.reached):
        values[f"reached.{order}.index"] = index
        values[f"reached.{order}.stamp_ns"] = stamp
    for label, point in (("leg_start", progress.leg_start), ("leg_end", progress.leg_end)):
        values.update({f"{label}.{axis}": float(v) for axis, v in zip("xyz", point)})
    return values


def mission_progress_from_values(values, stamp=None):
    """MissionProgress of `stamp` [ns] (the DiagnosticArray's header.stamp) from the key/value pairs (a
    dict of strings) of a /auv/mission_status status; BadMessage naming a missing or bad key. Without
    `stamp`, the `stamp_ns` value gives it: the header-less DiagnosticStatus of bags recorded before
    /auv/mission_status was a DiagnosticArray."""

    def get(key, convert):
        if key not in values:
            raise BadMessage(f"values[{key}]", "missing")
        try:
            return convert(values[key])
        except ValueError:
            raise BadMessage(f"values[{key}]", f"cannot read {values[key]!r}") from None

    total = get("waypoints_total", int)
    reached = []
    while f"reached.{len(reached)}.index" in values:
        order = len(reached)
        reached.append((get(f"reached.{order}.index", int), get(f"reached.{order}.stamp_ns", int)))
    return MissionProgress(
        stamp=get("stamp_ns", int) if stamp is None else stamp, active=get("active", int),
        complete=get("complete", lambda v: v == "True"),
        names=tuple(get(f"waypoint.{i}.name", str) for i in range(total)),
        waypoints_enu=np.array([[get(f"waypoint.{i}.{a}", float) for a in "xyz"] for i in range(total)]).reshape(-1, 3),
        reached=tuple(reached),
        leg_start=np.array([get(f"leg_start.{a}", float) for a in "xyz"]),
        leg_end=np.array([get(f"leg_end.{a}", float) for a in "xyz"]))
