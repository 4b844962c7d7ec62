"""`auv-sil record` and `auv-sil echo`: what `ros2 bag record` and `ros2 topic echo` do,
for the user whose ROS 2 comes from PyPI (no ros2 CLI, no rosbag2)."""

import array
import signal
import sys
import time

import rclpy
import yaml
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy

from auv_msgs_py.topics import LATCHED_QOS, STREAM_QOS, message_class
from auv_sim.recorder import Recorder

DISCOVERY_TIMEOUT_S = 10.0


def _stop_on_sigterm():
    """SIGTERM ends a tool like Ctrl-C does: cleanly, the bag finalized."""
    signal.signal(signal.SIGTERM, lambda *_: rclpy.try_shutdown())


def record(bag, topics, domain_id=None):
    """Record until Ctrl-C (or SIGTERM); returns the exit status."""
    rclpy.init(domain_id=domain_id)
    _stop_on_sigterm()
    node = Recorder(bag, topics, parameter_overrides=[Parameter("use_sim_time", value=True)])
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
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


def as_plain_data(msg):
    """A message as nested dicts and lists, in field order, for YAML."""
    if hasattr(msg, "get_fields_and_field_types"):
        return {name: as_plain_data(getattr(msg, name)) for name in msg.get_fields_and_field_types()}
    if isinstance(msg, (list, tuple, array.array)) or type(msg).__module__ == "numpy":
        return [as_plain_data(item) for item in msg]
    return msg


def echo(topic, domain_id=None, count=None):
    """Print each message on `topic` as YAML, `---` between them, until Ctrl-C or `count`."""
    rclpy.init(domain_id=domain_id)
    _stop_on_sigterm()
    node = Node("auv_sil_echo")
    printed = 0
    try:
        deadline = time.monotonic() + DISCOVERY_TIMEOUT_S
        types = {}
        while topic not in types:
            if time.monotonic() > deadline:
                print(f"auv-sil: error: no publisher on {topic} within {DISCOVERY_TIMEOUT_S:.0f} s",
                      file=sys.stderr)
                return 2
            rclpy.spin_once(node, timeout_sec=0.1)
            types = dict(node.get_topic_names_and_types())
        publishers = node.get_publishers_info_by_topic(topic)
        latched = bool(publishers) and all(
            info.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL for info in publishers)

        def show(msg):
            nonlocal printed
            print(yaml.safe_dump(as_plain_data(msg), sort_keys=False, default_flow_style=False) + "---",
                  flush=True)
            printed += 1
            if count and printed >= count:
                rclpy.try_shutdown()

        node.create_subscription(message_class(types[topic][0]), topic, show,
                                 LATCHED_QOS if latched else STREAM_QOS)
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0
