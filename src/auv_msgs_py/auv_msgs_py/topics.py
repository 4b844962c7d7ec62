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
