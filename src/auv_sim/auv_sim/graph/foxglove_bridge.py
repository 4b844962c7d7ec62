"""The live view: every topic of the graph on a Foxglove WebSocket server (foxglove-sdk), as on the wire.

`auv-sil run --foxglove` starts a LiveServer (127.0.0.1:8765 unless told otherwise) before the
graph comes up, so that a port already taken is refused before anything is recorded. The graph
hands it every message's CDR bytes as they are: from the recorder's raw subscriptions when the
run is recorded (no extra subscription in the lockstep loop), else from a FoxgloveBridge node
that subscribes raw to each topic a client watches. Each topic has its own channel, whose schema is the type's
complete ros2msg definition (the same text the bags hold, auv_sim.recording.bag.message_definition).
Foxglove decodes them as it decodes a ROS 2 bag: no JSON, no deserialize/serialize round trip
here. Log times are sim time (the plant's /clock), and the server announces that time to clients
(the Time capability), so the app's clock is the graph's. The graph stops the server when it
shuts down: the live view ends with the run.

The transform tree goes to /tf as Foxglove FrameTransforms (foxglove-sdk's schema, protobuf), made from
each /auv/odom message while a client watches /tf: map -> odom (the identity) and odom -> base_link (the
odometry's pose), both at the odometry's stamp, so that the app's 3-D panel can place what is expressed
in base_link (the wrench, the disturbance estimate) wherever a client joins. Made here, not forwarded,
because tf2_msgs is not on PyPI (auv_msgs_py.ros.topics): no node need publish /tf for the view to have it.

The server also has the Parameters capability (auv_sim.graph.foxglove_parameters): the app's
Parameters panel lists, sets and follows the parameters of the graph's nodes, changes made
elsewhere included (sent on by the server's ParameterUpdates, a client of its own on the loopback).
"""

from dataclasses import dataclass

import foxglove
from foxglove.channels import FrameTransformsChannel
from foxglove.messages import FrameTransform, FrameTransforms, Quaternion, Timestamp, Vector3
from foxglove.websocket import Capability, StatusLevel
from rclpy.clock import Clock, ClockType
from rclpy.node import Node

from auv_msgs_py.core.clock import stamp_parts
from auv_msgs_py.core.frames import MAP_FRAME, ODOM_FRAME, ODOM_IN_MAP
from auv_msgs_py.core.params import ConfigError
from auv_msgs_py.ros.conversions import BadMessage
from auv_msgs_py.ros.qos import listener_qos
from auv_msgs_py.ros.topics import CLOCK, ODOM, TF, TOPIC_TYPES, VEHICLE_NAMESPACE, in_namespace, type_name
from auv_msgs_py.ros.wire import Transform, later_clock, odometry_transform
from auv_sim.graph.foxglove_parameter_updates import ParameterUpdates
from auv_sim.graph.foxglove_parameters import ParameterListener
from auv_sim.recording.bag import message_definition

DEFAULT_HOST, DEFAULT_PORT = "127.0.0.1", 8765
WILDCARD_LOOPBACKS = {"0.0.0.0": "127.0.0.1", "": "127.0.0.1", "::": "::1"}  # where a server on every address is
SUBSCRIPTION_CHECK_S = 0.2      # how often the bridge looks at which channels clients watch


@dataclass
class LiveServer:
    """A running Foxglove WebSocket server with one channel (ros2msg schema, CDR) per topic of the graph,
    and `transforms`, /tf's FrameTransforms channel, fed from the odometry.

    Its Parameters capability is answered by `parameters`, the graph's FoxgloveParameters once the
    graph is up (None before), and `updates` sends changes made elsewhere on to the clients that
    follow them; `stopped` once the server is.
    """

    host: str = DEFAULT_HOST
    port: int = DEFAULT_PORT

    def __post_init__(self):
        self.parameters = None          # the graph's FoxgloveParameters, once the graph is up
        self.updates = ParameterUpdates(self)
        self._context = foxglove.Context()
        self.channels = {}
        for topic, message_class in TOPIC_TYPES.items():
            name = type_name(message_class)
            schema = foxglove.Schema(name=name, encoding="ros2msg", data=message_definition(name).encode())
            self.channels[topic] = foxglove.Channel(topic, schema=schema, message_encoding="cdr",
                                                    context=self._context)
        self.transforms = FrameTransformsChannel(TF, context=self._context)
        try:
            self._server = foxglove.start_server(name="auv-sil", host=self.host, port=self.port,
                                                 context=self._context,
                                                 capabilities=[Capability.Time, Capability.Parameters],
                                                 server_listener=ParameterListener(self))
        except (RuntimeError, ValueError, OSError) as exc:
            raise ConfigError(f"--foxglove-host/--foxglove-port: cannot serve on {self.host}:{self.port} ({exc})") \
                from exc
        self.port = self._server.port          # the one bound, when asked for port 0
        self.stopped = False
        self.updates.start()

    @property
    def loopback_host(self):
        """The address a client in this process reaches the server on."""
        return WILDCARD_LOOPBACKS.get(self.host, self.host)

    @property
    def url(self):
        return f"ws://{'localhost' if self.host in ('127.0.0.1', '::1') else self.host}:{self.port}"

    def log(self, topic, data, log_time):
        """One message's CDR bytes on its topic's channel; a topic with none (one recorded beside the
        graph's own, such as /parameter_events) is not streamed."""
        channel = self.channels.get(topic)
        if channel is None:
            return
        channel.log(data, log_time=log_time)
        if topic == CLOCK:
            self._server.broadcast_time(log_time)
        elif topic == ODOM and self.transforms.has_sinks():
            self._log_transforms(data, log_time)

    def _log_transforms(self, odometry, log_time):
        """map -> odom and odom -> base_link of one serialized odometry on /tf; none for an odometry that
        places no base_link in map."""
        try:
            body = odometry_transform(odometry)
        except BadMessage:
            return
        tree = [Transform(body.stamp_ns, MAP_FRAME, ODOM_FRAME, *ODOM_IN_MAP), body]
        self.transforms.log(FrameTransforms(transforms=[frame_transform(t) for t in tree]), log_time=log_time)

    def stop(self):
        if not self.stopped:
            self.stopped = True
            self.updates.stop()
            self._server.stop()

    def status(self, message, level=StatusLevel.Error):
        """A status message to every client (the app shows it in its problems list)."""
        if not self.stopped:
            self._server.publish_status(message, level)


def frame_transform(transform):
    """A wire.Transform as a Foxglove FrameTransform."""
    sec, nanosec = stamp_parts(transform.stamp_ns)
    x, y, z = transform.translation
    qx, qy, qz, qw = transform.rotation
    return FrameTransform(timestamp=Timestamp(sec=sec, nsec=nanosec), parent_frame_id=transform.parent,
                          child_frame_id=transform.child, translation=Vector3(x=x, y=y, z=z),
                          rotation=Quaternion(x=qx, y=qy, z=qz, w=qw))


class FoxgloveBridge(Node):
    """Raw subscriptions to the graph's topics that a Foxglove client watches, forwarded at sim time.

    A topic is subscribed while some client subscribes to its channel (checked every
    SUBSCRIPTION_CHECK_S of wall time), so that an unwatched live view adds nothing to the
    lockstep loop's executor but /clock; a latched topic subscribed late still gets its last
    state (transient-local). A client watching /tf has the odometry subscribed, which the transforms are
    made of. The sim time is read from the raw /clock messages themselves (the
    newest seen), not from a use_sim_time clock, which would add a deserializing /clock
    subscription and a Time object per message for the same value.
    The vehicle is the one in `vehicle_namespace`; the live view shows its topics under their default-namespace
    names, those its layout draws.
    """

    def __init__(self, server: LiveServer, vehicle_namespace=VEHICLE_NAMESPACE, **kwargs):
        super().__init__("foxglove_bridge", **kwargs)
        self.server = server
        self._namespace = vehicle_namespace
        self._sim_time = 0
        self.forwarded = {}             # topic -> its subscription, while a client watches it
        self._subscribe(CLOCK)          # always: it gives the log times
        self._check_clients()
        self.create_timer(SUBSCRIPTION_CHECK_S, self._check_clients, clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.get_logger().info(f"live view: open {server.url} in the Foxglove app")

    def _subscribe(self, topic):
        self.forwarded[topic] = self.create_subscription(
            TOPIC_TYPES[topic], in_namespace(topic, self._namespace), lambda data, t=topic: self._forward(t, data),
            listener_qos(topic), raw=True)

    def _check_clients(self):
        watched = {topic for topic, channel in self.server.channels.items() if channel.has_sinks()}
        if self.server.transforms.has_sinks():
            watched.add(ODOM)
        for topic in self.server.channels:
            if topic in watched and topic not in self.forwarded:
                self._subscribe(topic)
            elif topic not in watched and topic in self.forwarded and topic != CLOCK:
                self.destroy_subscription(self.forwarded.pop(topic))

    def _forward(self, topic, data):
        if topic == CLOCK:          # logged at the time it carries, as the recorder logs it
            self._sim_time = later_clock(self._sim_time, data)
        self.server.log(topic, data, self._sim_time)
