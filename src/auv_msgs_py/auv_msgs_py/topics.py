"""Topic names, frames and QoS of the SIL graph: one place for every node and tool."""

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

ODOM = "/auv/odom"
REFERENCE = "/auv/reference"
WRENCH_CMD = "/auv/wrench_cmd"
WRENCH_APPLIED = "/auv/wrench_applied"     # the command after saturation or fallback
DISTURBANCE = "/auv/disturbance"
WAYPOINTS = "/auv/waypoints"
MISSION_STATUS = "/auv/mission_status"
DIAGNOSTICS = "/diagnostics"
CLOCK = "/clock"

MAP_FRAME = "map"             # REP 105 world frame, ENU
BODY_FRAME = "base_link"      # REP 103 body frame, FLU

# The lockstep data flow: nothing may be dropped, late joiners need no history.
STREAM_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10,
                        reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE)
# State that a late joiner must still get: the mission and its progress.
LATCHED_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                         reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)


def _types():
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
    from geometry_msgs.msg import PoseStamped, WrenchStamped
    from nav_msgs.msg import Odometry, Path
    from rosgraph_msgs.msg import Clock
    return {ODOM: Odometry, REFERENCE: PoseStamped, WRENCH_CMD: WrenchStamped, WRENCH_APPLIED: WrenchStamped,
            DISTURBANCE: WrenchStamped, WAYPOINTS: Path, MISSION_STATUS: DiagnosticStatus,
            DIAGNOSTICS: DiagnosticArray, CLOCK: Clock}


# Every topic of the graph and its message class: what a run records by default.
TOPIC_TYPES = _types()
LATCHED_TOPICS = frozenset({WAYPOINTS, MISSION_STATUS})


def type_name(message_class):
    """'nav_msgs/msg/Odometry' for nav_msgs.msg.Odometry."""
    return f"{message_class.__module__.split('.')[0]}/msg/{message_class.__name__}"


def message_class(name):
    """The message class of a type name such as 'nav_msgs/msg/Odometry'."""
    import importlib
    package, _, cls = name.split("/")
    return getattr(importlib.import_module(f"{package}.msg"), cls)
