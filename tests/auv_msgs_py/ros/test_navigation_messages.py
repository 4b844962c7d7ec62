"""The navigation sensors' messages: REP 103/105 frames, covariances where they belong, the
stamp the measurement's own, and back to the dynamics' frames, checked."""

import math

import numpy as np
import pytest
from rclpy.serialization import deserialize_message, serialize_message
from sensor_msgs.msg import Imu

from auv_msgs_py.ros.conversions import BadMessage, stamp_ns
from auv_msgs_py.ros.navigation_messages import (
    UNMEASURED_VARIANCE,
    dvl_from_msg,
    dvl_msg,
    epoch_from_msg,
    epoch_msg,
    handover_data,
    imu_from_msg,
    imu_msg,
    position_fix_from_msg,
    position_fix_msg,
    pressure_from_msg,
    pressure_msg,
    read_handover,
)
from auv_msgs_py.ros.wire import diagnostic_array_data

STAMP = 1_612_500_000       # 1.6125 s: an integration step's stamp between two samples


def test_an_imu_at_rest_reads_plus_g_up_in_flu_with_its_attitude_and_variances():
    msg = imu_msg(STAMP, [0.1, -0.2, 0.3], [0.01, 0.02, 0.03], [0.0, 0.0, -9.8], [1e-4, 1e-4, 3e-4], [1e-6] * 3,
                  [1e-4] * 3)
    assert msg.header.frame_id == "base_link" and stamp_ns(msg.header.stamp) == STAMP
    assert msg.linear_acceleration.z == 9.8                      # REP 145: at rest, +g on z up
    assert (msg.angular_velocity.x, msg.angular_velocity.y, msg.angular_velocity.z) == (0.01, -0.02, -0.03)
    np.testing.assert_array_equal(np.array(msg.orientation_covariance).reshape(3, 3), np.diag([1e-4, 1e-4, 3e-4]))
    stamp, attitude, rate, force, variances = imu_from_msg(deserialize_message(serialize_message(msg), Imu))
    assert stamp == STAMP
    np.testing.assert_allclose(attitude, [0.1, -0.2, 0.3], rtol=0, atol=1e-15)
    np.testing.assert_array_equal(rate, [0.01, 0.02, 0.03])
    np.testing.assert_array_equal(force, [0.0, 0.0, -9.8])
    np.testing.assert_array_equal(variances[0], [1e-4, 1e-4, 3e-4])


def test_a_level_imu_facing_north_is_the_enu_quaternion_of_yaw_90_degrees():
    msg = imu_msg(0, [0.0, 0.0, 0.0], [0.0] * 3, [0.0, 0.0, -9.8], [0.0] * 3, [0.0] * 3, [0.0] * 3)
    quaternion = [msg.orientation.x, msg.orientation.y, msg.orientation.z, msg.orientation.w]
    np.testing.assert_allclose(quaternion, [0.0, 0.0, math.sqrt(0.5), math.sqrt(0.5)], atol=1e-15)


def test_a_dvl_ping_is_a_twist_in_dvl_link_with_its_angular_part_unmeasured():
    msg = dvl_msg(STAMP, [0.9, -0.1, 0.02], [1e-4, 2e-4, 3e-4])
    assert msg.header.frame_id == "dvl_link"
    covariance = np.array(msg.twist.covariance).reshape(6, 6)
    np.testing.assert_array_equal(np.diag(covariance), [1e-4, 2e-4, 3e-4, *[UNMEASURED_VARIANCE] * 3])
    assert not np.any(covariance - np.diag(np.diag(covariance)))
    stamp, velocity, variance = dvl_from_msg(msg)
    assert stamp == STAMP
    np.testing.assert_array_equal(velocity, [0.9, -0.1, 0.02])
    np.testing.assert_array_equal(variance, [1e-4, 2e-4, 3e-4])


def test_a_pressure_reading_keeps_pascals_and_its_variance():
    stamp, pressure, variance = pressure_from_msg(pressure_msg(STAMP, 201775.0, 400.0))
    assert (stamp, pressure, variance) == (STAMP, 201775.0, 400.0)


def test_a_position_fix_is_a_pose_in_map_enu_with_its_variances_in_enus_order():
    msg = position_fix_msg(STAMP, [10.0, 5.0, 2.0], [1.0, 4.0, 9.0])        # NED: north, east, down
    assert msg.header.frame_id == "map"
    position = msg.pose.pose.position
    assert (position.x, position.y, position.z) == (5.0, 10.0, -2.0)
    assert np.diag(np.array(msg.pose.covariance).reshape(6, 6)).tolist() == [4.0, 1.0, 9.0,
                                                                             *[UNMEASURED_VARIANCE] * 3]
    assert msg.pose.pose.orientation.w == 1.0
    stamp, back, variance = position_fix_from_msg(msg)
    assert stamp == STAMP and back.tolist() == [10.0, 5.0, 2.0] and variance.tolist() == [1.0, 4.0, 9.0]


@pytest.mark.parametrize("spoil, reader, field", [
    (lambda m: setattr(m.header, "frame_id", "odom"), imu_from_msg, "header.frame_id"),
    (lambda m: setattr(m.angular_velocity, "x", math.nan), imu_from_msg, "angular_velocity"),
    (lambda m: setattr(m.orientation, "w", 0.0), imu_from_msg, "orientation"),
])
def test_an_unusable_imu_message_is_refused_naming_its_field(spoil, reader, field):
    msg = imu_msg(0, [0.0] * 3, [0.0] * 3, [0.0, 0.0, -9.8], [0.0] * 3, [0.0] * 3, [0.0] * 3)
    msg.orientation.z = 0.0
    spoil(msg)
    with pytest.raises(BadMessage) as refused:
        reader(msg)
    assert refused.value.field == field


def test_negative_variances_and_other_frames_are_refused():
    msg = dvl_msg(0, [0.0] * 3, [1e-4] * 3)
    msg.twist.covariance[7] = -1.0
    with pytest.raises(BadMessage, match="twist.covariance: a negative variance"):
        dvl_from_msg(msg)
    with pytest.raises(BadMessage, match="variance"):
        pressure_from_msg(pressure_msg(0, 1e5, -1.0))
    fix = position_fix_msg(0, [0.0] * 3, [1.0] * 3)
    fix.header.frame_id = "odom"
    with pytest.raises(BadMessage, match="expected 'map'"):
        position_fix_from_msg(fix)


def test_a_handover_keeps_its_measurements_order_and_an_epoch_its_two_stamps():
    entries = [("/auv/imu", 1_512_500_000), ("/auv/dvl", 1_400_000_000), ("/auv/imu", 1_525_000_000),
               ("/auv/position_fix", 900_000_000)]
    data = handover_data(1_600_000_000, entries)
    assert read_handover(data) == (1_600_000_000, entries)
    assert read_handover(handover_data(0, [])) == (0, [])
    epoch = deserialize_message(serialize_message(epoch_msg(1_600_000_000, 1_400_000_000)), type(epoch_msg(0, 0)))
    assert epoch.source == "navigation" and epoch_from_msg(epoch) == (1_600_000_000, 1_400_000_000)


@pytest.mark.parametrize("values, field", [({"0": "/auv/imu twelve"}, "status[0].values[0]"),
                                           ({"1": "/auv/imu 12"}, "status[0].values[0]"),
                                           ({"0": "/auv/imu 12", "1": ""}, "status[0].values[1]")])
def test_an_unusable_handover_is_refused_naming_its_field(values, field):
    with pytest.raises(BadMessage, match=field.replace("[", r"\[").replace("]", r"\]")):
        read_handover(diagnostic_array_data(0, [(b"\x00", "sensors", "", "auv", values)]))
    with pytest.raises(BadMessage, match="status"):
        read_handover(diagnostic_array_data(0, [(b"\x00", "plant", "", "auv", {})]))
    with pytest.raises(BadMessage, match="time_ref"):
        epoch_from_msg(epoch_msg(100, 200))        # an estimate from after the sample it serves
