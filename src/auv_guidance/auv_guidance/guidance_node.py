"""guidance_node: LOS guidance; turns each odometry into the 6-D reference of the same stamp.

Publishes /auv/reference (PoseStamped in map), the active mission on /auv/waypoints
(Path, transient-local) and its progress on /auv/mission_status (DiagnosticArray: header.stamp the
sample's, one status; transient-local, so a late joiner or the bringup can wait for it) and /diagnostics, and the
mission drawn for a 3-D panel on /auv/markers (MarkerArray, transient-local; when the mission
changes and once a second of sim time, with the LOS point).
A Path that anyone else publishes on /auv/waypoints replaces the mission; the next
odometry becomes the start of its first leg. Two readers take it: a transient-local one, which gets a
latched Path published before it matched (an operator's tool that published and went, a respawned
guidance's late join), and a volatile one at ros2 topic pub's default QoS, whose volatile writer no
transient-local reader matches. A transient-local writer reaches both, so each Path is handled once:
a copy whose bytes the other reader has just handled (within PAIRING_WINDOW_S) is its twin, skipped.
With `guidance.progress_file` the node keeps its
mission's progress in that file, and a node started with the file present (a respawned one:
`auv-sil run --processes` names one in its working directory) carries on the mission where the
one before it was (auv_guidance.core.progress), with the integral or adaptive states of the
current-aware laws (`guidance.law: ilos | alos`), so that it sends the references the one before
it would have sent.
Its dynamic parameters (the LOS radii, lookaheads and the current-aware laws' gains:
auv_msgs_py.core.schema.DYNAMIC) can be set while it runs, and `simulation.parameter_schedule`
sets them at given sim times: each change is checked by LosParameters' reader, taken at the next
odometry before the reference is computed, and reported on /diagnostics at that stamp. With
`sil.tuning_file` (a respawned node's: auv-sil run --processes names one) the node flies on with
the values the one before it was tuned to (auv_msgs_py.ros.node_support.LiveTuning).
"""

import collections
import contextlib
import hashlib
import os
import time

from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Odometry, Path
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.serialization import deserialize_message
from visualization_msgs.msg import MarkerArray

from auv_guidance.core.assembly import build_guidance, read_guidance
from auv_guidance.core.los import NO_STATE
from auv_guidance.core.mission import MissionError, mission_from_points
from auv_guidance.core.progress import (
    COMPACT_EVERY,
    LawState,
    MissionProgressFile,
    append_law_state,
    read_progress,
    write_progress,
)
from auv_msgs_py.core.frames import ned_to_enu
from auv_msgs_py.core.params import ConfigError, Section, flatten, read_expected_readers
from auv_msgs_py.core.tuning import SCHEDULE, read_schedule
from auv_msgs_py.ros.conversions import (
    BadMessage,
    MissionProgress,
    mission_status_values,
    path_msg,
    points_from_path,
    stamp_ns,
)
from auv_msgs_py.ros.lifecycle import ManagedNode
from auv_msgs_py.ros.markers import mission_markers
from auv_msgs_py.ros.node_support import OK, Diagnostics, LiveTuning, ReaderGate, StampGate, run_node
from auv_msgs_py.ros.parameters import declare_sections
from auv_msgs_py.ros.qos import INPUT_QOS, LATCHED_QOS, TOOL_DEFAULT_QOS, WRITER_QOS
from auv_msgs_py.ros.topics import MARKERS, MISSION_STATUS, ODOM, REFERENCE, WAYPOINTS, relative
from auv_msgs_py.ros.wire import mission_status_data, read_odometry, reference_data

SECTIONS = ("guidance",)
START_PARAMETER = "plant.initial_position_m"
SAMPLE_TIME_PARAMETER = "sample_time_s"         # the current-aware laws advance once per sample
TUNING_FILE_PARAMETER = "sil.tuning_file"       # where a respawned node finds the values it was tuned to
READERS_PARAMETER = "sil.expected_readers"      # the readers its streams wait for before its first answer
# Mission replacements are rate-limited: each one resets the guidance, so a flood of them would
# keep the vehicle turning on the spot.
MIN_REPLACEMENT_INTERVAL_NS = 1_000_000_000
# A Path's copy on the other /auv/waypoints reader comes within this wall time [s] of the first (the same
# DDS sample, delivered to both); later, the same bytes are a new Path (sent again).
PAIRING_WINDOW_S = 10.0
PAIRING_MEMORY = 16             # Paths held for their twin at most (a flood pairs the newest)


class GuidanceNode(ManagedNode):
    """LOS guidance as a managed node (auv_msgs_py.ros.lifecycle): configure reads its parameters, its
    mission and a progress file it carries on from; activate announces the mission; inactive, it answers
    no odometry and takes no replacement mission."""

    def __init__(self, **kwargs):
        super().__init__("guidance", **kwargs)

    def configure(self):
        declared = declare_sections(self, SECTIONS, extra=(START_PARAMETER, SAMPLE_TIME_PARAMETER, SCHEDULE,
                                                           TUNING_FILE_PARAMETER, READERS_PARAMETER))
        root = Section(declared)
        setup = read_guidance(root)
        self._progress_file = setup.progress_file or None
        self._mission, path = setup.mission, setup.mission_file
        schedule = read_schedule(root.section("simulation").schedule("parameter_schedule"), SCHEDULE)
        tuning_file = root.section("sil").text("tuning_file")
        expected_readers = read_expected_readers(root.section("sil").text("expected_readers"))
        root.finish()
        tuning = setup.tuning(flatten(declared), schedule)
        if self._progress_file and not os.path.isdir(os.path.dirname(os.path.abspath(self._progress_file))):
            raise ConfigError(f"guidance.progress_file: {self._progress_file!r}: its directory does not exist")
        # A restart (the file is there): carry on the mission the node before this one was flying.
        progress = read_progress(self._progress_file) if self._progress_file and os.path.exists(
            self._progress_file) else None
        if progress is not None:
            if progress.law != setup.params.law:
                raise ConfigError(f"{self._progress_file}: law: {progress.law}, but guidance.law is "
                                  f"{setup.params.law}")
            self._mission = progress.mission        # the configured one, or the replacement being flown
        self._guidance = build_guidance(setup, self._mission)

        self._reference = self.create_lifecycle_publisher(PoseStamped, relative(REFERENCE), WRITER_QOS[REFERENCE])
        self._waypoints = self.create_lifecycle_publisher(Path, relative(WAYPOINTS), WRITER_QOS[WAYPOINTS])
        self._status = self.create_lifecycle_publisher(DiagnosticArray, relative(MISSION_STATUS),
                                                       WRITER_QOS[MISSION_STATUS])
        self._markers = self.create_lifecycle_publisher(MarkerArray, relative(MARKERS), WRITER_QOS[MARKERS])
        self._first_pose = None         # the mission's first odometry (NED), where its first leg starts
        self._reached_at = []           # stamp at which each reached waypoint was reached
        self._law_state = None          # the newest sample's LawState (ilos, alos)
        self._appended = 0              # rows appended to the progress file since it was written whole
        if progress is not None and progress.first_pose_ned is not None:
            self._law_state = progress.law_state
            self._guidance.resume(progress.first_pose_ned, len(progress.reached_at_ns),
                                  NO_STATE if self._law_state is None else self._law_state.next)
            self._first_pose = progress.first_pose_ned
            self._reached_at = list(progress.reached_at_ns)
        self._diagnostics = Diagnostics(self)
        # No sample is answered before every reader the launcher expects listens (auv_msgs_py.ros.qos).
        self._readers = ReaderGate(self, expected_readers)
        self._tuning = LiveTuning(self, tuning, self._diagnostics, tuning_file)
        # Raw: odometry comes as its CDR bytes and the reference goes as bytes (auv_msgs_py.ros.wire).
        self.create_subscription(Odometry, relative(ODOM), self.when_active(self._on_odometry), INPUT_QOS, raw=True)
        self._unpaired = collections.deque(maxlen=PAIRING_MEMORY)   # (reader, digest, wall time [s]) handled
        # A volatile writer (`ros2 topic pub`) matches only the second reader: the first says nothing of it, where
        # rclpy would warn that its messages are never received (the second one takes them).
        self.create_subscription(Path, relative(WAYPOINTS),
                                 self.when_active(lambda data: self._on_path_copy("latched", data)),
                                 LATCHED_QOS, raw=True,
                                 event_callbacks=SubscriptionEventCallbacks(incompatible_qos=lambda event: None))
        self.create_subscription(Path, relative(WAYPOINTS),
                                 self.when_active(lambda data: self._on_path_copy("volatile", data)),
                                 TOOL_DEFAULT_QOS, raw=True)
        self._last = None               # (stamp, serialized reference) of the newest odometry
        self._second = None
        self._stamps = StampGate(self, self._diagnostics, self.topic_name(ODOM))
        if self._law_state is not None:
            self._stamps.latest = self._law_state.stamp_ns      # the sample the node before this one acted on
        # Sim time (ns) of the last mission replacement: a restarted node keeps the rate limit.
        self._replaced_at = None if progress is None else progress.replaced_at_ns
        count = len(self._mission.waypoints)
        if progress is None:
            self.get_logger().info(f"mission {path.name if path else 'random'}: {count} waypoints")
        else:
            at = "complete" if self._guidance.complete else f"at waypoint {self._guidance.active + 1}"
            self.get_logger().info(f"mission of {self._progress_file}: {count} waypoints, resumed {at}")

    def activate(self):
        """The active mission on /auv/waypoints and /auv/markers, stamped with the newest sample answered (0
        before the first)."""
        stamp = 0 if self._last is None else self._last[0]
        self._waypoints.publish(path_msg(self._mission.positions_enu(), stamp))
        self._publish_markers(stamp)

    def release(self):
        self._tuning.release()
        self._guidance = self._mission = None

    def _on_odometry(self, data):
        if not self._readers.open:      # as if it had not come: the plant re-sends it
            self.get_logger().info(f"waiting for readers of {self._readers.waiting_for()}", throttle_duration_sec=5.0)
            return
        try:
            stamp, eta, _ = read_odometry(data)
        except BadMessage as error:
            self._diagnostics.drop(self.topic_name(ODOM), error, self.get_clock().now().nanoseconds)
            return
        if not self._stamps.admit(stamp):
            return
        if self._last and self._last[0] == stamp:        # the plant re-sent this sample
            self._reference.publish(self._last[1])
            return
        params, _ = self._tuning.take(stamp)             # what was set since the last sample, or is scheduled now
        if params is not None:
            self._guidance.retune(params)
        reached_before, first = len(self._guidance.reached), self._last is None
        if first and self._law_state is not None and self._law_state.stamp_ns == stamp:
            self._guidance.state = self._law_state.used     # a restart, given the sample the dead node answered
        used = self._guidance.state
        y_ref = self._guidance.update(eta)
        if self._first_pose is None:
            self._first_pose = tuple(eta)
        if self._guidance.params.law != "los":
            self._law_state = LawState(stamp, used, self._guidance.state)
        newly_reached = len(self._guidance.reached) - reached_before
        self._reached_at.extend([stamp] * newly_reached)
        progressed = newly_reached or first
        # Before the reference leaves: a node killed after it restarts from here.
        if progressed or self._appended >= COMPACT_EVERY:
            self._keep_progress()
        elif self._law_state is not None:
            self._keep_law_state()
        reference = reference_data(y_ref, stamp)
        self._last = (stamp, reference)
        if progressed:      # before the reference: the plant hears a complete mission before the wrench it brings
            self._status.publish(mission_status_data(self.get_fully_qualified_name(), OK,
                                                     *self._mission_status(stamp)))
        self._reference.publish(reference)
        if stamp // 1_000_000_000 != self._second:
            self._second = stamp // 1_000_000_000
            message, progress = self._mission_status(stamp)
            self._diagnostics.publish(stamp, OK, message, mission_status_values(progress))
            self._publish_markers(stamp, tuple(ned_to_enu(y_ref[:3])))     # the LOS point, as the reference carries it

    def _keep_progress(self):
        """The progress into `guidance.progress_file` (auv_guidance.core.progress), written whole."""
        self._appended = 0
        self._keep(lambda: write_progress(self._progress_file, MissionProgressFile(
            self._mission, self._first_pose, tuple(self._reached_at), self._replaced_at,
            self._guidance.params.law, self._law_state)))

    def _keep_law_state(self):
        """This sample's law states onto the progress file: one row appended."""
        self._appended += 1
        self._keep(lambda: append_law_state(self._progress_file, self._law_state))

    def _keep(self, write):
        """Run `write` on the progress file, if one is kept. A file that cannot be written is
        reported and removed: a restart then flies the mission from its first waypoint rather
        than from a stale point of it."""
        if self._progress_file is None:
            return
        try:
            write()
        except OSError as error:
            self.get_logger().error(f"guidance.progress_file: cannot write {self._progress_file} "
                                    f"({error.strerror or error}); a restarted guidance flies its mission "
                                    "from the first waypoint")
            with contextlib.suppress(OSError):
                os.unlink(self._progress_file)
            self._progress_file = None

    def _publish_markers(self, stamp, los_point_enu=None):
        """The mission's picture on /auv/markers (auv_msgs_py.ros.markers): when it changes, and each second."""
        self._markers.publish(mission_markers(
            [wp.name for wp in self._mission.waypoints], self._mission.positions_enu(),
            self._guidance.params.sphere_of_acceptance, stamp,
            None if self._first_pose is None else ned_to_enu(self._first_pose[:3]), self._guidance.active,
            los_point_enu))

    def _mission_status(self, stamp):
        """(message, MissionProgress): active waypoint, reached waypoints with their times, the active leg (map)."""
        guidance, names = self._guidance, tuple(wp.name for wp in self._mission.waypoints)
        start, end = guidance.active_leg()
        if guidance.complete:
            message = "mission complete"
        else:
            message = f"waypoint {names[guidance.active]} active ({guidance.active + 1}/{len(names)})"
        progress = MissionProgress(
            stamp=stamp, active=guidance.active, complete=guidance.complete, names=names,
            waypoints_enu=self._mission.positions_enu(), reached=tuple(zip(guidance.reached, self._reached_at)),
            leg_start=ned_to_enu(start), leg_end=ned_to_enu(end))
        return message, progress

    def _on_path_copy(self, reader, data):
        """A Path from one of the two readers: handled, unless it is the twin of one the other reader
        has handled (the same bytes, within PAIRING_WINDOW_S), which pairs it off."""
        now = time.monotonic()
        digest = hashlib.blake2b(data, digest_size=16).digest()
        while self._unpaired and now - self._unpaired[0][2] > PAIRING_WINDOW_S:
            self._unpaired.popleft()
        for entry in self._unpaired:
            if entry[0] != reader and entry[1] == digest:
                self._unpaired.remove(entry)
                return
        self._unpaired.append((reader, digest, now))
        self._on_path(deserialize_message(data, Path))

    def _on_path(self, msg):
        now = self.get_clock().now().nanoseconds
        try:
            points = points_from_path(msg)
            mission = mission_from_points(points, source=WAYPOINTS)
        except (BadMessage, MissionError) as error:
            self._diagnostics.drop(self.topic_name(WAYPOINTS), error, now)
            return
        if points == [tuple(p) for p in self._mission.positions_enu()]:
            return                       # our own mission (or the same one again)
        if self._replaced_at is not None and now - self._replaced_at < MIN_REPLACEMENT_INTERVAL_NS:
            self._diagnostics.drop(self.topic_name(WAYPOINTS), BadMessage(
                "poses", f"a replacement {(now - self._replaced_at) * 1e-9:.2f} s after the last one "
                f"(at most one per {MIN_REPLACEMENT_INTERVAL_NS * 1e-9:g} s of sim time)", "rate limited"), now)
            return
        self._replaced_at = now
        self._mission = mission
        self._guidance.set_mission(mission.positions_ned())
        self._reached_at = []
        self._last = None
        self._first_pose = None         # the next odometry starts the new mission
        self._law_state = None          # and its laws' states at 0 (set_mission)
        self._keep_progress()           # before anyone hears of it: a restarted node flies the new mission
        self._waypoints.publish(path_msg(mission.positions_enu(), stamp_ns(msg.header.stamp)))
        self._publish_markers(stamp_ns(msg.header.stamp))
        self.get_logger().info(f"mission replaced from {WAYPOINTS}: {len(points)} waypoints")


def main(argv=None):
    return run_node(GuidanceNode, "guidance_node: 3-D LOS guidance; subscribes "
                    f"{ODOM} and {WAYPOINTS}; publishes {REFERENCE}, {WAYPOINTS}, {MISSION_STATUS}, {MARKERS}.",
                    SECTIONS, argv)
