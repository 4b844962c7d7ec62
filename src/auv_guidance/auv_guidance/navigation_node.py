"""navigation_node: the navigation filter; turns the sensors' messages into a navigation odometry.

Subscribes the IMU (/auv/imu, sensor_msgs/Imu), the DVL (/auv/dvl, TwistWithCovarianceStamped in
dvl_link), the depth sensor (/auv/pressure, FluidPressure) and position fixes (/auv/position_fix,
PoseWithCovarianceStamped in map), each stamped with the time it was taken, in any order and late;
publishes /auv/navigation/odom (nav_msgs/Odometry, map -> base_link, REP 103/105) with the filter's
covariances: its estimate at each sample boundary (sample_time_s) that the IMU's samples reach,
stamped with that time, so its age is header.stamp against the reader's clock. The filter is
auv_guidance.core.navigator's (`navigation.*`: the sensors' noise, mounting and the buffer of late
measurements); the plain loop runs the same core.

Beside the loop (free-running, `sil.lockstep: false`, or with navigation.enabled false, the controllers
flying on the plant's odometry): the node knows nothing of a launch. Its filter starts at the first
position fix stamped at or after an IMU sample, with the IMU's (AHRS) attitude and the newest DVL
velocity (Navigator, module docstring), and publishes nothing before it; it publishes an estimate each
time its IMU reaches a new sample boundary. A user puts it between their sensors and the MPC by
remapping the MPC's and guidance's odometry to its output. A respawned node is the same: a new filter,
started at its first fix, so after a respawn the estimate differs from the one the node before it would
have given, by the start's error, which the filter's covariance then states.

In the lockstep chain (`sil.lockstep` and navigation.enabled: `auv-sil run` so starts it), the node is a
link of the chain, and flies the plain loop's navigation bit for bit. Its filter starts at the launch,
as the plain loop's does (from the launch pose of plant.initial_position_m and plant.initial_yaw_deg, at
rest, less the error its seed draws). For each sample the plant lists what the sample brought
(/auv/sensors/handover, every measurement's topic and stamp, in the order measured; DDS orders one
topic's samples but not several topics'): once each of those has arrived the node fuses them in that
order, publishes the estimate the sample gets (/auv/navigation/odom, stamped with its own time) and then
which estimate serves the sample (/auv/navigation/epoch, sensor_msgs/TimeReference: header.stamp the
sample's, time_ref the estimate's), on which the MPC node plans (auv_mpc.mpc_node). Its inputs are read
transient-local, as the plant offers them in the chain (auv_msgs_py.ros.qos.CHAIN_QOS), so a node that
matched the plant late still gets every measurement. A re-sent handover
(the plant re-sends its state while it waits) gets the same answer again, estimate and epoch. A
respawned node in lockstep carries on from the state the node before it kept in navigation.checkpoint_file
(every CHECKPOINT_EVERY samples it answered; auv_guidance.core.navigation_checkpoint; `auv-sil run
--processes` names one), fusing the plant's history from there: the same estimates as before at any time
of the run (tested). Without a checkpoint (none named, or killed before its first) it starts at the launch
and fuses the plant's history anew, which the writers keep for STREAM_DEPTH samples per topic: the same
estimates while that history reaches back to t_0; past it, the chain waits, and the run ends as a stall
(its bag and its log say so).

A measurement older than the filter's buffer is refused and reported on /diagnostics.
"""

import os

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseWithCovarianceStamped, TwistWithCovarianceStamped
from nav_msgs.msg import Odometry
from sensor_msgs.msg import FluidPressure, Imu, TimeReference

from auv_guidance.core.navigation_checkpoint import (
    CHECKPOINT_EVERY,
    NavigationCheckpoint,
    read_checkpoint,
    write_checkpoint,
)
from auv_guidance.core.navigation_measurements import DepthPressure, DvlVelocity, ImuSample, PositionFix
from auv_guidance.core.navigator import AttitudeReading, Navigator, read_navigation
from auv_msgs_py.core.clock import sample_ns
from auv_msgs_py.core.frames import as_measured, covariances_to_enu_flu, launch_eta, quaternion_from_euler
from auv_msgs_py.core.params import Section, SilParameters
from auv_msgs_py.ros.conversions import BadMessage
from auv_msgs_py.ros.lifecycle import ManagedNode
from auv_msgs_py.ros.navigation_messages import (
    dvl_from_msg,
    epoch_msg,
    imu_from_msg,
    position_fix_from_msg,
    pressure_from_msg,
    read_handover,
)
from auv_msgs_py.ros.node_support import OK, WARN, Diagnostics, run_node
from auv_msgs_py.ros.parameters import declare_sections
from auv_msgs_py.ros.qos import CHAIN_INPUT_QOS, INPUT_QOS, WRITER_QOS
from auv_msgs_py.ros.topics import (
    DVL,
    IMU,
    NAVIGATION_EPOCH,
    NAVIGATION_ODOM,
    POSITION_FIX,
    PRESSURE,
    SENSOR_HANDOVER,
    relative,
)
from auv_msgs_py.ros.wire import odometry_data

SECTIONS = ("sample_time_s", "navigation", "sil")
GRAVITY_PARAMETER = "vehicle.gravity_mps2"      # the world the IMU measures in
# Where the plant starts: a navigation started at the launch (lockstep) starts there.
LAUNCH_PARAMETERS = ("plant.initial_position_m", "plant.initial_yaw_deg")


def filter_input(topic, msg):
    """The navigation core's inputs of one sensor message (checked by auv_msgs_py.ros.navigation_messages).

    Returns
    -------
    list
        [AttitudeReading, ImuSample] for an IMU message, one DvlVelocity, DepthPressure or PositionFix
        for the others, each with the message's stamp.

    Raises
    ------
    BadMessage
        Naming the field that is not finite, out of bounds, or in another frame.
    """
    if topic == IMU:
        stamp, attitude, rate, force, _ = imu_from_msg(msg)
        return [AttitudeReading(stamp, quaternion_from_euler(*attitude)), ImuSample(stamp, force, rate)]
    if topic == DVL:
        stamp, velocity, variance = dvl_from_msg(msg)
        return [DvlVelocity(stamp, velocity, _diagonal(variance))]
    if topic == PRESSURE:
        stamp, pressure, variance = pressure_from_msg(msg)
        return [DepthPressure(stamp, pressure, variance)]
    stamp, position, variance = position_fix_from_msg(msg)
    return [PositionFix(stamp, position, _diagonal(variance))]


def _diagonal(variances):
    """The covariance with `variances` on its diagonal, (3, 3) ndarray."""
    return np.diag(np.asarray(variances, dtype=float))


class NavigationNode(ManagedNode):
    """The navigation filter as a managed node (auv_msgs_py.ros.lifecycle). Inactive, it publishes nothing
    but goes on fusing what its sensors send (a filter that missed measurements would be a new start, its
    estimate a guess): free-running, its next estimate after the activation is of the filter that never
    stopped; in the lockstep chain it keeps every measurement and handover that arrives, and answers
    them, in sample order, once active."""

    def __init__(self, **kwargs):
        super().__init__("navigation", **kwargs)

    def configure(self):
        root = Section(declare_sections(self, SECTIONS, extra=(GRAVITY_PARAMETER, *LAUNCH_PARAMETERS)))
        vehicle = root.section("vehicle")
        gravity = vehicle.number("gravity_mps2")
        vehicle.finish()
        sample_time = root.number("sample_time_s")
        setup = read_navigation(root.section("navigation"), gravity)
        plant = root.section("plant")
        launch = launch_eta(plant.vector("initial_position_m"), plant.number("initial_yaw_deg"))
        plant.finish()
        # In the lockstep chain: started at the launch as the plain loop's (at rest there); else at its first fix.
        self._chain = SilParameters.from_section(root.section("sil")).lockstep and setup.enabled
        root.finish()
        self._navigator = (Navigator(setup, sample_time, *as_measured(launch, np.zeros(6))) if self._chain
                           else Navigator(setup, sample_time))
        self._sample_time, self._sample_ns = sample_time, sample_ns(1, sample_time)
        self._published = None          # the sample boundary last published [samples]
        self._last_estimate = None      # its odometry, serialized
        self._refused = 0
        self._odometry = self.create_lifecycle_publisher(Odometry, relative(NAVIGATION_ODOM),
                                                         WRITER_QOS[NAVIGATION_ODOM])
        self._diagnostics = Diagnostics(self)
        # The chain: every measurement of the plant's history, each sample's handover, the next sample to answer.
        inputs = CHAIN_INPUT_QOS if self._chain else INPUT_QOS
        for topic, kind in ((IMU, Imu), (DVL, TwistWithCovarianceStamped), (PRESSURE, FluidPressure),
                            (POSITION_FIX, PoseWithCovarianceStamped)):
            self.create_subscription(kind, relative(topic),
                                     lambda msg, topic=topic: self._on_measurement(topic, msg), inputs)
        if self._chain:
            self._arrived = {}          # (topic, stamp [ns]) -> the core's inputs, until a handover takes them
            self._handovers = {}        # sample stamp [ns] -> [(topic, stamp [ns])], until answered
            self._next = 0              # the next sample to answer [samples]
            self._answered_with = None  # (sample stamp [ns], the stamp of the estimate that served it [ns]) last
            self._checkpoint_file = setup.checkpoint_file or None
            if self._checkpoint_file and os.path.exists(self._checkpoint_file):
                self._resume(read_checkpoint(self._checkpoint_file))
            self._epoch = self.create_lifecycle_publisher(TimeReference, relative(NAVIGATION_EPOCH),
                                                          WRITER_QOS[NAVIGATION_EPOCH])
            self.create_subscription(DiagnosticArray, relative(SENSOR_HANDOVER),
                                     self._on_handover, CHAIN_INPUT_QOS, raw=True)
        self.get_logger().info(f"navigation filter: IMU {1.0 / setup.filter.imu_period_s:g} Hz, buffer "
                               f"{setup.filter.buffer_duration_s:g} s; publishing {NAVIGATION_ODOM} "
                               + ("for every sample of the lockstep chain from the launch on" if self._chain
                                  else "from the first position fix on"))

    def _resume(self, checkpoint):
        """Carry on from a respawned node's checkpoint (auv_guidance.core.navigation_checkpoint)."""
        self._navigator, self._next = checkpoint.navigator, checkpoint.next_sample
        self._published, self._refused = checkpoint.published, checkpoint.refused
        self._last_estimate, self._answered_with = checkpoint.last_estimate, checkpoint.answer
        self.get_logger().info(f"resumed from {self._checkpoint_file} at sample {self._next}")

    def _keep_checkpoint(self):
        write_checkpoint(self._checkpoint_file, NavigationCheckpoint(
            self._navigator, self._next, self._published, self._refused, self._answered_with, self._last_estimate))

    def activate(self):
        if self._chain:
            self._answer_handovers()        # the samples whose handovers came while the node was inactive

    def release(self):
        self._navigator = None

    def _on_measurement(self, topic, msg):
        try:
            inputs = filter_input(topic, msg)
        except BadMessage as error:
            self._diagnostics.drop(self.topic_name(topic), error)
            return
        if self._chain:
            self._arrived[(topic, inputs[-1].stamp_ns)] = inputs
            self._answer_handovers()
            return
        self._take(inputs)
        if topic == IMU and self.active:
            self._publish()

    def _take(self, inputs):
        self._navigator.take(inputs)
        if self._navigator.refused > self._refused:
            self._refused = self._navigator.refused
            self._diagnostics.publish(inputs[-1].stamp_ns, WARN, self._navigator.refusal,
                                      {"refused_measurements": self._refused})

    def _on_handover(self, data):
        try:
            stamp, entries = read_handover(data)
        except BadMessage as error:
            self._diagnostics.drop(self.topic_name(SENSOR_HANDOVER), error)
            return
        if self._answered_with is not None and stamp == self._answered_with[0]:
            if not self.active:
                return
            self._odometry.publish(self._last_estimate)     # a re-sent sample: the same answer again
            self._epoch.publish(epoch_msg(*self._answered_with))
        elif stamp >= sample_ns(self._next, self._sample_time):
            self._handovers[stamp] = entries
            self._answer_handovers()

    def _answer_handovers(self):
        """Answer each next sample whose handover and measurements have all arrived, in sample order (while
        active)."""
        if not self.active:
            return
        while (entries := self._handovers.get(sample := sample_ns(self._next, self._sample_time))) is not None:
            if not all(entry in self._arrived for entry in entries):
                return
            del self._handovers[sample]
            self._take([item for entry in entries for item in self._arrived.pop(entry)])
            self._answered_with = (sample, self._publish())
            self._epoch.publish(epoch_msg(*self._answered_with))
            self._next += 1
            if self._checkpoint_file and self._next % CHECKPOINT_EVERY == 0:
                self._keep_checkpoint()

    def _publish(self):
        """Publish the estimate, if its sample boundary is new; the stamp [ns] of the newest published."""
        estimate, taken_at = self._navigator.estimate()
        if estimate is None or taken_at == self._published:
            return None if self._published is None else self._published * self._sample_ns
        self._published = taken_at
        pose, twist = covariances_to_enu_flu(estimate.pose_covariance, estimate.twist_covariance)
        self._last_estimate = odometry_data(estimate.eta, estimate.nu, taken_at * self._sample_ns, pose, twist)
        self._odometry.publish(self._last_estimate)
        self._diagnostics.publish(taken_at * self._sample_ns, OK, "navigating", {"refused_measurements": self._refused})
        return taken_at * self._sample_ns


def main(argv=None):
    return run_node(NavigationNode, f"navigation_node: the navigation filter (error-state Kalman); subscribes {IMU}, "
                    f"{DVL}, {PRESSURE} and {POSITION_FIX}; publishes {NAVIGATION_ODOM}.",
                    SECTIONS, argv)
