"""QoS of the SIL graph's topics, and why each is what it is: one place for every node and tool.

Goal: a healthy run loses nothing, in-process or across processes, in the monitor and in the
recorder. RELIABLE alone does not give that: a KEEP_LAST writer overwrites a sample that a
slow reader has not yet acknowledged, so a reader that falls behind by more than `depth`
samples loses the oldest (the monitor and the recorder, in the launcher's process, share one
Python thread with the whole graph's traffic and do fall behind under load: with depth 10
the recorder lost about 30 % of /auv/wrench_cmd across processes). So every writer and
reader of the data flow keeps a history deep enough to ride out any realistic stall
(STREAM_DEPTH samples, about 8 minutes of sim time per topic at 10 Hz) rather than
KEEP_ALL, whose blocking publish would tie the plant's pace to the slowest listener and
whose resource limits differ between DDS vendors. Writers are TRANSIENT_LOCAL: discovery
across processes is asynchronous, and a listener whose reader matched a writer a moment
after the writer's first samples (the MPC's first solver records, under load hundreds of
samples) would otherwise never get them; the monitor and the recorder read TRANSIENT_LOCAL
and so receive those from the writer's history. The nodes' own inputs read VOLATILE: a
respawned MPC must start from the plant's current state, not replay the past. The mission's
progress (/auv/mission_status) is a stream like the others: with depth 1 a listener that lagged
lost the status of t_0 and put every sample before the first waypoint on the wrong leg (under
load, in 4 runs of 4). Only the mission Path itself is TRANSIENT_LOCAL with depth 1 (LATCHED_QOS):
a (re)started guidance must get the newest mission, never replay older ones.
The transform tree's writers offer what tf2_ros's broadcasters offer, so that any tf2 listener matches
them: /tf reliable, volatile, depth 100 (TF_QOS), /tf_static reliable, transient-local, depth 1
(TF_STATIC_QOS: a late listener gets the tree's fixed part); a bag records /tf_static transient-local.
"""

from rclpy.duration import Duration
from rclpy.qos import DurabilityPolicy, HistoryPolicy, LivelinessPolicy, QoSProfile, ReliabilityPolicy

from auv_msgs_py.ros import topics

# Samples a writer or reader of the data flow keeps for a reader that falls behind.
STREAM_DEPTH = 5000
# The MPC's writer asserts liveliness this often at least (DDS does it for a live participant):
# a killed MPC process is known to be gone within this time, without waiting for discovery.
COMMAND_LIVELINESS_LEASE_S = 1.0

# Writers of the data flow and of /diagnostics: nothing may be dropped, a late listener gets the history.
STREAM_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=STREAM_DEPTH,
                        reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
# The nodes' readers of the data flow: reliable, deep, and no replay of the past for a (re)started node.
INPUT_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=STREAM_DEPTH,
                       reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE)
# The MPC's writer on /auv/wrench_cmd (and /auv/thrust_cmd, a thruster vehicle's command): as STREAM_QOS, with a
# finite liveliness lease, so that the plant can tell a dead MPC (a fault: the zero-command fallback) from a slow
# one (waited for).
# Readers keep INPUT_QOS: a reader that requested this lease would refuse every writer that
# offers none (any other tool's publisher), and DDS tracks each writer's offered lease anyway.
COMMAND_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=STREAM_DEPTH,
                         reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL,
                         liveliness=LivelinessPolicy.AUTOMATIC,
                         liveliness_lease_duration=Duration(seconds=COMMAND_LIVELINESS_LEASE_S))
# The mission Path: a late joiner (a respawned guidance) gets the newest only.
LATCHED_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                         reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
# What `ros2 topic pub` and rclpy's create_publisher(..., 10) offer: reliable, volatile, depth 10. Guidance reads
# /auv/waypoints with it too, beside LATCHED_QOS: a volatile writer matches no transient-local reader.
TOOL_DEFAULT_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10,
                              reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE)
# A listener (monitor, recorder) must not lose samples while it catches up: as deep as the writers,
# and TRANSIENT_LOCAL to get what was written before its reader matched.
RECORD_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=STREAM_DEPTH,
                        reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
# The same for a latched topic (the recorder, the live view): the writer's history gives a late joiner the
# last state; the deep reader history keeps two states published back to back (a bag played) both.
RECORD_LATCHED_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1000,
                                reliability=ReliabilityPolicy.RELIABLE,
                                durability=DurabilityPolicy.TRANSIENT_LOCAL)

# tf2_ros's DynamicBroadcasterQoS and StaticBroadcasterQoS (the plant's /tf and /tf_static writers).
TF_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=100,
                    reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE)
TF_STATIC_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                           reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)

# The profile each topic's one writer offers: the nodes create their publishers with it, and the
# documentation's topic reference is generated from it.
WRITER_QOS = {
    topics.ODOM: STREAM_QOS, topics.GROUND_TRUTH: STREAM_QOS, topics.CLOCK: STREAM_QOS,
    topics.WRENCH_APPLIED: STREAM_QOS, topics.DISTURBANCE: STREAM_QOS, topics.CURRENT: STREAM_QOS,
    topics.PATH_FLOWN: LATCHED_QOS, topics.REFERENCE: STREAM_QOS, topics.MISSION_STATUS: STREAM_QOS,
    topics.WAYPOINTS: LATCHED_QOS, topics.MARKERS: LATCHED_QOS, topics.WRENCH_CMD: COMMAND_QOS,
    topics.DISTURBANCE_ESTIMATE: STREAM_QOS, topics.DIAGNOSTICS: STREAM_QOS,
    # The navigation sensors' measurements are a stream like the state: none lost, a late listener gets them.
    topics.IMU: STREAM_QOS, topics.DVL: STREAM_QOS, topics.PRESSURE: STREAM_QOS, topics.POSITION_FIX: STREAM_QOS,
    # The navigation node's estimate, and with navigation the lockstep chain's own three: streams like the state.
    topics.NAVIGATION_ODOM: STREAM_QOS, topics.SENSOR_HANDOVER: STREAM_QOS, topics.NAVIGATION_EPOCH: STREAM_QOS,
    topics.CONTROL_ODOM: STREAM_QOS,
    # A thruster vehicle's command is the MPC's command like the wrench; what its thrusters delivered a stream.
    topics.THRUST_CMD: COMMAND_QOS, topics.THRUST_APPLIED: STREAM_QOS,
}
# The transform tree's writers (topics.TRANSFORM_TOPICS), and the durability a bag records each with
# (rosbag2 writes the publisher's offered profile: /tf_static transient-local).
TRANSFORM_WRITER_QOS = {topics.TF: TF_QOS, topics.TF_STATIC: TF_STATIC_QOS}
TRANSFORM_DURABILITY = {topics.TF: "volatile", topics.TF_STATIC: "transient_local"}
