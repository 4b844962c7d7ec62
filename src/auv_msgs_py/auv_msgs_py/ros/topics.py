"""Topic names and message types of the SIL graph: one place for every node and tool.

Plain names and message classes only (the interface packages, no rclpy), so that the run
log, which reads these topics from a live graph or from a bag, stays free of rclpy. Their
QoS is in `auv_msgs_py.ros.qos`; the frames they are expressed in in `auv_msgs_py.core.frames`.

The transform tree (/tf, /tf_static: tf2_msgs/msg/TFMessage) is listed apart from the graph's own topics:
tf2_msgs is not on PyPI, so where it is not importable (TFMessage is None) no node can publish it over
DDS. The run's bag and the live view carry it all the same, made from /auv/odom (auv_sim.recording.
recorder, auv_sim.graph.foxglove_bridge); where tf2_msgs is importable the plant also publishes it.
"""

import importlib
import re

from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import (
    PoseStamped,
    PoseWithCovarianceStamped,
    TwistStamped,
    TwistWithCovarianceStamped,
    WrenchStamped,
)
from nav_msgs.msg import Odometry, Path
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import FluidPressure, Imu, JointState, TimeReference
from visualization_msgs.msg import MarkerArray

# A ROS install's (ros-jazzy-tf2-msgs); PyPI has no tf2_msgs.
try:
    from tf2_msgs.msg import TFMessage
except ModuleNotFoundError:
    TFMessage = None

# The vehicle's topics live in its namespace, the graph's global ones (/clock, /diagnostics, /tf, /tf_static,
# /parameter_events) outside it. The names below are those of a vehicle in the default namespace, as a run records
# them; a node creates its entities by their names relative to its namespace (`relative`), so that a node pushed
# into another (`--ros-args -r __ns:=/auv2`, a launch file's namespace) reads and writes that namespace's topics,
# by ROS 2's name resolution (design.ros2.org "Topic and Service name mapping to DDS": a relative name is
# expanded with the node's namespace).
VEHICLE_NAMESPACE = "/auv"
NAMESPACE_PATTERN = re.compile(r"/|(/[A-Za-z_][A-Za-z0-9_]*)+")   # rcl's rule for a node's namespace
ODOM = "/auv/odom"
REFERENCE = "/auv/reference"
WRENCH_CMD = "/auv/wrench_cmd"
WRENCH_APPLIED = "/auv/wrench_applied"     # the command after saturation or fallback
# A vehicle with thrusters (vehicle.actuators.kind: thrusters): each thruster's setpoint, and what it delivered.
THRUST_CMD = "/auv/thrust_cmd"
THRUST_APPLIED = "/auv/thrust_applied"
DISTURBANCE = "/auv/disturbance"
WAYPOINTS = "/auv/waypoints"
MISSION_STATUS = "/auv/mission_status"
DIAGNOSTICS = "/diagnostics"
CLOCK = "/clock"
# The vehicle's own sample time, in place of /clock where several vehicles share the graph's clock (sil.shared_clock).
VEHICLE_CLOCK = "/auv/clock"
MARKERS = "/auv/markers"                   # the mission drawn for a 3-D panel (auv_msgs_py.ros.markers)
PATH_FLOWN = "/auv/path"                   # the path flown so far, decimated
CURRENT = "/auv/current"                   # the ocean current the plant applies (when there is one)
GROUND_TRUTH = "/auv/ground_truth"         # the true state, when /auv/odom carries navigation errors
DISTURBANCE_ESTIMATE = "/auv/disturbance_estimate"  # the MPC's observer's d_hat, when it has one
# The navigation sensors at their own rates (auv_sim.simulator.navigation_sensors), when they are on.
IMU = "/auv/imu"
DVL = "/auv/dvl"
PRESSURE = "/auv/pressure"
POSITION_FIX = "/auv/position_fix"
NAVIGATION_ODOM = "/auv/navigation/odom"   # the navigation filter's estimate (auv_guidance navigation_node)
# The lockstep chain with navigation (navigation.enabled under `auv-sil run`): the plant's list of the
# measurements it handed over at each sample, the navigation node's answer to it (which estimate serves
# that sample), and the state guidance and the controller plan from at the sample (the MPC node's).
SENSOR_HANDOVER = "/auv/sensors/handover"
NAVIGATION_EPOCH = "/auv/navigation/epoch"
CONTROL_ODOM = "/auv/control/odom"
# rclpy's own (rcl_interfaces/msg/ParameterEvent, volatile): every node says there what was set on it.
# Not one of the graph's data topics: a run's bag records it beside them (its writers are not ours).
PARAMETER_EVENTS, PARAMETER_EVENTS_TYPE = "/parameter_events", "rcl_interfaces/msg/ParameterEvent"

# REP 105's transform tree (auv_msgs_py.core.frames): odom -> base_link at every odometry sample on /tf,
# map -> odom once on /tf_static; their type by name, since its class may not be importable.
TF, TF_STATIC = "/tf", "/tf_static"
TF_MESSAGE_TYPE = "tf2_msgs/msg/TFMessage"
TRANSFORM_TOPICS = (TF_STATIC, TF)
TRANSFORM_DESCRIPTIONS = {
    TF: "plant (where tf2_msgs is importable), and the run's bag and live view on any machine: odom -> base_link, "
        "the pose /auv/odom carries, with its stamp, at every odometry message",
    TF_STATIC: "plant (where tf2_msgs is importable), and the run's bag: map -> odom, the identity (odom is fixed "
               "to map at the start), once",
}

# Every topic of the graph and its message class: what a run records by default.
TOPIC_TYPES = {ODOM: Odometry, REFERENCE: PoseStamped, WRENCH_CMD: WrenchStamped, WRENCH_APPLIED: WrenchStamped,
               DISTURBANCE: WrenchStamped, WAYPOINTS: Path, MISSION_STATUS: DiagnosticArray,
               DIAGNOSTICS: DiagnosticArray, CLOCK: Clock, MARKERS: MarkerArray, PATH_FLOWN: Path,
               CURRENT: TwistStamped, GROUND_TRUTH: Odometry, DISTURBANCE_ESTIMATE: WrenchStamped,
               IMU: Imu, DVL: TwistWithCovarianceStamped, PRESSURE: FluidPressure,
               POSITION_FIX: PoseWithCovarianceStamped, NAVIGATION_ODOM: Odometry, SENSOR_HANDOVER: DiagnosticArray,
               NAVIGATION_EPOCH: TimeReference, CONTROL_ODOM: Odometry, THRUST_CMD: JointState,
               THRUST_APPLIED: JointState, VEHICLE_CLOCK: Clock}
# What each topic carries, who publishes it and in which frame (auv_msgs_py.core.frames): the
# documentation's topic reference is generated from this table and the two above.
TOPIC_DESCRIPTIONS = {
    ODOM: "plant: the state the controllers get (map ENU pose, base_link FLU twist), with the navigation "
          "errors of sensors.odometry.* and a covariance that matches them",
    REFERENCE: "guidance: the 6-D LOS reference pose in map (position and roll, pitch, yaw references)",
    WRENCH_CMD: "MPC (or PID): the generalised force tau it computed, base_link FLU (with thrusters, B u of its thrust "
                "setpoints u, for the record: the plant applies /auv/thrust_cmd)",
    WRENCH_APPLIED: "plant: the wrench it applied, after the actuator bound, lag or failure and the zero-wrench "
                    "fallback, base_link FLU",
    THRUST_CMD: "MPC (or PID), a vehicle with thrusters (vehicle.actuators.kind: thrusters): each thruster's thrust "
                "setpoint [N] along its own direction, the effort of its name (thruster_1, ... in the vehicle file's "
                "order), position and velocity empty; what the plant of such a vehicle applies (the PID's tau "
                "allocated as B^+ tau, clipped to each thruster's limits), in place of /auv/wrench_cmd",
    THRUST_APPLIED: "plant, a vehicle with thrusters: the thrusts its thrusters delivered over the sample (each "
                    "setpoint clipped to its limits and lagged by its time constant) [N], as /auv/thrust_cmd names "
                    "them",
    DISTURBANCE: "plant: the wave force it applied, base_link FLU",
    WAYPOINTS: "guidance: the mission, waypoints in map; a Path published to it replaces the mission",
    MISSION_STATUS: "guidance: the mission's progress at the sample of header.stamp, one status of key/value pairs: "
                    "the active waypoint, waypoints reached with their stamps, the active leg, complete or not",
    DIAGNOSTICS: "every node: its health, and one ERROR status per fault event",
    CLOCK: "plant: the sim time every node runs on (use_sim_time); with several vehicles (sil.shared_clock) the "
           "launcher's shared clock: the earliest sample a vehicle still running holds",
    VEHICLE_CLOCK: "plant (sil.shared_clock): the sample it holds, announced for the graph's shared clock, which it "
                   "waits to reach it before it publishes the sample; at its run's end the last time a Clock holds "
                   "(it holds the shared clock back no more)",
    MARKERS: "guidance: the mission drawn for a 3-D panel (waypoints, spheres of acceptance, legs)",
    PATH_FLOWN: "plant: the path flown so far, one pose per second of sim time",
    CURRENT: "plant: the ocean current it applies, map ENU (published only when there is one)",
    GROUND_TRUTH: "plant: the true state, when /auv/odom carries navigation errors (for the run's log)",
    DISTURBANCE_ESTIMATE: "MPC (or PID): the disturbance observer's estimate d_hat, base_link FLU (only with "
                          "controller.observer.enabled)",
    IMU: "plant (sensors.imu.enabled): the IMU at the body origin, stamped when taken: the AHRS attitude of "
         "base_link in map, the angular rate and the specific force f = a - g (+g up at rest) in base_link FLU, "
         "with the variances of their errors",
    DVL: "plant (sensors.dvl.enabled): the DVL's bottom-track velocity in dvl_link (sensors.dvl.mounting_*), "
         "stamped when pinged, with its variance; the angular part is not measured (zero, variance 1e6)",
    PRESSURE: "plant (sensors.depth.enabled): the absolute pressure at the body origin, p_atm + rho g depth [Pa], "
              "stamped when read, with its variance",
    POSITION_FIX: "plant (sensors.usbl.enabled): a USBL fix of base_link's position in map, stamped when the "
                  "vehicle replied and published once it has arrived (slant range / c + sensors.usbl.delay_s later), "
                  "with its variance; the orientation is not measured (identity, variance 1e6)",
    NAVIGATION_ODOM: "navigation_node (auv_guidance): the navigation filter's estimate of the sensors above, at each "
                     "sample boundary its IMU reaches, stamped with that time (map ENU pose, base_link FLU twist), "
                     "with the filter's covariances; from its first position fix on (at the launch, in lockstep)",
    SENSOR_HANDOVER: "plant (lockstep, with the navigation sensors on): at each sample, header.stamp its time, the "
                     "measurements it handed over since the sample before, in their order (key: their index, value: "
                     "topic and stamp [ns]); what the navigation node fuses before it answers the sample",
    NAVIGATION_EPOCH: "navigation_node (lockstep): which estimate serves the sample of header.stamp (time_ref: the "
                      "stamp of its /auv/navigation/odom), once the sample's measurements are fused",
    CONTROL_ODOM: "MPC (lockstep, with navigation): the state guidance and the controller plan from at the sample of "
                  "header.stamp: the navigation estimate, predicted to the sample by latency-aware control when it is "
                  "on (map ENU pose, base_link FLU twist)",
}
# State that a late joiner must still get (transient-local): the mission, its progress, its picture, the path flown.
LATCHED_TOPICS = frozenset({WAYPOINTS, MISSION_STATUS, MARKERS, PATH_FLOWN})


def relative(topic):
    """The name a vehicle's node creates `topic` by: relative to its namespace ('/auv/odom' -> 'odom',
    '/auv/navigation/odom' -> 'navigation/odom'); a global topic ('/clock', '/diagnostics') as it is.

    >>> relative(ODOM), relative(NAVIGATION_ODOM), relative(CLOCK)
    ('odom', 'navigation/odom', '/clock')
    """
    prefix = VEHICLE_NAMESPACE + "/"
    return topic[len(prefix):] if topic.startswith(prefix) else topic


def in_namespace(topic, namespace):
    """`topic` (a name of the default namespace's, as above) as the vehicle in `namespace` has it; a global topic
    as it is. ValueError for a namespace ROS 2 would refuse: not absolute, or a token not of letters, digits and
    underscores (not starting with a digit).

    >>> in_namespace(ODOM, "/auv2"), in_namespace(ODOM, "/fleet/auv1"), in_namespace(CLOCK, "/auv2")
    ('/auv2/odom', '/fleet/auv1/odom', '/clock')
    """
    check_namespace(namespace)
    name = relative(topic)
    return name if name.startswith("/") else f"{namespace.rstrip('/')}/{name}"


def check_namespace(namespace):
    """`namespace` if ROS 2 accepts it as a node's namespace (absolute; tokens of [A-Za-z0-9_], none starting with
    a digit, no empty token), else ValueError naming it."""
    if not NAMESPACE_PATTERN.fullmatch(namespace):
        raise ValueError(f"namespace {namespace!r}: expected an absolute ROS 2 namespace such as /auv2 (tokens of "
                         "letters, digits and underscores, none starting with a digit)")
    return namespace


def type_name(message_class):
    """'nav_msgs/msg/Odometry' for nav_msgs.msg.Odometry."""
    return f"{message_class.__module__.split('.')[0]}/msg/{message_class.__name__}"


def message_class(name):
    """The message class of a type name such as 'nav_msgs/msg/Odometry'."""
    package, _, cls = name.split("/")
    return getattr(importlib.import_module(f"{package}.msg"), cls)
