"""The graph's clock when several vehicles share it: /clock at the earliest sample a vehicle still holds.

Each vehicle's lockstep chain is its own (its plant waits for its own MPC), but a graph has one /clock, and every
node's sim time is read from it (use_sim_time): two plants that each published /clock at their own pace would
move each other's nodes' time back and forth. So with `sil.shared_clock` each plant announces the sample it holds
on its vehicle's clock topic (`<namespace>/clock`) and publishes that sample only once /clock has reached it
(auv_sim.plant_node); this node publishes /clock as the earliest sample announced by the vehicles, once every
one of them has announced (a barrier, as a simulator with several robots in one world steps them together). A
vehicle whose run has ended announces the last time a Clock holds, and the others go on without it.
So each vehicle's nodes see /clock at t_k when its sample k arrives, as they do when it flies alone.
/clock is offered reliable (auv_msgs_py.ros.qos.SHARED_CLOCK_QOS): the plants read it so, and rclpy's TimeSource
(best effort) matches it as well. An announcement of a sample /clock has already reached is answered with /clock
again: a plant that missed it (its reader matched late) re-announces on its re-send period and is released.
"""

from rclpy.node import Node
from rosgraph_msgs.msg import Clock

from auv_msgs_py.core.clock import LAST_TIME_NS
from auv_msgs_py.ros.qos import SHARED_CLOCK_QOS, WRITER_QOS
from auv_msgs_py.ros.topics import CLOCK, VEHICLE_CLOCK, in_namespace
from auv_msgs_py.ros.wire import clock_data, later_clock

NODE_NAME = "sil_shared_clock"


class SharedClock(Node):
    """Publishes /clock for the vehicles in `namespaces` (module docstring)."""

    def __init__(self, namespaces, **kwargs):
        super().__init__(NODE_NAME, start_parameter_services=False, **kwargs)
        self._announced = dict.fromkeys(namespaces)        # namespace -> the sample [ns] its plant holds
        self.time_ns = None                                 # /clock as published last
        self._clock = self.create_publisher(Clock, CLOCK, SHARED_CLOCK_QOS)
        for namespace in namespaces:
            self.create_subscription(Clock, in_namespace(VEHICLE_CLOCK, namespace),
                                     lambda data, ns=namespace: self._on_announcement(ns, data),
                                     WRITER_QOS[VEHICLE_CLOCK], raw=True)

    def _on_announcement(self, namespace, data):
        self._announced[namespace] = later_clock(self._announced[namespace] or 0, data)
        if any(stamp is None for stamp in self._announced.values()):
            return                      # not every vehicle has announced t_0 yet
        earliest = min(self._announced.values())
        if earliest >= LAST_TIME_NS:
            return                      # every run has ended: the graph's time stays where the last one ended
        if self.time_ns is None or earliest > self.time_ns:
            self.time_ns = earliest
            self._clock.publish(clock_data(earliest))
        elif self._announced[namespace] <= self.time_ns:
            self._clock.publish(clock_data(self.time_ns))      # a plant that may have missed it asks again
