"""The recorder node: topics as serialized messages into a rosbag2 MCAP bag.

It subscribes raw (the CDR bytes as they arrive, no deserialize/serialize round trip)
and logs each message at the graph's sim time, kept monotonic: the time of the newest /clock
message this recorder has taken itself when it records /clock (a /clock message at the time it
carries; then /clock and the odometry of one sample share their log time, whatever order the
node's own time source sees /clock in), else the node's `use_sim_time` clock. Topics
of the SIL graph are subscribed at once; any other requested topic when discovery
shows it. A write that fails mid-run (disk full, file gone) stops the recording
loudly, on the log and on /diagnostics, and leaves the graph running.

Each topic's recorded QoS (offered_qos_profiles) is what rosbag2 (Jazzy) records: the profile each of its
publishers offered (node.get_publishers_info_by_topic: the real reliability, durability and liveliness
lease, one entry per publisher, /diagnostics' several), as discovery knew them when the topic's first
message came (rosbag2 takes them when it subscribes to a topic it has discovered; the graph's topics
are subscribed here before their publishers exist, so that none of their messages is missed). A topic
subscribed is listed in metadata.yaml from the start (so a killed recorder's bag lists it), its profiles
from its first message on; one that never carried a message gets those known at the end.
The readers request what a listener of the graph needs (auv_msgs_py.ros.qos.listener_qos); another
requested topic is read as `ros2 bag record` reads it (auv_msgs_py.ros.qos.requested_for).

The transform tree (/tf, /tf_static; auv_msgs_py.core.frames) is recorded from /auv/odom when both are
asked for (by default they are): at each odometry message, at its log time, its odom -> base_link on /tf,
and before the first one map -> odom on /tf_static, each with the QoS tf2's broadcasters (and the plant)
offer (transient-local for /tf_static). Made here rather than subscribed, because tf2_msgs is not on PyPI:
where it is not importable no node can publish /tf (auv_msgs_py.ros.topics), and the bag still holds the tree. Where it
is, the plant's /tf carries the same bytes (auv_msgs_py.ros.wire.odometry_transform_data of the same
odometry), so the bag is the same on either machine.
"""

from rclpy.clock import Clock, ClockType
from rclpy.node import Node

from auv_msgs_py.ros.conversions import BadMessage
from auv_msgs_py.ros.node_support import Diagnostics
from auv_msgs_py.ros.qos import TRANSFORM_WRITER_QOS, listener_qos, requested_for
from auv_msgs_py.ros.topics import (
    CLOCK,
    ODOM,
    PARAMETER_EVENTS,
    PARAMETER_EVENTS_TYPE,
    TF,
    TF_MESSAGE_TYPE,
    TF_STATIC,
    TOPIC_TYPES,
    TRANSFORM_TOPICS,
    VEHICLE_NAMESPACE,
    in_namespace,
    message_class,
    type_name,
)
from auv_msgs_py.ros.wire import (
    frame_prefix,
    later_clock,
    odometry_transform_data,
    read_stamp,
    static_transform_data,
)
from auv_sim.recording.bag import BagWriter, offered_profile

DISCOVERY_PERIOD_S = 0.5
NODE_NAME = "recorder"      # the recorder node's name, in the root namespace


class Recorder(Node):
    """Records `topics` (full names; by default every topic of the graph's vehicles, those in `vehicles`, their
    namespaces, and `with_parameter_events`: rclpy's /parameter_events, what was set on which node and when) into
    `bag`; a topic of theirs is read as the graph's own (its type and listener QoS,
    auv_msgs_py.ros.topics), and each one's odometry makes its part of the transform tree. Several vehicles' frames
    are told apart by their namespace, as REP 105 has it for several robots: map -> auv2/odom -> auv2/base_link."""

    def __init__(self, bag: BagWriter, topics=None, vehicles=(VEHICLE_NAMESPACE,), with_parameter_events=False,
                 **kwargs):
        super().__init__(NODE_NAME, **kwargs)
        self.bag = bag
        self.failure = None
        self._wanted = (list(topics) if topics else
                        list(dict.fromkeys(in_namespace(t, ns) for ns in vehicles
                                           for t in (*TOPIC_TYPES, *TRANSFORM_TOPICS)))
                        + ([PARAMETER_EVENTS] if with_parameter_events else []))
        self._graph_topics = {in_namespace(topic, ns): topic for ns in vehicles for topic in TOPIC_TYPES}
        # Each vehicle's odometry, and the prefix of its frames in the transform tree (none for a vehicle alone).
        self._odometry = {in_namespace(ODOM, ns): (frame_prefix(ns) if len(vehicles) > 1 else "") for ns in vehicles}
        self._subscribed = {}
        self._types = {}                # topic -> its type's name, for the bag once its first message comes
        # The transform topics made from /auv/odom (none when the odometry is not recorded: then they are
        # subscribed when discovery shows them, as any other topic).
        self._transforms = ([t for t in TRANSFORM_TOPICS if t in self._wanted]
                            if any(odometry in self._wanted for odometry in self._odometry) else [])
        self._static_written = set()    # the frame prefixes whose map -> odom is recorded
        self._last_log_time = 0
        self._clock_taken = 0           # the newest time /clock carried, as this recorder took it
        # Callables (topic, data, log_time) fed every message as it is logged: the live view taps the
        # recording's subscriptions instead of adding its own to the lockstep loop.
        self.listeners = []
        self._diagnostics = Diagnostics(self)
        for topic in self._wanted:
            if topic in self._graph_topics:
                graph_topic = self._graph_topics[topic]
                self._subscribe(topic, type_name(TOPIC_TYPES[graph_topic]), listener_qos(graph_topic))
            elif topic == PARAMETER_EVENTS:     # rclpy's, volatile: from the start, or a set mid-run is missed
                self._subscribe(topic, PARAMETER_EVENTS_TYPE, listener_qos(topic))
        for topic in self._transforms:
            self.bag.add_topic(topic, TF_MESSAGE_TYPE, [profile_of(TRANSFORM_WRITER_QOS[topic])])
        if len(self._subscribed) + len(self._transforms) < len(self._wanted):
            # On the steady clock: the recorder runs on sim time, and /clock may not be there yet (or at all).
            self.create_timer(DISCOVERY_PERIOD_S, self._discover, clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.get_logger().info(f"recording {len(self._wanted)} topic(s) to {bag.directory}")

    def _discover(self):
        for topic, types in self.get_topic_names_and_types():
            if topic in self._wanted and topic not in self._subscribed and topic not in self._transforms and types:
                publishers = self.get_publishers_info_by_topic(topic)
                self._subscribe(topic, types[0], requested_for(info.qos_profile for info in publishers))

    def _subscribe(self, topic, type_text, qos):
        self._types[topic] = type_text
        self.bag.list_topic(topic, type_text)
        self._subscribed[topic] = self.create_subscription(
            message_class(type_text), topic, lambda data, t=topic: self._write(t, data), qos, raw=True)

    def _add_to_bag(self, topic):
        """The topic into the bag, with the profiles its publishers offered (module docstring)."""
        self.bag.add_topic(topic, self._types[topic],
                           [profile_of(info.qos_profile) for info in self.get_publishers_info_by_topic(topic)])

    def _write(self, topic, data):
        if topic == CLOCK:
            self._clock_taken = later_clock(self._clock_taken, data)
        now = self._clock_taken if CLOCK in self._subscribed else self.get_clock().now().nanoseconds
        self._last_log_time = max(self._last_log_time, now)
        for listener in self.listeners:
            listener(topic, data, self._last_log_time)
        self._record(topic, data)
        if topic in self._odometry and self._transforms:
            self._record_transforms(data, self._odometry[topic])

    def _record_transforms(self, odometry, prefix):
        """/tf_static (once for each vehicle, first) and /tf of one odometry message, at its log time, the vehicle's
        frames with `prefix`; an odometry that places no base_link in map gives none."""
        try:
            tree = odometry_transform_data(odometry, prefix)
        except BadMessage:
            return
        if TF_STATIC in self._transforms and prefix not in self._static_written:
            self._static_written.add(prefix)
            self._record(TF_STATIC, static_transform_data(read_stamp(odometry), prefix))
        if TF in self._transforms:
            self._record(TF, tree)

    def _record(self, topic, data):
        if self.failure or self.bag.closed:
            return
        try:
            if topic in self._types and not self.bag.has_channel(topic):
                self._add_to_bag(topic)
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
        """Finalize the bag (summary, metadata.yaml), every subscribed topic listed; a failure is reported,
        not raised."""
        if self.bag.closed:
            return
        try:
            for topic in self._subscribed:
                if not self.failure and not self.bag.has_channel(topic):
                    self._add_to_bag(topic)     # the topics that carried nothing
            self.bag.close()
        except OSError as exc:
            self.failure = f"cannot finalize {self.bag.path} ({exc.strerror or exc})"
            self.get_logger().error(self.failure)


def profile_of(qos):
    """An rclpy QoSProfile as rosbag2 records a publisher's offered one (auv_sim.recording.bag.offered_profile):
    its policies and durations; its history as discovery reports every writer's, unknown (depth 0)."""
    return offered_profile(qos.reliability.name.lower(), qos.durability.name.lower(), qos.liveliness.name.lower(),
                           qos.liveliness_lease_duration.nanoseconds, qos.deadline.nanoseconds,
                           qos.lifespan.nanoseconds,
                           avoid_ros_namespace_conventions=qos.avoid_ros_namespace_conventions)
