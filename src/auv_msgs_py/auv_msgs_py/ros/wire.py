"""The lockstep loop's messages as CDR bytes, read and written without rclpy's message objects.

Why: in a node process, the Python message objects cost more than the work they carry. An
Odometry taken as an object is built field by field by rclpy's generated code, about 80 us of
CPU per take beyond a raw one, and each message published costs its construction and its
conversion back to C, 60-100 us. Every sample passes about a dozen of them through the
three nodes, one after the other (docs/benchmarks.md). So the nodes subscribe raw
(`create_subscription(..., raw=True)` hands over the serialized bytes) and publish bytes
(`Publisher.publish(bytes)`), through this module. On the wire nothing changes: the same
types, the same bytes rclpy would write (tests/auv_msgs_py/ros/test_wire.py checks every
writer against rclpy's deserializer and every reader against its serializer), so any
other node or tool sees ordinary nav_msgs/geometry_msgs messages.

The format is the one the ROS 2 middlewares use for these types: plain CDR (OMG DDS-XTypes
XCDR version 1). A 4-byte encapsulation header (0x00 0x01: little-endian, 0x00 0x00: big-
endian), then the fields in declaration order, each primitive aligned to its own size counted
from the end of that header; a string is a uint32 length (its NUL included), the bytes and the
NUL; a sequence a uint32 count and its elements; a fixed array its elements alone. Readers
take both byte orders; a message in another representation (XCDR2) is refused as a
BadMessage naming the encapsulation, like any other message a node cannot use. Writers
write little-endian, as rmw_fastrtps does on this machine's architecture.

The values are checked by the same functions as a message object's (auv_msgs_py.ros.
conversions), so a node drops the same messages for the same reasons, whichever way a
message came, and a float64 travels exactly: the trajectories do not change. Malformed
bytes are refused as a BadMessage where rclpy would refuse them too, and in two cases
where it would not: another representation than plain CDR, and a sequence longer than
what is left of the message (rclpy's C layer then keeps what it read, with a warning).

The transform tree's tf2_msgs/msg/TFMessage is written and read here too (odometry_transform_data,
static_transform_data, read_transforms): tf2_msgs is not on PyPI, so where it is not importable these
bytes are the only way to a /tf the run's bag can hold; they are the bytes rclpy would write where it is.
"""

import struct
from dataclasses import dataclass

from auv_msgs_py.core.clock import stamp_parts
from auv_msgs_py.core.frames import (
    BODY_FRAME,
    MAP_FRAME,
    ODOM_FRAME,
    ODOM_IN_MAP,
    body_6d_frd_to_flu,
    eta_to_pose_enu,
    ned_to_enu,
    state_to_enu_flu,
)
from auv_msgs_py.ros.conversions import (
    HARDWARE_ID,
    BadMessage,
    MissionProgress,
    mission_progress_from_values,
    mission_status_values,
    odometry_state,
    reference_state,
    thrust_state,
    value_text,
    wrench_state,
)

_ENCAPSULATION_LE = b"\x00\x01\x00\x00"
_ORIGIN = 4                              # alignment counts from the end of the encapsulation header
COVARIANCE_SIZE = 36                     # float64[36]: a 6x6 covariance, row-major
_ZERO_COVARIANCE = (0.0,) * COVARIANCE_SIZE


def _structs(order):
    return {"time": struct.Struct(order + "iI"), "uint32": struct.Struct(order + "I"),
            "pose": struct.Struct(order + "7d"), "vector6": struct.Struct(order + "6d"),
            "vector3": struct.Struct(order + "3d"), "quaternion": struct.Struct(order + "4d")}


_READ = {1: _structs("<"), 0: _structs(">")}     # by the byte-order flag of the encapsulation
_WRITE = _READ[1]


class _Reader:
    """A cursor over one message's CDR bytes; struct.error or BadMessage on malformed data."""

    __slots__ = ("_data", "_offset", "_structs")

    def __init__(self, data):
        if len(data) < 4 or data[0] != 0 or data[1] not in _READ:
            raise BadMessage("encapsulation", f"not plain CDR (header {bytes(data[:4]).hex()})", "not plain CDR")
        self._data, self._offset, self._structs = data, _ORIGIN, _READ[data[1]]

    def _unpack(self, name, alignment):
        self._offset += -(self._offset - _ORIGIN) % alignment
        layout = self._structs[name]
        values = layout.unpack_from(self._data, self._offset)
        self._offset += layout.size
        return values

    def stamp_ns(self):
        sec, nanosec = self._unpack("time", 4)
        return sec * 1_000_000_000 + nanosec

    def string(self, field):
        """A string as Fast CDR reads one for rclpy: `length` bytes (zero: the empty string), up to
        the first NUL; only a length beyond the message's end is refused."""
        (length,) = self._unpack("uint32", 4)
        end = self._offset + length
        if end > len(self._data):
            raise BadMessage(field, f"a string of {length} bytes beyond the message's end", "malformed")
        text = bytes(self._data[self._offset:end]).split(b"\x00", 1)[0].decode("utf-8", "replace")
        self._offset = end
        return text

    def doubles(self, name):
        return self._unpack(name, 8)

    def uint32(self):
        return self._unpack("uint32", 4)[0]

    def octet(self):
        value = self._data[self._offset:self._offset + 1]
        if not value:
            raise struct.error("octet beyond the message's end")
        self._offset += 1
        return bytes(value)

    def count(self, field, least_size):
        """A sequence's length, refused when its elements (each at least `least_size` bytes) cannot fit."""
        count = self.uint32()
        if count * least_size > len(self._data) - self._offset:
            raise BadMessage(field, f"{count} elements cannot fit in {len(self._data)} bytes", "malformed")
        return count

    def double_sequence(self, field):
        """A float64[] (its count, then its elements aligned to 8 when there are any, as Fast CDR writes it)."""
        count = self.count(field, 8)
        if not count:
            return ()
        self._offset += -(self._offset - _ORIGIN) % 8
        layout = struct.Struct(self._structs["uint32"].format[0] + f"{count}d")
        values = layout.unpack_from(self._data, self._offset)
        self._offset += layout.size
        return values

    def skip_covariance(self):
        """Past a float64[36] (the nodes use no covariance); struct.error if the message ends before it does."""
        self._offset += -(self._offset - _ORIGIN) % 8 + 8 * COVARIANCE_SIZE
        if self._offset > len(self._data):
            raise struct.error("covariance beyond the message's end")


def _read(data, parse):
    """parse(_Reader) over `data`; a truncated message is a BadMessage, not a struct.error."""
    try:
        return parse(_Reader(data))
    except struct.error:
        raise BadMessage("message", f"truncated ({len(data)} bytes)", "truncated") from None


def read_odometry(data):
    """(stamp [ns], eta NED, nu FRD) from a serialized nav_msgs/Odometry, checked as
    conversions.state_from_odometry checks the object."""
    def parse(reader):
        stamp = reader.stamp_ns()
        frame_id, child_frame_id = reader.string("header.frame_id"), reader.string("child_frame_id")
        pose = reader.doubles("pose")
        reader.skip_covariance()
        twist = reader.doubles("vector6")
        reader.skip_covariance()
        return stamp, frame_id, child_frame_id, pose, twist
    stamp, frame_id, child_frame_id, pose, twist = _read(data, parse)
    eta, nu = odometry_state(frame_id, child_frame_id, pose[:3], pose[3:], twist[:3], twist[3:])
    return stamp, eta, nu


def read_reference(data):
    """(stamp [ns], y_ref NED/ZYX) from a serialized geometry_msgs/PoseStamped (the LOS reference)."""
    def parse(reader):
        return reader.stamp_ns(), reader.string("header.frame_id"), reader.doubles("pose")
    stamp, frame_id, pose = _read(data, parse)
    return stamp, reference_state(frame_id, pose[:3], pose[3:])


def read_wrench(data):
    """(stamp [ns], tau FRD) from a serialized geometry_msgs/WrenchStamped in base_link."""
    def parse(reader):
        return reader.stamp_ns(), reader.string("header.frame_id"), reader.doubles("vector6")
    stamp, frame_id, wrench = _read(data, parse)
    return stamp, wrench_state(frame_id, wrench[:3], wrench[3:])


def read_thrust(data, names=None):
    """(stamp [ns], thrust [N] (n,)) from a serialized sensor_msgs/JointState of thruster setpoints
    (topics.THRUST_CMD, THRUST_APPLIED), its thrusters named `names` in order (None: any); position and
    velocity, which a thruster's setpoint leaves empty, are read past and not used."""
    def parse(reader):
        stamp, frame_id = reader.stamp_ns(), reader.string("header.frame_id")
        read_names = [reader.string("name") for _ in range(reader.count("name", 5))]    # a string: 4 + its NUL
        reader.double_sequence("position")
        reader.double_sequence("velocity")
        return stamp, frame_id, read_names, reader.double_sequence("effort")
    stamp, frame_id, read_names, effort = _read(data, parse)
    return stamp, thrust_state(frame_id, read_names, effort, names)


def read_stamp(data):
    """The time [ns] a serialized message begins with: a rosgraph_msgs/Clock's, or the header
    stamp of any message that begins with a std_msgs/Header."""
    return _read(data, _Reader.stamp_ns)


def later_clock(previous, data):
    """The later of `previous` [ns] and the time a serialized /clock message carries; `previous`
    when the message is unreadable (it moves no time: the recorder and the live view keep it all
    the same, logged at the time the readable ones gave)."""
    try:
        return max(previous, read_stamp(data))
    except BadMessage:
        return previous


@dataclass(frozen=True)
class Status:
    """A diagnostic_msgs/DiagnosticStatus read from bytes; `level` as rclpy's constants are (one byte)."""

    level: bytes
    name: str
    message: str
    hardware_id: str
    values: dict                # key -> value text (a repeated key: the last one, as a dict of the object's)


def _status(reader):
    level, name, message = reader.octet(), reader.string("name"), reader.string("message")
    hardware_id = reader.string("hardware_id")
    values = {}
    for _ in range(reader.count("values", 8)):          # a KeyValue: two strings, at least their lengths
        key = reader.string("values.key")
        values[key] = reader.string("values.value")
    return Status(level, name, message, hardware_id, values)


def read_diagnostic_status(data):
    """A serialized diagnostic_msgs/DiagnosticStatus (the mission's progress) as a Status."""
    return _read(data, _status)


def read_diagnostic_array(data):
    """(header stamp [ns], [Status]) of a serialized diagnostic_msgs/DiagnosticArray."""
    def parse(reader):
        stamp = reader.stamp_ns()
        reader.string("header.frame_id")
        # 17: a status's least size (a byte, three empty strings' lengths, an empty sequence's count)
        return stamp, [_status(reader) for _ in range(reader.count("status", 17))]
    return _read(data, parse)


def read_mission_status(data):
    """The MissionProgress of a serialized /auv/mission_status (a diagnostic_msgs/DiagnosticArray: its
    header.stamp the sample's, its first status guidance's)."""
    stamp, statuses = read_diagnostic_array(data)
    if not statuses:
        raise BadMessage("status", "no mission status in the array", "empty")
    return mission_progress_from_values(statuses[0].values, stamp)


class _Writer:
    """Little-endian plain CDR into one buffer; `data()` is what Publisher.publish takes."""

    __slots__ = ("_buffer",)

    def __init__(self):
        self._buffer = bytearray(_ENCAPSULATION_LE)

    def _align(self, alignment):
        self._buffer += bytes(-(len(self._buffer) - _ORIGIN) % alignment)

    def stamp(self, nanoseconds):
        self._align(4)
        self._buffer += _WRITE["time"].pack(*stamp_parts(nanoseconds))

    def uint32(self, value):
        self._align(4)
        self._buffer += _WRITE["uint32"].pack(value)

    def octet(self, value):
        """A byte field: an int 0-255, or one byte as rclpy's constants are (DiagnosticStatus.OK)."""
        if isinstance(value, bytes) and len(value) != 1:
            raise ValueError(f"a byte field takes one byte, got {value!r}")
        self._buffer += value if isinstance(value, bytes) else bytes((value,))     # bytes(): 0-255 or ValueError

    def string(self, text):
        """A string, up to its first NUL as rclpy writes it (through a C string)."""
        encoded = text.encode().split(b"\x00", 1)[0]
        self.uint32(len(encoded) + 1)
        self._buffer += encoded + b"\x00"

    def doubles(self, values):
        self._align(8)
        self._buffer += struct.pack(f"<{len(values)}d", *values)

    def header(self, stamp, frame_id):
        self.stamp(stamp)
        self.string(frame_id)

    def data(self):
        return bytes(self._buffer)


def _covariance(variances):
    """A 6x6 row-major covariance: `variances` on its diagonal (6 values), the 6x6 matrix itself (36 values,
    or shape (6, 6)), or zeros without them."""
    if variances is None:
        return _ZERO_COVARIANCE
    flat = [float(v) for v in (variances.ravel() if hasattr(variances, "ravel") else variances)]
    if len(flat) == COVARIANCE_SIZE:
        return flat
    values = [0.0] * COVARIANCE_SIZE
    values[::7] = flat
    return values


def odometry_data(eta, nu, stamp, pose_variance=None, twist_variance=None):
    """conversions.odometry_msg, serialized: pose of base_link in map (ENU), twist in base_link (FLU); the
    covariances as _covariance takes them, already in the message's frames."""
    position, quat, linear, angular = state_to_enu_flu(eta, nu)
    writer = _Writer()
    writer.header(stamp, MAP_FRAME)
    writer.string(BODY_FRAME)
    writer.doubles((*position, *quat))
    writer.doubles(_covariance(pose_variance))
    writer.doubles((*linear, *angular))
    writer.doubles(_covariance(twist_variance))
    return writer.data()


def reference_data(y_ref, stamp):
    """conversions.reference_msg, serialized: the 6-D reference as a pose in map."""
    position, quat = eta_to_pose_enu(y_ref)
    writer = _Writer()
    writer.header(stamp, MAP_FRAME)
    writer.doubles((*position, *quat))
    return writer.data()


def wrench_data(tau, stamp):
    """conversions.wrench_msg, serialized: a generalised force (FRD) as a wrench in base_link (FLU)."""
    writer = _Writer()
    writer.header(stamp, BODY_FRAME)
    writer.doubles(tuple(body_6d_frd_to_flu(tau)))
    return writer.data()


def thrust_data(thrust, names, stamp):
    """Thruster setpoints (or the thrusts delivered) as a sensor_msgs/JointState in base_link, serialized: each
    thruster by its name, its thrust [N] along its own direction as its effort, position and velocity empty
    (docs/graph.md says why this message)."""
    writer = _Writer()
    writer.header(stamp, BODY_FRAME)
    writer.uint32(len(names))
    for name in names:
        writer.string(name)
    writer.uint32(0)                    # position[]
    writer.uint32(0)                    # velocity[]
    writer.uint32(len(thrust))
    if len(thrust):
        writer.doubles(tuple(float(v) for v in thrust))
    return writer.data()


def current_data(velocity_ned, stamp):
    """The ocean current (NED [m/s]) as a geometry_msgs/TwistStamped in map (ENU), serialized:
    linear = the water's velocity, angular zero."""
    writer = _Writer()
    writer.header(stamp, MAP_FRAME)
    writer.doubles((*ned_to_enu(velocity_ned), 0.0, 0.0, 0.0))
    return writer.data()


class PathWriter:
    """A nav_msgs/Path in map that only grows, serialized as it grows: each pose is written once
    (as a PoseStamped at its place in the sequence) and `data(stamp)` copies the bytes out,
    where rclpy would convert every pose of the Path again at each publish (1.5 ms for the
    paper mission's 186 poses)."""

    def __init__(self):
        self._writer = _Writer()
        self._writer.header(0, MAP_FRAME)           # the stamp is set in the copy `data` returns
        self._count_at = len(self._writer._buffer)
        self._writer.uint32(0)
        self.count = 0

    def add(self, position_enu, quaternion, stamp):
        """Append a pose (position ENU [m], orientation [x y z w]) stamped `stamp` [ns]."""
        self._writer.header(stamp, MAP_FRAME)
        self._writer.doubles((*position_enu, *quaternion))
        self.count += 1

    def data(self, stamp):
        """The Path so far, its header stamped `stamp` [ns]."""
        buffer = bytearray(self._writer._buffer)
        _WRITE["time"].pack_into(buffer, _ORIGIN, *stamp_parts(stamp))
        _WRITE["uint32"].pack_into(buffer, self._count_at, self.count)
        return bytes(buffer)


def clock_data(stamp):
    """A rosgraph_msgs/Clock of `stamp` [ns], serialized."""
    writer = _Writer()
    writer.stamp(stamp)
    return writer.data()


def diagnostic_array_data(stamp, statuses):
    """A diagnostic_msgs/DiagnosticArray, serialized; `statuses` are (level, name, message,
    hardware_id, values) with values a dict, each value written as conversions.status writes it."""
    writer = _Writer()
    writer.header(stamp, "")
    writer.uint32(len(statuses))
    for level, name, message, hardware_id, values in statuses:
        writer.octet(level)
        writer.string(name)
        writer.string(message)
        writer.string(hardware_id)
        writer.uint32(len(values))
        for key, value in values.items():
            writer.string(key)
            writer.string(value_text(value))
    return writer.data()


def mission_status_data(node_name, level, message, progress: MissionProgress):
    """A /auv/mission_status DiagnosticArray, serialized: header.stamp the progress's sample, one
    status of `node_name` with the progress as key/value pairs (conversions.mission_status_values)."""
    return diagnostic_array_data(progress.stamp, [(level, node_name, message, HARDWARE_ID,
                                                   mission_status_values(progress))])


@dataclass(frozen=True)
class Transform:
    """One geometry_msgs/TransformStamped: `child` in `parent` at `stamp_ns`, translation [m] and
    rotation [x y z w] as tuples of floats."""

    stamp_ns: int
    parent: str
    child: str
    translation: tuple
    rotation: tuple


def transforms_data(transforms):
    """A tf2_msgs/msg/TFMessage of `transforms` (Transform), serialized."""
    writer = _Writer()
    writer.uint32(len(transforms))
    for transform in transforms:
        writer.header(transform.stamp_ns, transform.parent)
        writer.string(transform.child)
        writer.doubles((*transform.translation, *transform.rotation))
    return writer.data()


def odometry_transform(data):
    """The REP 105 odom -> base_link Transform of a serialized nav_msgs/Odometry: its stamp and its pose,
    the floats as they are (odom is map at the start, auv_msgs_py.core.frames.ODOM_IN_MAP). An odometry
    that is not base_link in map, or is truncated, is a BadMessage."""
    def parse(reader):
        stamp = reader.stamp_ns()
        frame_id, child_frame_id = reader.string("header.frame_id"), reader.string("child_frame_id")
        return stamp, frame_id, child_frame_id, reader.doubles("pose")
    stamp, frame_id, child_frame_id, pose = _read(data, parse)
    if (frame_id, child_frame_id) != (MAP_FRAME, BODY_FRAME):
        raise BadMessage("header.frame_id", f"expected '{MAP_FRAME}' -> '{BODY_FRAME}', got '{frame_id}' -> "
                         f"'{child_frame_id}'", "unexpected frame")
    return Transform(stamp, ODOM_FRAME, BODY_FRAME, pose[:3], pose[3:])


def odometry_transform_data(data, prefix=""):
    """/tf's message for one serialized odometry: a TFMessage holding its odom -> base_link Transform, the two
    frames with `prefix` (one of several vehicles': frame_prefix). Without a prefix (one vehicle, every odometry
    the plant publishes) the odometry's own Transform is written, not a renamed copy of it."""
    transform = odometry_transform(data)
    if prefix:
        transform = Transform(transform.stamp_ns, prefix + transform.parent, prefix + transform.child,
                              transform.translation, transform.rotation)
    return transforms_data([transform])


def static_transform_data(stamp, prefix=""):
    """/tf_static's message: map -> odom (the identity ODOM_IN_MAP) stamped `stamp` [ns], odom with `prefix`."""
    return transforms_data([Transform(stamp, MAP_FRAME, prefix + ODOM_FRAME, *ODOM_IN_MAP)])


def frame_prefix(namespace):
    """The prefix of a vehicle's own frames where several share a transform tree, as REP 105 has it for several
    robots: its namespace ('/auv2' gives 'auv2/': map -> auv2/odom -> auv2/base_link)."""
    return namespace.strip("/") + "/"


def read_transforms(data):
    """The Transforms of a serialized tf2_msgs/msg/TFMessage."""
    def parse(reader):
        transforms = []
        # 72: a TransformStamped's least size (a stamp, two empty strings' lengths, seven doubles)
        for _ in range(reader.count("transforms", 72)):
            stamp = reader.stamp_ns()
            parent, child = reader.string("header.frame_id"), reader.string("child_frame_id")
            translation, rotation = reader.doubles("vector3"), reader.doubles("quaternion")
            transforms.append(Transform(stamp, parent, child, translation, rotation))
        return transforms
    return _read(data, parse)
