"""The CDR reader and writers of auv_msgs_py.ros.wire against rclpy's own (de)serializer.

The writers must give what rclpy would have sent for the same message object (rclpy reads
them back into objects equal to the conversions' ones); the readers must give exactly what
the conversions give from the object rclpy decodes, and refuse the same messages for the
same reasons; nothing malformed may raise anything but BadMessage.
"""

import os
import struct

import numpy as np
import pytest
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import PoseStamped, TwistStamped, WrenchStamped
from hypothesis import given, settings
from hypothesis import strategies as st
from nav_msgs.msg import Odometry, Path
from rclpy.serialization import deserialize_message, serialize_message
from ros_messages import (
    current_msg,
    odometry_msg,
    reference_from_msg,
    reference_msg,
    state_from_odometry,
    wrench_from_msg,
    wrench_msg,
)
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState

from auv_msgs_py.core.frames import MAP_FRAME, eta_to_pose_enu, ned_to_enu
from auv_msgs_py.ros import wire
from auv_msgs_py.ros.conversions import BadMessage, MissionProgress, status, thrust_state, time_msg
from auv_msgs_py.ros.markers import PathTrail

finite = st.floats(-1e3, 1e3, allow_subnormal=True)
vector6 = st.lists(finite, min_size=6, max_size=6).map(np.array)
angles = st.tuples(st.floats(-np.pi, np.pi), st.floats(-1.5, 1.5), st.floats(-np.pi, np.pi))
eta = st.tuples(finite, finite, finite, *[st.just(0.0)] * 3).flatmap(
    lambda xyz: angles.map(lambda a: np.array([*xyz[:3], *a])))
stamp = st.integers(-2**31 * 10**9, 2**31 * 10**9 - 1)      # what int32 seconds can carry
variances = st.none() | st.lists(st.floats(0.0, 10.0), min_size=6, max_size=6)
any_float = st.floats(allow_nan=True, allow_infinity=True)
text = st.text(max_size=12)


def decoded_equal(data, expected):
    """rclpy reads `data` as it reads its own serialization of `expected` (a string goes through C:
    up to its first NUL)."""
    cls = type(expected)
    assert deserialize_message(data, cls) == deserialize_message(serialize_message(expected), cls)


@given(eta, vector6, stamp, variances)
def test_odometry_is_written_as_rclpy_writes_the_conversions_message(pose, twist, nanoseconds, pose_variance):
    twist_variance = None if pose_variance is None else pose_variance[::-1]
    decoded_equal(wire.odometry_data(pose, twist, nanoseconds, pose_variance, twist_variance),
                  odometry_msg(pose, twist, nanoseconds, pose_variance, twist_variance))


@given(eta, vector6, stamp)
def test_reference_wrench_current_and_clock_are_written_as_rclpy_writes_them(pose, vector, nanoseconds):
    decoded_equal(wire.reference_data(pose, nanoseconds), reference_msg(pose, nanoseconds))
    decoded_equal(wire.wrench_data(vector, nanoseconds), wrench_msg(vector, nanoseconds))
    decoded_equal(wire.current_data(vector[:3], nanoseconds), current_msg(vector[:3], nanoseconds))
    decoded_equal(wire.clock_data(nanoseconds), Clock(clock=time_msg(nanoseconds)))


def sample_values(values):
    """A node's kind of values (a float at full precision, an int, a flag, text) and `values`."""
    return {"a float": 0.1 + 0.2, "an int": -3, "a flag": True, "text": "x", **values}


@given(stamp, st.sampled_from([DiagnosticStatus.OK, DiagnosticStatus.WARN, DiagnosticStatus.ERROR, 3]),
       text, text, st.dictionaries(text, text | any_float | st.integers(), max_size=4), st.integers(0, 3))
def test_diagnostics_are_written_as_rclpy_writes_them(nanoseconds, level, name, message, values, count):
    statuses = [(level, f"{name}{i}", message, "auv", sample_values(values)) for i in range(count)]
    expected = DiagnosticArray(status=[status(n, bytes((lv,)) if isinstance(lv, int) else lv, m, v)
                                       for lv, n, m, _, v in statuses])
    expected.header.stamp = time_msg(nanoseconds)
    data = wire.diagnostic_array_data(nanoseconds, statuses)
    decoded_equal(data, expected)
    read_stamp, read = wire.read_diagnostic_array(serialize_message(expected))
    assert read_stamp == nanoseconds and len(read) == count
    for entry, original in zip(read, deserialize_message(serialize_message(expected), DiagnosticArray).status):
        assert (entry.level, entry.name, entry.message, entry.hardware_id) == (
            original.level, original.name, original.message, original.hardware_id)
        assert entry.values == {kv.key: kv.value for kv in original.values}
    single = wire.read_diagnostic_status(serialize_message(expected.status[0])) if count else None
    assert single is None or single == read[0]


def test_the_mission_status_is_a_diagnostic_array_stamped_in_its_header_and_read_back_whole():
    """/auv/mission_status carries its sample's stamp in header.stamp (ros2 topic echo, rosbag2 and
    Foxglove see it there), not in a value; the reader gives back the progress it was written from."""
    progress = MissionProgress(stamp=123_400_000_000, active=1, complete=False, names=("A", "B, C; D"),
                               waypoints_enu=np.array([[1.0, 2.0, -3.0], [0.1 + 0.2, 5.0, -6.0]]),
                               reached=((0, 54_200_000_000),), leg_start=np.array([1.0, 2.0, -3.0]),
                               leg_end=np.array([0.1 + 0.2, 5.0, -6.0]))
    data = wire.mission_status_data("/guidance", DiagnosticStatus.OK, "waypoint B active (2/2)", progress)
    decoded = deserialize_message(data, DiagnosticArray)
    assert (decoded.header.stamp.sec, decoded.header.stamp.nanosec) == (123, 400_000_000)
    assert [entry.name for entry in decoded.status] == ["/guidance"]
    assert "stamp_ns" not in {kv.key for kv in decoded.status[0].values}
    read = wire.read_mission_status(data)
    assert (read.stamp, read.active, read.complete, read.names, read.reached) == (
        progress.stamp, progress.active, progress.complete, progress.names, progress.reached)
    for field in ("waypoints_enu", "leg_start", "leg_end"):
        assert getattr(read, field).tobytes() == getattr(progress, field).tobytes()
    assert outcome(wire.read_mission_status, wire.diagnostic_array_data(0, [])) == (
        "refused", "status", "status: empty")


def outcome(read, data):
    """What a reader makes of `data`: ("read", its result), or ("refused", field, reason)."""
    try:
        return ("read", read(data))
    except BadMessage as error:
        return ("refused", error.field, error.reason)


def time_stamp(msg):
    return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec


def assert_same(read, convert, msg):
    """The reader on rclpy's bytes of `msg` gives what `convert(msg)` gives (stamp first), bit for bit."""
    ours = outcome(read, serialize_message(msg))
    try:
        theirs = convert(msg)
    except BadMessage as error:
        assert ours == ("refused", error.field, error.reason)
        return
    assert ours[0] == "read"
    read_stamp, *mine_values = ours[1]
    assert read_stamp == time_stamp(msg)
    for mine, reference in zip(mine_values, theirs if isinstance(theirs, tuple) else (theirs,)):
        assert np.asarray(mine).tobytes() == np.asarray(reference).tobytes()


frame = st.sampled_from(["map", "base_link", "", "odom", "mäp"]) | text


@given(stamp, frame, frame, st.lists(any_float | finite, min_size=13, max_size=13))
def test_odometry_is_read_as_the_conversions_read_the_object(nanoseconds, frame_id, child, values):
    msg = Odometry()
    msg.header.stamp, msg.header.frame_id, msg.child_frame_id = time_msg(nanoseconds), frame_id, child
    position, orientation, twist = msg.pose.pose.position, msg.pose.pose.orientation, msg.twist.twist
    position.x, position.y, position.z = values[:3]
    orientation.x, orientation.y, orientation.z, orientation.w = values[3:7]
    twist.linear.x, twist.linear.y, twist.linear.z, twist.angular.x, twist.angular.y, twist.angular.z = values[7:]
    msg.pose.covariance[::7] = values[7:]            # ignored by both
    assert_same(wire.read_odometry, state_from_odometry, msg)
    msg.header.frame_id, msg.child_frame_id = "map", "base_link"
    assert_same(wire.read_odometry, state_from_odometry, msg)


@given(stamp, frame, st.lists(any_float | finite, min_size=7, max_size=7))
def test_reference_and_wrench_are_read_as_the_conversions_read_the_objects(nanoseconds, frame_id, values):
    pose = PoseStamped()
    pose.header.stamp, pose.header.frame_id = time_msg(nanoseconds), frame_id
    pose.pose.position.x, pose.pose.position.y, pose.pose.position.z = values[:3]
    q = pose.pose.orientation
    q.x, q.y, q.z, q.w = values[3:]
    assert_same(wire.read_reference, reference_from_msg, pose)
    wrench = WrenchStamped()
    wrench.header.stamp, wrench.header.frame_id = time_msg(nanoseconds), frame_id
    w = wrench.wrench
    w.force.x, w.force.y, w.force.z, w.torque.x, w.torque.y, w.torque.z = values[:6]
    assert_same(wire.read_wrench, wrench_from_msg, wrench)
    wrench.header.frame_id = "base_link"
    assert_same(wire.read_wrench, wrench_from_msg, wrench)


THRUSTERS = tuple(f"thruster_{i}" for i in range(1, 9))


def thrust_msg(thrust, names, nanoseconds, frame_id="base_link", position=(), velocity=()):
    msg = JointState(name=list(names), position=list(position), velocity=list(velocity), effort=list(thrust))
    msg.header.stamp, msg.header.frame_id = time_msg(nanoseconds), frame_id
    return msg


@given(st.lists(finite, max_size=9), stamp)
def test_thruster_setpoints_are_written_as_rclpy_writes_a_joint_state(thrust, nanoseconds):
    names = [f"thruster_{i}" for i in range(1, len(thrust) + 1)]
    decoded_equal(wire.thrust_data(np.array(thrust), names, nanoseconds), thrust_msg(thrust, names, nanoseconds))


@given(stamp, frame, st.lists(any_float | finite, min_size=8, max_size=8), st.integers(0, 9),
       st.sampled_from([THRUSTERS, THRUSTERS[::-1], THRUSTERS[:7], ("a",) * 8]), st.booleans())
def test_thruster_setpoints_are_read_as_the_conversions_read_the_object(nanoseconds, frame_id, values, count,
                                                                        names, with_state):
    """Any names, efforts of another count, a position and velocity filled in (read past): what the
    conversions make of rclpy's object, for the plant (its thrusters by name) and a listener (any names)."""
    state = values[:len(names)] if with_state else ()
    for frame in (frame_id, "base_link"):
        msg = thrust_msg(values[:count], names, nanoseconds, frame, state, state)
        assert_same(lambda data: wire.read_thrust(data, THRUSTERS),
                    lambda m: thrust_state(m.header.frame_id, m.name, m.effort, THRUSTERS), msg)
        assert_same(wire.read_thrust, lambda m: thrust_state(m.header.frame_id, m.name, m.effort), msg)


@pytest.mark.parametrize("orientation", [(1e308, 1e308, 0.0, 0.0), (1e-300, 0.0, 0.0, 0.0)])
def test_a_quaternion_whose_norm_is_not_a_float_is_refused(orientation):
    """Finite components whose norm overflows (or underflows to zero) name no rotation: a drop, not a crash."""
    pose = PoseStamped()
    pose.header.frame_id = "map"
    q = pose.pose.orientation
    q.x, q.y, q.z, q.w = orientation
    with pytest.raises(BadMessage, match="pose.orientation"):
        reference_from_msg(pose)
    assert_same(wire.read_reference, reference_from_msg, pose)


def test_a_message_in_the_graph_travels_exactly():
    """What the plant writes, the MPC reads: the float64 values survive the trip bit for bit."""
    pose, twist = np.array([1.5, -2.25, 3.0, 0.1, -0.2, 2.9]), np.array([1.0, 0.1, -0.2, 0.01, 0.02, -0.03])
    stamp_ns, read_pose, read_twist = wire.read_odometry(wire.odometry_data(pose, twist, 42))
    expected = state_from_odometry(odometry_msg(pose, twist, 42))
    assert stamp_ns == 42
    assert read_pose.tobytes() == expected[0].tobytes() and read_twist.tobytes() == expected[1].tobytes()


def big_endian(little_endian, layout):
    """The same message in big-endian CDR: `layout` is the struct format of its body (no padding change)."""
    body = struct.unpack("<" + layout, little_endian[4:4 + struct.calcsize("<" + layout)])
    return b"\x00\x00\x00\x00" + struct.pack(">" + layout, *body) + little_endian[4 + struct.calcsize(layout):]


def test_big_endian_messages_are_read_too():
    data = wire.wrench_data(np.array([1.0, -2.0, 3.5, 0.0, 0.25, -7.0]), 1_500_000_000)
    # WrenchStamped: int32 sec, uint32 nanosec, uint32 length, "base_link\0" (10 bytes), 2 bytes pad, 6 doubles
    swapped = big_endian(data, "iII10s2x6d")
    assert swapped != data
    stamp_ns, tau = wire.read_wrench(swapped)
    assert stamp_ns == 1_500_000_000 and tau.tobytes() == wire.read_wrench(data)[1].tobytes()
    assert wire.read_stamp(b"\x00\x00\x00\x00" + struct.pack(">iI", -2, 5)) == -1_999_999_995
    # JointState: the stamp, "base_link\0" padded, two names "a\0" and "b\0" padded, empty position and velocity,
    # two efforts aligned to 8
    setpoints = wire.thrust_data(np.array([1.5, -40.25]), ["a", "b"], 7)
    stamp_ns, thrust = wire.read_thrust(big_endian(setpoints, "iII10s2xII2s2xI2s2xIII2d"), ["a", "b"])
    assert stamp_ns == 7 and thrust.tolist() == [1.5, -40.25]


@pytest.mark.parametrize("read, data", [
    (wire.read_odometry, wire.odometry_data(np.zeros(6), np.zeros(6), 5)),
    (wire.read_reference, wire.reference_data(np.zeros(6), 5)),
    (wire.read_wrench, wire.wrench_data(np.zeros(6), 5)),
    (wire.read_stamp, wire.clock_data(5)),
    (wire.read_diagnostic_array, wire.diagnostic_array_data(5, [(b"\x01", "/mpc", "m", "auv", {"k": 1.0})] * 2)),
    (wire.read_thrust, wire.thrust_data(np.arange(8.0), THRUSTERS, 5)),
], ids=["odometry", "reference", "wrench", "clock", "diagnostics", "thrust"])
def test_malformed_bytes_are_refused_as_bad_messages(read, data):
    read(data)
    for cut in range(len(data)):            # every truncation
        with pytest.raises(BadMessage):
            read(data[:cut])
    for header in (b"\x00\x07\x00\x00", b"\x00\x09\x00\x00", b"\x01\x01\x00\x00"):      # XCDR2, PL_CDR2, junk
        with pytest.raises(BadMessage, match="encapsulation"):
            read(header + data[4:])


def test_an_absurd_sequence_length_is_refused_before_it_is_looped_over():
    data = bytearray(wire.diagnostic_array_data(5, []))
    data[-4:] = struct.pack("<I", 2**31)
    with pytest.raises(BadMessage, match="cannot fit"):
        wire.read_diagnostic_array(bytes(data))


def test_strings_are_read_as_fast_cdr_reads_them():
    """A string without its NUL is read whole, a zero length is the empty string, as rclpy reads them."""
    data = bytearray(wire.reference_data(np.zeros(6), 5))
    assert data[16:20] == b"map\x00"          # after the encapsulation, the stamp and the length
    data[19] = ord("x")
    no_nul = bytes(data)
    assert deserialize_message(no_nul, PoseStamped).header.frame_id == "mapx"
    assert outcome(wire.read_reference, no_nul) == ("refused", "header.frame_id", "header.frame_id: unexpected frame")
    empty = wire.diagnostic_array_data(5, [(b"\x00", "", "", "", {})])
    assert [entry.name for entry in wire.read_diagnostic_array(empty)[1]] == [""]


def test_a_status_of_empty_strings_is_read_as_rclpy_reads_it():
    """Zero-length strings (which Fast CDR reads as empty) make the smallest statuses: no count check
    may refuse them."""
    data = b"\x00\x01\x00\x00" + b"\x01\x00\x00\x00" + bytes(12) + struct.pack("<I", 3) + bytes(24)
    expected = deserialize_message(data, DiagnosticStatus)
    assert [(kv.key, kv.value) for kv in expected.values] == [("", "")] * 3
    read = wire.read_diagnostic_status(data)
    assert (read.level, read.name, read.message, read.hardware_id, read.values) == (b"\x01", "", "", "", {"": ""})
    array = b"\x00\x01\x00\x00" + bytes(8) + bytes(4) + struct.pack("<I", 2) + (b"\x00" + bytes(3) + bytes(16)) * 2
    assert len(deserialize_message(array, DiagnosticArray).status) == 2
    assert len(wire.read_diagnostic_array(array)[1]) == 2


SAMPLE_ARRAY = DiagnosticArray(status=[status("/mpc", b"\x01", "solved", {"solve_time_s": 1.5e-4, "b": "x"}),
                                       status("/plant", b"\x02", "", {})])
MUTATED = {      # message type, reader, the old path (rclpy's object and the conversions), bytes to mutate
    "odometry": (Odometry, wire.read_odometry, lambda m: (time_stamp(m), *state_from_odometry(m)),
                 wire.odometry_data(np.array([1.0, 2.0, 3.0, 0.1, 0.2, 0.3]), np.ones(6), 7)),
    "reference": (PoseStamped, wire.read_reference, lambda m: (time_stamp(m), reference_from_msg(m)),
                  wire.reference_data(np.array([1.0, 2.0, 3.0, 0.0, 0.2, 0.3]), 7)),
    "wrench": (WrenchStamped, wire.read_wrench, lambda m: (time_stamp(m), wrench_from_msg(m)),
               wire.wrench_data(np.ones(6), 7)),
    "clock": (Clock, wire.read_stamp, lambda m: m.clock.sec * 1_000_000_000 + m.clock.nanosec, wire.clock_data(5)),
    "diagnostics": (DiagnosticArray, wire.read_diagnostic_array,
                    lambda m: (time_stamp(m), [wire.Status(s.level, s.name, s.message, s.hardware_id,
                                                           {kv.key: kv.value for kv in s.values}) for s in m.status]),
                    serialize_message(SAMPLE_ARRAY)),
    "thrust": (JointState, lambda data: wire.read_thrust(data, THRUSTERS),
               lambda m: (time_stamp(m), thrust_state(m.header.frame_id, m.name, m.effort, THRUSTERS)),
               serialize_message(thrust_msg(np.linspace(-40.0, 50.0, 8), THRUSTERS, 7, position=[1.0] * 8))),
}


def comparable(value):
    """Results as plain values: arrays by their bytes (bit for bit), the rest as they are."""
    if isinstance(value, np.ndarray):
        return value.tobytes()
    if isinstance(value, (tuple, list)):
        return [comparable(v) for v in value]
    return value


@settings(max_examples=int(os.environ.get("AUV_FUZZ_EXAMPLES", "300")))
@given(st.sampled_from(sorted(MUTATED)), st.lists(st.tuples(st.integers(4, 10**4), st.integers(0, 255)),
                                                  min_size=1, max_size=3))
def test_corrupted_bytes_are_read_as_rclpy_reads_them_or_refused(name, changes):
    """Bytes changed anywhere after the header: the reader gives what rclpy's object gives through
    the conversions, refuses what they refuse for the same reason, and raises nothing else; it may
    refuse more only for a sequence longer than the message (which rclpy truncates)."""
    cls, read, convert, base = MUTATED[name]
    data = bytearray(base)
    for position, value in changes:
        data[position % len(data) if position % len(data) >= 4 else 4] = value
    data = bytes(data)
    mine = outcome(read, data)
    try:
        theirs = outcome(convert, deserialize_message(data, cls))
    except Exception:                       # rclpy cannot read it at all: refusing it is all one can do
        assert mine[0] == "refused"
        return
    if mine[0] == "refused" and theirs[0] == "read":
        assert mine[2].endswith("malformed"), mine      # a sequence that cannot fit
        return
    assert comparable(mine) == comparable(theirs)


def test_the_current_keeps_its_direction():
    """The current's twist is in map (ENU): the water's velocity, no rotation."""
    msg = deserialize_message(wire.current_data(np.array([1.0, 2.0, -0.5]), 0), TwistStamped)
    assert msg.header.frame_id == MAP_FRAME and msg.header.stamp == Time()
    np.testing.assert_array_equal([msg.twist.linear.x, msg.twist.linear.y, msg.twist.linear.z],
                                  ned_to_enu([1.0, 2.0, -0.5]))


@given(st.lists(st.tuples(eta, stamp), max_size=6), stamp)
def test_a_growing_path_is_written_as_rclpy_writes_the_whole_path(poses, nanoseconds):
    """PathWriter's bytes after each pose: the Path rclpy would write with every pose so far."""
    writer, expected = wire.PathWriter(), Path()
    expected.header.frame_id, expected.header.stamp = MAP_FRAME, time_msg(nanoseconds)
    decoded_equal(writer.data(nanoseconds), expected)
    for pose, pose_stamp in poses:
        position, quat = eta_to_pose_enu(pose)
        writer.add(position, quat, pose_stamp)
        element = PoseStamped()
        element.header.stamp, element.header.frame_id = time_msg(pose_stamp), MAP_FRAME
        element.pose.position.x, element.pose.position.y, element.pose.position.z = (float(v) for v in position)
        o = element.pose.orientation
        o.x, o.y, o.z, o.w = (float(v) for v in quat)
        expected.poses.append(element)
        decoded_equal(writer.data(nanoseconds), expected)


def test_the_path_trail_keeps_one_pose_per_period_and_no_resend():
    trail = PathTrail(every=10)
    samples = (0, 0, 3, 10, 15, 19, 20, 41)
    grew = [trail.add(k, np.array([k, 0.0, 0.0, 0.0, 0.0, 0.0]), k * 100_000_000) for k in samples]
    assert grew == [True, False, False, True, False, False, True, True]
    path = deserialize_message(trail.data, Path)
    assert [pose.pose.position.y for pose in path.poses] == [0.0, 10.0, 20.0, 41.0]     # NED x is ENU y
    assert path.header.stamp == time_msg(41 * 100_000_000)


def transform_stamped_bytes(stamp, parent, child, values):
    """One TransformStamped laid out by hand (plain CDR, little-endian, alignment from the 4-byte header's
    end): the stamp, two strings with their NULs, padding to 8, seven float64."""
    body = struct.pack("<iI", stamp // 1_000_000_000, stamp % 1_000_000_000)
    for text in (parent, child):
        body += bytes(-len(body) % 4) + struct.pack("<I", len(text) + 1) + text.encode() + b"\0"
    return body, values


def tf_message_bytes(transforms):
    body = struct.pack("<I", len(transforms))
    for stamp, parent, child, values in transforms:
        head, values = transform_stamped_bytes(stamp, parent, child, values)
        body += bytes(-len(body) % 4) + head
        body += bytes(-len(body) % 8) + struct.pack("<7d", *values)
    return b"\x00\x01\x00\x00" + body


@settings(max_examples=50, deadline=None)
@given(pose=eta, nanoseconds=stamp)
def test_the_transform_tree_is_written_as_a_tfmessage_of_the_odometrys_pose(pose, nanoseconds):
    """/tf's message is odom -> base_link with the odometry's stamp and its pose's very floats, laid out
    as CDR lays out a tf2_msgs/msg/TFMessage (by hand here, and by rosbags' serializer of Jazzy's type)."""
    from rosbags.typesys import Stores, get_typestore
    odometry = wire.odometry_data(pose, np.zeros(6), nanoseconds)
    message = deserialize_message(odometry, Odometry)
    position, orientation = message.pose.pose.position, message.pose.pose.orientation
    values = (position.x, position.y, position.z, orientation.x, orientation.y, orientation.z, orientation.w)
    data = wire.odometry_transform_data(odometry)
    assert data == tf_message_bytes([(nanoseconds, "odom", "base_link", values)])
    typestore = get_typestore(Stores.ROS2_JAZZY)
    assert typestore.serialize_cdr(typestore.deserialize_cdr(data, "tf2_msgs/msg/TFMessage"),
                                   "tf2_msgs/msg/TFMessage") == data
    (transform,) = wire.read_transforms(data)
    assert transform == wire.Transform(nanoseconds, "odom", "base_link", values[:3], values[3:])
    # one of several vehicles': the same floats between its own prefixed frames
    prefixed = wire.odometry_transform_data(odometry, "auv2/")
    assert wire.read_transforms(prefixed) == [
        wire.Transform(nanoseconds, "auv2/odom", "auv2/base_link", values[:3], values[3:])]
    static = wire.static_transform_data(nanoseconds)
    assert static == tf_message_bytes([(nanoseconds, "map", "odom", (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0))])
    identity = wire.Transform(nanoseconds, "map", "odom", (0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0))
    assert wire.read_transforms(static) == [identity]


def test_several_transforms_and_an_odometry_of_other_frames():
    transforms = [wire.Transform(5, "map", "odom", (1.0, 2.0, 3.0), (0.0, 0.0, 0.0, 1.0)),
                  wire.Transform(7, "odom", "a_longer_child_frame", (4.0, 5.0, 6.0), (0.5, 0.5, 0.5, 0.5))]
    data = wire.transforms_data(transforms)
    assert data == tf_message_bytes([(t.stamp_ns, t.parent, t.child, (*t.translation, *t.rotation))
                                     for t in transforms])
    assert wire.read_transforms(data) == transforms
    assert wire.read_transforms(wire.transforms_data([])) == []
    msg = odometry_msg(np.zeros(6), np.zeros(6), 0)
    msg.header.frame_id = "odom"
    with pytest.raises(BadMessage, match="got .odom. -> .base_link."):
        wire.odometry_transform(serialize_message(msg))
    with pytest.raises(BadMessage, match="truncated"):
        wire.odometry_transform(wire.odometry_data(np.zeros(6), np.zeros(6), 0)[:40])
    with pytest.raises(BadMessage, match="cannot fit"):
        wire.read_transforms(b"\x00\x01\x00\x00" + struct.pack("<I", 1000))
