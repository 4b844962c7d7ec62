"""QoS of the SIL graph's topics by role, and why each is what it is: one place for every node and tool.

Goals: a healthy run loses nothing, in-process or across processes, in the monitor and in the
recorder; and a ROS user's tools, which copy the durability and reliability their topic's
publishers offer (`ros2 topic echo`, `ros2 bag record`), get the present, not the run's past.

Streams (the state, the reference, the commands, what the plant applied, the sensors, the
estimates, /diagnostics: STREAM_QOS; the MPC's commands COMMAND_QOS) are
reliable and VOLATILE, with a deep KEEP_LAST history (STREAM_DEPTH samples, about 8 minutes of sim
time per topic at 10 Hz). RELIABLE alone does not make a slow reader lossless: a KEEP_LAST writer
overwrites a sample that a reader has not yet acknowledged, so a reader that falls behind by more
than `depth` samples loses the oldest (the monitor and the recorder, in the launcher's process,
share one Python thread with the whole graph's traffic and do fall behind under load: with depth 10
the recorder lost about 30 % of /auv/wrench_cmd across processes); KEEP_ALL's blocking publish
would tie the plant's pace to the slowest listener, and its resource limits differ between DDS
vendors. Volatile, so that a late `ros2 topic echo --once` prints the sample being published, and
a late recorder starts where it joined. A volatile writer sends a reader only what it writes after
it has matched that reader, and discovery across processes is asynchronous; so instead of a
replay, the loop does not start until every reader the launcher expects has matched
(auv_msgs_py.ros.node_support.ReaderGate, `sil.expected_readers`): the plant closes the loop, and
guidance and the MPC answer a sample, only once each of their stream writers has matched as many
readers as the launcher counts on its topic (the other nodes' and the launcher's monitor and
recorder), a respawned node likewise before its first answer (the lockstep plant waits for it,
re-sending the sample it holds); after that every reader has matched and nothing is lost.
The nodes' readers (INPUT_QOS) and the launcher's (RECORD_QOS) are as deep, and volatile.

The mission's progress (/auv/mission_status, PROGRESS_QOS) is state that a late joiner needs, published
only when it changes (the first sample, each waypoint reached): transient-local, so that a late
`ros2 topic echo` or `auv-sil echo` gets the progress so far (its few statuses, the newest last) rather
than waiting for the next waypoint; and as deep as the streams, because with depth 1 a listener that
lagged lost the status of t_0 and put every sample before the first waypoint on the wrong leg (under
load, in 4 runs of 4).
The MPC's writers (COMMAND_QOS) add a 1 s liveliness lease, so that the plant tells a dead MPC (a
fault: the zero-command fallback) from a slow one (waited for).

/clock (CLOCK_QOS) is offered as rclcpp's ClockQoS, which rosbag2's player and the simulators
publish it with and rclpy's own TimeSource reads it with (best effort, volatile, depth 1): every
use_sim_time node and tool matches it, and nothing waits on a clock reader's acknowledgements. The
recorder reads it best effort with a deep history (RECORD_CLOCK_QOS), so that what arrives while it
is behind is kept.

Latched state stays transient-local, so that a late joiner gets the last one: the mission's Path
and its markers, and the path flown (LATCHED_QOS, depth 1: a (re)started guidance gets the newest
mission, never replays older ones); the transform tree's writers offer what tf2_ros's broadcasters
offer, so that any tf2 listener matches them: /tf reliable, volatile, depth 100 (TF_QOS), /tf_static
reliable, transient-local, depth 1 (TF_STATIC_QOS: a late listener gets the tree's fixed part).
Guidance also reads /auv/waypoints at `ros2 topic pub`'s defaults (TOOL_DEFAULT_QOS): a volatile
writer matches no transient-local reader.

The navigation chain (lockstep with navigation.enabled) keeps a replay for one reader: its
navigation node reads the sensors' measurements and the plant's handovers transient-local
(CHAIN_INPUT_QOS), and there the plant offers them transient-local as deep (CHAIN_QOS,
CHAIN_WRITER_QOS), because a respawned navigation node rebuilds its filter from the plant's history
(from its checkpoint, or from the launch): measurements published once, long before the node that
fuses them started, which no gate can hold back for. Outside the chain the sensors are streams.
"""

from rclpy.duration import Duration
from rclpy.qos import DurabilityPolicy, HistoryPolicy, LivelinessPolicy, QoSProfile, ReliabilityPolicy

from auv_msgs_py.ros import topics

# Samples a writer or reader of the data flow keeps for a reader that falls behind.
STREAM_DEPTH = 5000
# The MPC's writer asserts liveliness this often at least (DDS does it for a live participant):
# a killed MPC process is known to be gone within this time, without waiting for discovery.
COMMAND_LIVELINESS_LEASE_S = 1.0

# Writers of the data flow and of /diagnostics: nothing dropped for a slow reader, nothing replayed to a late one.
STREAM_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=STREAM_DEPTH,
                        reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE)
# The nodes' readers of the data flow: reliable, deep, and no replay of the past for a (re)started node.
INPUT_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=STREAM_DEPTH,
                       reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE)
# The MPC's writer on /auv/wrench_cmd (and /auv/thrust_cmd, a thruster vehicle's command): as STREAM_QOS, with a
# finite liveliness lease, so that the plant can tell a dead MPC (a fault: the zero-command fallback) from a slow
# one (waited for).
# Readers keep INPUT_QOS: a reader that requested this lease would refuse every writer that
# offers none (any other tool's publisher), and DDS tracks each writer's offered lease anyway.
COMMAND_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=STREAM_DEPTH,
                         reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE,
                         liveliness=LivelinessPolicy.AUTOMATIC,
                         liveliness_lease_duration=Duration(seconds=COMMAND_LIVELINESS_LEASE_S))
# rclcpp's ClockQoS (rosbag2's player offers /clock with it; rclpy's TimeSource reads best effort, depth 1).
CLOCK_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                       reliability=ReliabilityPolicy.BEST_EFFORT, durability=DurabilityPolicy.VOLATILE)
# The graph's shared clock (several vehicles, sil.shared_clock) and each plant's reader of it: reliable, since a
# plant publishes its next sample only once /clock has reached it; what a best-effort TimeSource reads all the same.
SHARED_CLOCK_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                              reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE)
# The mission's progress: every status for a listener that lags, the progress so far for a late joiner.
PROGRESS_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=STREAM_DEPTH,
                          reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
# The mission Path, its markers, the path flown: a late joiner (a respawned guidance) gets the newest only.
LATCHED_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                         reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
# What `ros2 topic pub` and rclpy's create_publisher(..., 10) offer: reliable, volatile, depth 10. Guidance reads
# /auv/waypoints with it too, beside LATCHED_QOS: a volatile writer matches no transient-local reader.
TOOL_DEFAULT_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10,
                              reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE)
# A listener (monitor, recorder) must not lose samples while it catches up: as deep as the writers. Volatile as
# they are: the start of the run waits for its readers to match (ReaderGate), so there is nothing before to get.
RECORD_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=STREAM_DEPTH,
                        reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE)
# The same for a latched topic (the recorder, the live view): the writer's history gives a late joiner the
# last state; the deep reader history keeps two states published back to back (a bag played) both.
RECORD_LATCHED_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1000,
                                reliability=ReliabilityPolicy.RELIABLE,
                                durability=DurabilityPolicy.TRANSIENT_LOCAL)
# /clock for a listener that falls behind: best effort as the writer offers it, a deep history for what arrived.
RECORD_CLOCK_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=STREAM_DEPTH,
                              reliability=ReliabilityPolicy.BEST_EFFORT, durability=DurabilityPolicy.VOLATILE)
# The navigation chain's replay: the plant's measurements and handovers there, and the navigation node's readers.
CHAIN_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=STREAM_DEPTH,
                       reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
CHAIN_INPUT_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=STREAM_DEPTH,
                             reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)

# tf2_ros's DynamicBroadcasterQoS and StaticBroadcasterQoS (the plant's /tf and /tf_static writers).
TF_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=100,
                    reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE)
TF_STATIC_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                           reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)

# The profile each topic's writer offers: the nodes create their publishers with it, and the
# documentation's topic reference is generated from it.
WRITER_QOS = {
    topics.ODOM: STREAM_QOS, topics.GROUND_TRUTH: STREAM_QOS, topics.CLOCK: CLOCK_QOS,
    topics.WRENCH_APPLIED: STREAM_QOS, topics.DISTURBANCE: STREAM_QOS, topics.CURRENT: STREAM_QOS,
    topics.PATH_FLOWN: LATCHED_QOS, topics.REFERENCE: STREAM_QOS, topics.MISSION_STATUS: PROGRESS_QOS,
    topics.WAYPOINTS: LATCHED_QOS, topics.MARKERS: LATCHED_QOS, topics.WRENCH_CMD: COMMAND_QOS,
    topics.DISTURBANCE_ESTIMATE: STREAM_QOS, topics.DIAGNOSTICS: STREAM_QOS,
    # The navigation sensors' measurements are a stream like the state (in the navigation chain: CHAIN_WRITER_QOS).
    topics.IMU: STREAM_QOS, topics.DVL: STREAM_QOS, topics.PRESSURE: STREAM_QOS, topics.POSITION_FIX: STREAM_QOS,
    # The navigation node's estimate, the chain's epoch and the state planned from: streams like the state (their
    # readers in the chain are volatile: a re-sent sample is answered again); the handover exists only in the chain.
    topics.NAVIGATION_ODOM: STREAM_QOS, topics.SENSOR_HANDOVER: CHAIN_QOS, topics.NAVIGATION_EPOCH: STREAM_QOS,
    topics.CONTROL_ODOM: STREAM_QOS,
    # A thruster vehicle's command is the MPC's command like the wrench; what its thrusters delivered a stream.
    topics.THRUST_CMD: COMMAND_QOS, topics.THRUST_APPLIED: STREAM_QOS,
    # A plant's announcement of its sample to the shared clock: none may be lost, or the graph's time stops.
    topics.VEHICLE_CLOCK: STREAM_QOS,
}
# In the navigation chain the plant's measurements are the navigation node's replay (module docstring).
CHAIN_WRITER_QOS = {**WRITER_QOS, topics.IMU: CHAIN_QOS, topics.DVL: CHAIN_QOS, topics.PRESSURE: CHAIN_QOS,
                    topics.POSITION_FIX: CHAIN_QOS}
# The transform tree's writers (topics.TRANSFORM_TOPICS).
TRANSFORM_WRITER_QOS = {topics.TF: TF_QOS, topics.TF_STATIC: TF_STATIC_QOS}


def listener_qos(topic):
    """The profile a listener of the whole graph (the monitor, the recorder, the live view) reads one of the
    graph's topics with: latched state transient-local, /clock best effort, any other stream RECORD_QOS."""
    if topic in topics.LATCHED_TOPICS:
        return RECORD_LATCHED_QOS
    if topic == topics.CLOCK:
        return RECORD_CLOCK_QOS
    return RECORD_QOS


def requested_for(offered):
    """What a listener requests of a topic with these offered profiles, as `ros2 topic echo` and `ros2 bag
    record` choose it: reliable if every publisher is, transient-local if every one is (else best effort,
    volatile, which match them all); RECORD_QOS's depth (RECORD_LATCHED_QOS's for transient-local)."""
    offered = list(offered)
    transient = bool(offered) and all(p.durability == DurabilityPolicy.TRANSIENT_LOCAL for p in offered)
    reliable = all(p.reliability == ReliabilityPolicy.RELIABLE for p in offered)
    base = RECORD_LATCHED_QOS if transient else RECORD_QOS
    return QoSProfile(history=base.history, depth=base.depth, durability=base.durability,
                      reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT)
