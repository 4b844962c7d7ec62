"""`auv-sil record`, `auv-sil bag info` and `auv-sil bag play`: what `ros2 bag record`,
`ros2 bag info` and `ros2 bag play` do, for the user whose ROS 2 comes from PyPI (no ros2 CLI,
no rosbag2). (`auv-sil bag recover`, as `ros2 bag reindex`, is auv_sim.recording.bag.recover.)

`record` runs a Recorder node (auv_sim.recording.recorder) until Ctrl-C. `info` reads the MCAP
file itself (not only metadata.yaml, which a killed recorder leaves stale), so its counts are
what the file holds. `play` republishes every message's recorded CDR bytes as they are (raw
publish: no deserialize/serialize round trip), spaced by the differences of their log times
divided by `rate`; a topic whose message package is not installed (a run's /tf and /tf_static where
tf2_msgs is not: it is not on PyPI) is not played, and `play` says so. Log times in this project's
bags are the graph's sim time (the plant's /clock, 0 at the start of the run), not wall-clock time;
both tools say so.
"""

import math
import sys
import time
from collections import Counter
from dataclasses import dataclass
from pathlib import Path

import rclpy
from mcap.reader import make_reader
from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions
from rosgraph_msgs.msg import Clock

from auv_msgs_py.core.params import ConfigError
from auv_msgs_py.ros.conversions import time_msg
from auv_msgs_py.ros.node_support import StopRequest, spin_until
from auv_msgs_py.ros.qos import CLOCK_QOS
from auv_msgs_py.ros.topics import CLOCK, PARAMETER_EVENTS, VEHICLE_NAMESPACE, message_class
from auv_sim.recording.bag import BagError, bag_file, offered_durability, read_messages, read_metadata
from auv_sim.recording.recorder import Recorder

TIME_NOTE = "log times are sim time (the graph's /clock, 0 at the start of the run), not wall-clock time"
SUBSCRIBER_TIMEOUT_S = 30.0
# A publisher sees a subscriber before that subscriber has matched the publisher; what is published in
# between is lost to it (a transient-local one gets only the last message, late). Give it this long.
MATCH_GRACE_S = 1.0
ACK_TIMEOUT_S = 10.0
# Played topics must not lose a message to a slow listener: reliable, with a deep history; a latched
# (transient-local) topic keeps every played message, so that two published back to back both arrive.
PLAY_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1000,
                      reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE)
PLAY_LATCHED_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1000,
                              reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)


def record(bag, topics, domain_id=None, namespace=VEHICLE_NAMESPACE):
    """Record until Ctrl-C (or SIGTERM) `topics`, by default every topic of the vehicle in `namespace`; returns the
    exit status."""
    stop = StopRequest()
    rclpy.init(domain_id=domain_id, signal_handler_options=SignalHandlerOptions.NO)
    node = Recorder(bag, topics, vehicles=(namespace,),
                    parameter_overrides=[Parameter("use_sim_time", value=True)])
    try:
        spin_until(node, stop)
    finally:
        node.close()
        failure = node.failure
        node.destroy_node()
        rclpy.try_shutdown()
    print(f"recorded {bag.message_count} messages to {bag.directory}")
    if failure:
        print(f"auv-sil: {failure}", file=sys.stderr)
        return 1
    return 0


@dataclass(frozen=True)
class TopicSummary:
    name: str
    type_name: str
    serialization: str
    count: int
    durability: str


@dataclass(frozen=True)
class BagSummary:
    path: Path
    size_bytes: int
    storage: str
    distro: str
    start_ns: int
    end_ns: int
    message_count: int
    topics: tuple
    chunk_compression: str
    file_compression: str
    complete: bool
    custom_data: dict

    @property
    def duration_ns(self):
        return self.end_ns - self.start_ns


def _metadata_or_none(directory):
    directory = Path(directory)
    if directory.is_file():
        return None
    return read_metadata(directory)


def summarize(bag):
    """What the bag (a rosbag2 directory or its .mcap file) holds, read from the file."""
    bag = Path(bag)
    if not bag.exists():
        raise BagError(f"{bag}: no such bag (neither a directory nor a file)")
    metadata = _metadata_or_none(bag) or {}
    path = bag_file(bag)
    messages, complete = read_messages(path)
    counts = Counter(m.topic for m in messages)
    times = [m.log_time for m in messages]
    durability = {t["topic_metadata"]["name"]: offered_durability(t["topic_metadata"]["offered_qos_profiles"])
                  for t in metadata.get("topics_with_message_count", [])
                  if t["topic_metadata"].get("offered_qos_profiles")}
    topics, compression = {}, set()
    with open(path, "rb") as stream:
        reader = make_reader(stream)
        summary = reader.get_summary() if complete else None
        channels = summary.channels.values() if summary else []
        schemas = summary.schemas if summary else {}
        for channel in channels:
            topics[channel.topic] = TopicSummary(channel.topic, schemas[channel.schema_id].name,
                                                 channel.message_encoding, counts[channel.topic],
                                                 durability.get(channel.topic, "volatile"))
        if summary:
            compression = {index.compression or "none" for index in summary.chunk_indexes}
    for message in messages:        # an unfinished file has no summary: its messages name the topics
        if message.topic not in topics:
            topics[message.topic] = TopicSummary(message.topic, message.type_name, "cdr", counts[message.topic],
                                                 durability.get(message.topic, "volatile"))
    return BagSummary(path=path, size_bytes=path.stat().st_size, storage=metadata.get("storage_identifier", "mcap"),
                      distro=metadata.get("ros_distro", "unknown"), start_ns=min(times, default=0),
                      end_ns=max(times, default=0), message_count=len(messages),
                      topics=tuple(sorted(topics.values(), key=lambda t: t.name)),
                      chunk_compression=", ".join(sorted(compression)) or "unknown (file not finalized)",
                      file_compression=metadata.get("compression_format") or "none", complete=complete,
                      custom_data=metadata.get("custom_data") or {})


def _seconds(ns):
    return f"{ns // 1_000_000_000}.{ns % 1_000_000_000:09d}"


def format_info(summary: BagSummary):
    """The summary laid out as `ros2 bag info` prints it, the time base stated."""
    width = max((len(t.name) for t in summary.topics), default=0)
    type_width = max((len(t.type_name) for t in summary.topics), default=0)
    lines = [f"Files:             {summary.path.name}",
             f"Bag size:          {summary.size_bytes / 2**20:.1f} MiB",
             f"Storage id:        {summary.storage}",
             f"ROS Distro:        {summary.distro}",
             f"Compression:       {summary.file_compression} (MCAP chunks: {summary.chunk_compression})",
             f"Duration:          {_seconds(summary.duration_ns)}s",
             f"Start:             {_seconds(summary.start_ns)} s sim time",
             f"End:               {_seconds(summary.end_ns)} s sim time",
             f"Time:              {TIME_NOTE}",
             f"Messages:          {summary.message_count}"]
    for i, topic in enumerate(summary.topics):
        lines.append(("Topic information: " if i == 0 else " " * 19)
                     + f"Topic: {topic.name:{width}s} | Type: {topic.type_name:{type_width}s} | "
                     f"Count: {topic.count} | Serialization Format: {topic.serialization}")
    if summary.custom_data:
        lines.append("Custom data:       " + ", ".join(f"{k}={v}" for k, v in summary.custom_data.items()))
    if not summary.complete:
        lines.append("Incomplete:        the file was not finalized (a killed recorder); counted up to its "
                     "last complete chunk")
    return "\n".join(lines)


def check_rate(rate):
    """A playback rate must be a positive, finite number."""
    if not (isinstance(rate, (int, float)) and math.isfinite(rate) and rate > 0):
        raise ConfigError(f"--rate: expected a positive number, got {rate!r}")
    return float(rate)


def playlist(bag, topics=None, clock=False):
    """The messages `play` sends, in log-time order, and the topics' (type, durability); /parameter_events
    only when `topics` names it."""
    summary = summarize(bag)
    present = {t.name: t for t in summary.topics}
    if topics:
        missing = [t for t in topics if t not in present]
        if missing:
            raise ConfigError(f"--topics: {', '.join(missing)} not in {bag} (it holds {', '.join(present)})")
    # rclpy's /parameter_events is a record of what was set on which node, not data to replay: played
    # into a live graph it would tell every parameter tool of sets that never happened. Only on request.
    chosen = set(topics or (name for name in present if name != PARAMETER_EVENTS))
    if clock:
        chosen.discard(CLOCK)       # the player's own /clock replaces the recorded one
    messages, _ = read_messages(summary.path)
    selected = sorted((m for m in messages if m.topic in chosen), key=lambda m: m.log_time)
    return selected, {name: present[name] for name in sorted(chosen)}


def play(bag, rate=1.0, topics=None, clock=False, domain_id=None, wait_for_subscribers=False,
         report=lambda line: print(line, file=sys.stderr)):
    """Republish a bag with its recorded timing scaled by 1/rate; the exit status.

    With `clock`, /clock is published with each message's log time before the message (and the
    bag's own /clock is not replayed). With `wait_for_subscribers`, playing starts only when
    every played topic has a subscriber, and MATCH_GRACE_S more (so that a listener started with it
    misses nothing).
    """
    rate = check_rate(rate)
    messages, chosen = playlist(bag, topics, clock)
    stop = StopRequest()
    rclpy.init(domain_id=domain_id, signal_handler_options=SignalHandlerOptions.NO)
    node = Node("auv_sil_player")
    try:
        publishers, unplayable = {}, {}
        for name, t in chosen.items():
            try:
                message_type = message_class(t.type_name)
            except ModuleNotFoundError as missing:      # tf2_msgs is not on PyPI: a bag's /tf cannot be played here
                unplayable[name] = f"{t.type_name}: {missing.name} is not installed"
                continue
            publishers[name] = node.create_publisher(
                message_type, name, PLAY_LATCHED_QOS if t.durability == "transient_local" else PLAY_QOS)
        if unplayable:
            report("not played: " + ", ".join(f"{name} ({why})" for name, why in unplayable.items()))
            messages = [m for m in messages if m.topic in publishers]
        # /clock as the graph's plant and rosbag2's player offer it (rclcpp's ClockQoS, auv_msgs_py.ros.qos),
        # so that every reader of the graph's /clock, the recorder's and rclpy's time source included, takes it.
        clock_publisher = node.create_publisher(Clock, CLOCK, CLOCK_QOS) if clock else None
        if wait_for_subscribers and not _wait_for(publishers.values(), stop):
            if stop.requested:
                return 0
            report(f"auv-sil: no subscriber on every played topic within {SUBSCRIBER_TIMEOUT_S:.0f} s")
            return 1
        report(f"playing {len(messages)} messages on {len(publishers)} topic(s) at {rate:g}x ({TIME_NOTE})")
        started, first, last_clock, sent = time.monotonic(), (messages[0].log_time if messages else 0), None, 0
        for message in messages:
            due = started + (message.log_time - first) * 1e-9 / rate
            while not stop.requested and (remaining := due - time.monotonic()) > 0:
                time.sleep(min(remaining, 0.1))
            if stop.requested:
                break
            if clock_publisher is not None and message.log_time != last_clock:
                clock_publisher.publish(Clock(clock=time_msg(message.log_time)))
                last_clock = message.log_time
            publishers[message.topic].publish(message.data)
            sent += 1
        if not stop.requested:      # every message delivered before the publishers go
            for publisher in [*publishers.values(), *filter(None, [clock_publisher])]:
                publisher.wait_for_all_acked(Duration(seconds=ACK_TIMEOUT_S))
        report(f"played {sent} of {len(messages)} messages")
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


def _wait_for(publishers, stop):
    deadline = time.monotonic() + SUBSCRIBER_TIMEOUT_S
    while not stop.requested and time.monotonic() < deadline:
        if all(p.get_subscription_count() > 0 for p in publishers):
            time.sleep(MATCH_GRACE_S)
            return True
        time.sleep(0.05)
    return False
