"""The bringup's listener: a RunAssembler (auv_sim.sil.run_log) fed by subscriptions.

It also speaks for the launcher: a node process that exits or is respawned is a fault event
it publishes on /diagnostics, so that it reaches the run's faults exactly as the recorder
keeps it in the bag (and the report from the bag counts it alike).
"""

from rclpy.node import Node

from auv_msgs_py.ros.conversions import BadMessage
from auv_msgs_py.ros.node_support import Diagnostics, StampGate
from auv_msgs_py.ros.qos import RECORD_QOS
from auv_msgs_py.ros.topics import DIAGNOSTICS, ODOM, TOPIC_TYPES
from auv_msgs_py.ros.wire import read_stamp
from auv_sim.sil.run_log import RunAssembler


class Monitor(RunAssembler, Node):
    """The bringup's listener: a RunAssembler fed by subscriptions."""

    def __init__(self, **kwargs):
        Node.__init__(self, "sil_monitor", **kwargs)
        RunAssembler.__init__(self)
        self._diagnostics = Diagnostics(self)
        self._reported = 0
        self.heard = dict.fromkeys(self.topics, 0)     # messages received per topic (for the settle wait)
        # Raw: the assembler reads the CDR bytes (auv_msgs_py.ros.wire); the mission's progress included,
        # every status, not the newest.
        for topic in self.topics:
            self.create_subscription(TOPIC_TYPES[topic], topic, lambda data, t=topic: self._hear(t, data), RECORD_QOS,
                                     raw=True)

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

    def fault(self, kind, message, values):
        """A fault the launcher saw, stamped with the newest sample (the sim time it happened at);
        numbered, so that two at the same sample (a node dying twice at t_0) stay two."""
        self._reported += 1
        self.get_logger().error(message)
        published = self._diagnostics.fault(self.latest_stamp or 0, kind, message, {**values, "detail": self._reported})
        self.add(DIAGNOSTICS, published)    # at once, not when it comes back (the same key: counted once)
