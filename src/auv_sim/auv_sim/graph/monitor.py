"""The bringup's listener: a RunAssembler (auv_sim.recording.run_assembler) fed by subscriptions.

It also speaks for the launcher: a node process that exits or is respawned is a fault event
it publishes on /diagnostics, so that it reaches the run's faults exactly as the recorder
keeps it in the bag (and the report from the bag counts it alike).

The monitor takes every message in turn, on the launcher's one thread beside the recorder, and
under load runs seconds of wall time (tens of seconds of sim time) behind the loop. What must be
on time, the sim time a fault the launcher sees happened at and the live progress line, comes
from a NewestSample instead: readers never spun, that keep only the newest message.
"""

import time

from diagnostic_msgs.msg import DiagnosticArray
from nav_msgs.msg import Odometry
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock

from auv_msgs_py.ros.conversions import BadMessage
from auv_msgs_py.ros.node_support import Diagnostics, StampGate
from auv_msgs_py.ros.qos import listener_qos
from auv_msgs_py.ros.topics import (
    CLOCK,
    DIAGNOSTICS,
    MISSION_STATUS,
    ODOM,
    TOPIC_TYPES,
    VEHICLE_NAMESPACE,
    in_namespace,
)
from auv_msgs_py.ros.wire import later_clock, read_mission_status, read_odometry, read_stamp
from auv_sim.recording.run_assembler import RunAssembler

# The newest message only: DDS replaces what is held as each new one arrives, on its own threads.
# Best effort for odometry (ten a second of sim time, many a second of wall time): such a reader
# sends the plant's writer no acknowledgements, so it can never hold the data flow back; a sample
# it misses is followed by the next. The mission status comes rarely and must not be missed: reliable,
# transient-local as its writer (auv_msgs_py.ros.qos.PROGRESS_QOS), the newest for a reader matched late.
NEWEST_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1, reliability=ReliabilityPolicy.BEST_EFFORT,
                        durability=DurabilityPolicy.VOLATILE)
NEWEST_STATUS_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1, reliability=ReliabilityPolicy.RELIABLE,
                               durability=DurabilityPolicy.TRANSIENT_LOCAL)


class NewestSample(Node):
    """Where the loop is now: the newest odometry (stamp, pose) and mission status that DDS has
    delivered to this process, however far behind the monitor's queue is.

    The node is never added to an executor: its depth-1 readers are taken from when `refresh()`
    is called, so nothing queues behind them. Its odometry reader is one of the plant's
    listeners (the plant holds t_0 for it too: Graph counts it). It has no parameter services:
    never spun, it could not answer them (`auv-sil param list` and the live view's Parameters
    panel ask every node that has them)."""

    def __init__(self, vehicle_namespace=VEHICLE_NAMESPACE, **kwargs):
        super().__init__("sil_newest_sample", start_parameter_services=False, **kwargs)
        self._odometry = self.create_subscription(Odometry, in_namespace(ODOM, vehicle_namespace), _never_called,
                                                  NEWEST_QOS, raw=True)
        self._clock = self.create_subscription(Clock, CLOCK, _never_called, NEWEST_QOS, raw=True)
        self._clock_ns = 0              # the newest /clock: odometry far beyond it is nobody's sample
        self._status = self.create_subscription(DiagnosticArray, in_namespace(MISSION_STATUS, vehicle_namespace),
                                                _never_called, NEWEST_STATUS_QOS, raw=True)
        self.stamp = None               # the newest odometry stamp [ns]
        self.published_ns = 0           # when the plant last published it, a re-send included (system clock) [ns]
        self.eta = None                 # its pose (NED) [m, rad]
        self.progress = None            # the newest MissionProgress

    def refresh(self):
        """Take what the readers hold; the newest values stay (a message older than them is ignored)."""
        for data in _take_all(self._clock):
            self._clock_ns = later_clock(self._clock_ns, data)
        for data, info in _take_all(self._odometry, with_info=True):
            try:
                stamp, eta, _ = read_odometry(data)
            except BadMessage:
                continue
            if stamp > self._clock_ns + StampGate.FUTURE_TOLERANCE_NS:
                continue                # from the future (another publisher's): never taken as the loop's time
            if self.stamp is None or stamp >= self.stamp:
                self.stamp, self.eta = stamp, eta
                self.published_ns = max(self.published_ns, info["source_timestamp"])
        for data in _take_all(self._status):
            try:
                progress = read_mission_status(data)
            except BadMessage:
                continue
            if self.progress is None or progress.stamp >= self.progress.stamp:
                self.progress = progress
        return self

    def settled(self, since_ns, limit_s=5.0):
        """The loop's sample once the plant has published after `since_ns` (system clock [ns]:
        when a node's death was noticed), at most `limit_s` of wall time later (a dead plant
        publishes nothing), else the newest stamp.

        In lockstep the loop waits at the sample a node died in and the plant re-sends it every
        `sil.resend_period_s`, so whatever it publishes after the death is that sample, however
        far this process's DDS delivery runs behind (a loaded launcher's receive thread ran 2.7 s
        of sim time behind, longer than any quiet spell it could have waited for). Free-running,
        the loop does not wait: the next sample then."""
        deadline = time.monotonic() + limit_s
        while self.refresh().published_ns <= since_ns and time.monotonic() < deadline:
            time.sleep(0.01)
        return self.stamp


def _never_called(_):
    """The callback of a reader no executor spins (NewestSample)."""


def _take_all(subscription, with_info=False):
    """What the reader holds: each message, or with `with_info` (message, rmw message info)."""
    with subscription.handle:
        while (taken := subscription.handle.take_message(subscription.msg_type, subscription.raw)) is not None:
            yield taken if with_info else taken[0]


class Monitor(RunAssembler, Node):
    """The bringup's listener: a RunAssembler fed by subscriptions to the topics of the vehicle in
    `vehicle_namespace` (each taken under its default-namespace name, as the assembler knows it)."""

    def __init__(self, vehicle_namespace=VEHICLE_NAMESPACE, **kwargs):
        Node.__init__(self, "sil_monitor", **kwargs)
        RunAssembler.__init__(self, vehicle_namespace)
        self._diagnostics = Diagnostics(self)
        self._reported = 0
        self.heard = dict.fromkeys(self.topics, 0)     # messages received per topic (for the settle wait)
        # Raw: the assembler reads the CDR bytes (auv_msgs_py.ros.wire); the mission's progress included,
        # every status, not the newest.
        for topic in self.topics:
            self.create_subscription(TOPIC_TYPES[topic], in_namespace(topic, vehicle_namespace),
                                     lambda data, t=topic: self._hear(t, data), listener_qos(topic), raw=True)

    def _hear(self, topic, data):
        self.heard[topic] += 1
        if topic == ODOM and self._from_the_future(data):
            return                      # never taken as time: the run would "reach t_max" at once
        self.add(topic, data)

    def _from_the_future(self, data):
        try:
            stamp = read_stamp(data)
        except BadMessage:
            return False                # unusable anyway: the assembler skips it
        return stamp > self.get_clock().now().nanoseconds + StampGate.FUTURE_TOLERANCE_NS

    def fault(self, kind, message, values, stamp=None):
        """A fault the launcher saw at sim time `stamp` [ns] (the loop's newest sample then: a
        NewestSample's; by default the newest this monitor has heard); numbered, so that two at
        the same sample (a node dying twice at t_0) stay two."""
        self._reported += 1
        self.get_logger().error(message)
        stamp = max(s for s in (stamp, self.latest_stamp, 0) if s is not None)
        published = self._diagnostics.fault(stamp, kind, message, {**values, "detail": self._reported})
        self.add(DIAGNOSTICS, published)    # at once, not when it comes back (the same key: counted once)
