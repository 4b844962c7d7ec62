"""The recorder node: topics as serialized messages into a rosbag2 MCAP bag.

It subscribes raw (the CDR bytes as they arrive, no deserialize/serialize round trip)
and logs each message at the graph's sim time, kept monotonic: the time of the newest /clock
message this recorder has taken itself when it records /clock (a /clock message at the time it
carries; then /clock and the odometry of one sample share their log time, whatever order the
node's own time source sees /clock in), else the node's `use_sim_time` clock. Topics
of the SIL graph are subscribed at once; any other requested topic when discovery
shows it. A write that fails mid-run (disk full, file gone) stops the recording
loudly, on the log and on /diagnostics, and leaves the graph running.
"""

from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy

from auv_msgs_py.ros.node_support import Diagnostics
from auv_msgs_py.ros.qos import INPUT_QOS, RECORD_LATCHED_QOS, RECORD_QOS
from auv_msgs_py.ros.topics import (
    CLOCK,
    LATCHED_TOPICS,
    PARAMETER_EVENTS,
    PARAMETER_EVENTS_TYPE,
    TOPIC_TYPES,
    WAYPOINTS,
    message_class,
    type_name,
)
from auv_msgs_py.ros.wire import later_clock
from auv_sim.recording.bag import BagWriter

DISCOVERY_PERIOD_S = 0.5
NODE_NAME = "recorder"      # the recorder node's name, in the root namespace


class Recorder(Node):

    def __init__(self, bag: BagWriter, topics=None, **kwargs):
        super().__init__(NODE_NAME, **kwargs)
        self.bag = bag
        self.failure = None
        self._wanted = list(topics) if topics else list(TOPIC_TYPES)
        self._subscribed = {}
        self._last_log_time = 0
        self._clock_taken = 0           # the newest time /clock carried, as this recorder took it
        # Callables (topic, data, log_time) fed every message as it is logged: the live view taps the
        # recording's subscriptions instead of adding its own to the lockstep loop.
        self.listeners = []
        self._diagnostics = Diagnostics(self)
        for topic in self._wanted:
            if topic in TOPIC_TYPES:
                self._subscribe(topic, type_name(TOPIC_TYPES[topic]), topic in LATCHED_TOPICS)
            elif topic == PARAMETER_EVENTS:     # rclpy's, volatile: from the start, or a set mid-run is missed
                self._subscribe(topic, PARAMETER_EVENTS_TYPE, False)
        if len(self._subscribed) < len(self._wanted):
            # On the steady clock: the recorder runs on sim time, and /clock may not be there yet (or at all).
            self.create_timer(DISCOVERY_PERIOD_S, self._discover, clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.get_logger().info(f"recording {len(self._wanted)} topic(s) to {bag.directory}")

    def _discover(self):
        for topic, types in self.get_topic_names_and_types():
            if topic in self._wanted and topic not in self._subscribed and types:
                publishers = self.get_publishers_info_by_topic(topic)
                latched = bool(publishers) and all(
                    info.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL for info in publishers)
                self._subscribe(topic, types[0], latched)

    def _subscribe(self, topic, type_text, transient):
        # The graph's own writers are all transient-local (auv_msgs_py.ros.qos), the mission's Path
        # with depth 1; another tool's transient-local writer is read as deep as ours, a volatile one volatile.
        ours = topic in TOPIC_TYPES
        self.bag.add_topic(topic, type_text, "transient_local" if transient or ours else "volatile")
        qos = RECORD_LATCHED_QOS if topic == WAYPOINTS else RECORD_QOS if ours or transient else INPUT_QOS
        self._subscribed[topic] = self.create_subscription(
            message_class(type_text), topic, lambda data, t=topic: self._write(t, data), qos, raw=True)

    def _write(self, topic, data):
        if topic == CLOCK:
            self._clock_taken = later_clock(self._clock_taken, data)
        now = self._clock_taken if CLOCK in self._subscribed else self.get_clock().now().nanoseconds
        self._last_log_time = max(self._last_log_time, now)
        for listener in self.listeners:
            listener(topic, data, self._last_log_time)
        if self.failure or self.bag.closed:
            return
        try:
            self.bag.write(topic, data, self._last_log_time)
        except OSError as exc:
            self._stop(f"recording stopped: cannot write {self.bag.path} ({exc.strerror or exc})")

    def _stop(self, reason):
        self.failure = reason
        self.get_logger().error(reason)
        self._diagnostics.fault(self._last_log_time, "recorder_errors", reason,
                                {"messages_written": self.bag.message_count})
        try:
            self.bag.close()
        except OSError:
            pass

    def close(self):
        """Finalize the bag (summary, metadata.yaml); a failure is reported, not raised."""
        if self.bag.closed:
            return
        try:
            self.bag.close()
        except OSError as exc:
            self.failure = f"cannot finalize {self.bag.path} ({exc.strerror or exc})"
            self.get_logger().error(self.failure)
