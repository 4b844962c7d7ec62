"""`auv-sil bag info` against the rosbags reader; `auv-sil bag play` into `auv-sil record`, byte for byte;
`auv-sil record` stopped by a signal finalizes its bag; the /clock and the odometry of one sample logged
at the same sim time, what the plant applied over a sample at the time of the state it led to."""

import os
import signal
import subprocess
import sys
import time
from collections import defaultdict
from pathlib import Path

import pytest
from geometry_msgs.msg import WrenchStamped
from nav_msgs.msg import Odometry
from rclpy.serialization import deserialize_message
from rosbags.highlevel import AnyReader
from rosgraph_msgs.msg import Clock

from auv_msgs_py.core.clock import sample_ns
from auv_msgs_py.ros.conversions import stamp_ns
from auv_msgs_py.ros.topics import TFMessage
from auv_sim.cli import main
from auv_sim.graph.bringup import Graph, run_graph
from auv_sim.graph.run_bag import finish_run_bag, open_run_bag
from auv_sim.recording.bag import bag_file, read_messages
from auv_sim.ros2_tools.bag import summarize
from auv_sim.sil.scenario import load_scenario

AUV_SIL = [sys.executable, "-m", "auv_sim.cli"]
SETTLE_S = 3.0          # after the player's last message was acknowledged, for the recorder to write it


@pytest.fixture(scope="module")
def run_bag(tmp_path_factory, domain_ids):
    """A bag of a short lockstep run (5 s of sim time) of the paper preset on a two-waypoint mission."""
    directory = tmp_path_factory.mktemp("bag_tools")
    mission = directory / "short.yaml"
    mission.write_text("frame_id: map\nwaypoints:\n  - {name: P, x: 10.0, y: 4.0, z: -3.0}\n"
                       "  - {name: Q, x: 16.0, y: 12.0, z: -3.0}\n")
    scenario = load_scenario("paper", {"guidance": {"mission_file": str(mission)}, "simulation": {"t_max_s": 5.0}})
    bag = open_run_bag(directory / "run", scenario)
    log, _ = run_graph(scenario, domain_id=next(domain_ids), bag=bag)
    finish_run_bag(bag, log)
    return bag.directory


def short_run(mission, **simulation):
    return load_scenario("paper", {"guidance": {"mission_file": str(mission)}, "simulation": simulation})


def by_topic(directory):
    messages, complete = read_messages(bag_file(directory))
    assert complete
    topics = defaultdict(list)
    for message in messages:
        topics[message.topic].append(message)
    return topics


def test_clock_and_odometry_of_a_sample_share_its_log_time(run_bag):
    topics = by_topic(run_bag)
    assert len(topics["/clock"]) >= 50 and len(topics["/auv/odom"]) >= 50
    for message in topics["/clock"]:
        assert message.log_time == stamp_ns(deserialize_message(message.data, Clock).clock)
    for message in topics["/auv/odom"]:
        assert message.log_time == stamp_ns(deserialize_message(message.data, Odometry).header.stamp)


def test_what_acted_over_a_sample_is_logged_with_the_state_it_led_to(run_bag):
    """The plant sends the state of t_k+1 before the wrench and wave force it applied over [t_k, t_k+1)
    (stamped t_k): every one of them is in the bag, logged at t_k+1."""
    topics = by_topic(run_bag)
    sample = sample_ns(1, load_scenario("paper").sample_time)
    odometry = sorted({stamp_ns(deserialize_message(m.data, Odometry).header.stamp) for m in topics["/auv/odom"]})
    for topic in ("/auv/wrench_applied", "/auv/disturbance"):
        stamps = [stamp_ns(deserialize_message(m.data, WrenchStamped).header.stamp) for m in topics[topic]]
        assert len(stamps) == len(set(stamps))                          # one per step
        for message, stamp in zip(topics[topic], stamps):
            assert stamp + sample in odometry and message.log_time == stamp + sample
        # None lost: every step but the last (the run may end between a state and what led to it).
        assert set(odometry[:-2]) <= set(stamps)


@pytest.mark.parametrize("bag", ["run", "docs"])
def test_bag_info_agrees_with_rosbags(bag, run_bag, capsys):
    directory = run_bag if bag == "run" else Path(__file__).resolve().parents[3] / "docs" / "runs" / "paper-1"
    summary = summarize(directory)
    with AnyReader([directory]) as reader:
        assert summary.start_ns == reader.start_time
        # rosbags' end is the nanosecond after the last message, its duration end - start.
        assert summary.end_ns == reader.end_time - 1
        assert summary.duration_ns == reader.duration - 1
        assert summary.message_count == reader.message_count
        counts = defaultdict(int)
        for connection in reader.connections:
            counts[connection.topic] += connection.msgcount
        assert {t.name: t.count for t in summary.topics} == counts
        assert {t.name: t.type_name for t in summary.topics} == {c.topic: c.msgtype for c in reader.connections}
    assert main(["bag", "info", str(directory)]) == 0
    printed = capsys.readouterr().out
    assert "sim time" in printed and "Storage id:        mcap" in printed and "MCAP chunks: zstd" in printed
    assert f"Messages:          {summary.message_count}\n" in printed
    seconds = summary.duration_ns / 1e9
    assert f"Duration:          {seconds:.9f}s" in printed
    for topic in summary.topics:
        assert f"Topic: {topic.name} " in printed and f"Count: {topic.count} |" in printed


def start_record(bag, domain_id, *topics):
    env = dict(os.environ, FASTDDS_BUILTIN_TRANSPORTS="SHM")
    return subprocess.Popen([*AUV_SIL, "record", *topics, "--bag", str(bag), "--domain-id", str(domain_id)],
                            env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)


def play(bag, domain_id, *options):
    env = dict(os.environ, FASTDDS_BUILTIN_TRANSPORTS="SHM")
    done = subprocess.run([*AUV_SIL, "bag", "play", str(bag), "--domain-id", str(domain_id),
                           "--wait-for-subscribers", *options], env=env, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stdout + done.stderr
    return done.stderr


def as_republished(data):
    """A recorded payload as a raw publish puts it on the wire: Fast DDS pads a serialized message it is
    handed to a multiple of 4 bytes with zeros (ros2 bag play does the same; CDR readers ignore them)."""
    return data + b"\0" * (-len(data) % 4)


def stop_record(process):
    time.sleep(SETTLE_S)
    process.send_signal(signal.SIGINT)
    output, _ = process.communicate(timeout=60)
    assert process.returncode == 0, output


def test_played_into_record_gives_the_same_messages_byte_for_byte(run_bag, tmp_path, domain_id):
    recorder = start_record(tmp_path / "replayed", domain_id)
    try:
        output = play(run_bag, domain_id, "--rate", "10")
    finally:
        stop_record(recorder)
    original, replayed = by_topic(run_bag), by_topic(tmp_path / "replayed")
    original.pop("/parameter_events", None)     # not played unless asked for: what was set, not data
    replayed.pop("/parameter_events", None)     # the player's and the recorder's own announcements
    assert "sim time" in output
    if TFMessage is None:       # PyPI has no tf2_msgs: the player says so; the recorder makes them again
        assert "not played: /tf (tf2_msgs/msg/TFMessage: tf2_msgs is not installed), /tf_static" in output
    assert {"/tf", "/tf_static"} <= set(original)
    assert set(replayed) == set(original)
    for topic, messages in original.items():
        assert [m.data for m in replayed[topic]] == [as_republished(m.data) for m in messages], topic


def test_play_keeps_the_timing_and_publishes_clock(run_bag, tmp_path, domain_id):
    recorder = start_record(tmp_path / "clocked", domain_id, "/clock", "/auv/odom")
    try:
        started = time.monotonic()
        play(run_bag, domain_id, "--rate", "2", "--clock", "--topics", "/auv/odom")
        elapsed = time.monotonic() - started
    finally:
        stop_record(recorder)
    original, replayed = by_topic(run_bag), by_topic(tmp_path / "clocked")
    odometry = original["/auv/odom"]
    assert [m.data for m in replayed["/auv/odom"]] == [as_republished(m.data) for m in odometry]
    clock = [stamp_ns(deserialize_message(m.data, Clock).clock) for m in replayed["/clock"]]
    assert clock == sorted({m.log_time for m in odometry})
    span = (odometry[-1].log_time - odometry[0].log_time) * 1e-9
    assert elapsed >= span / 2                       # 5 s of sim time at 2x: at least 2.5 s of wall time


@pytest.mark.parametrize("arguments, named", [
    (["info", "no/such/bag"], "no/such/bag"),
    (["play", "no/such/bag"], "no/such/bag"),
    (["play", "RUN", "--rate", "0"], "--rate"),
    (["play", "RUN", "--rate", "nan"], "--rate"),
    (["play", "RUN", "--topics", "/auv/nothing"], "/auv/nothing"),
])
def test_bad_input_exits_2_naming_it(arguments, named, run_bag, capsys):
    arguments = [str(run_bag) if a == "RUN" else a for a in arguments]
    assert main(["bag", *arguments]) == 2
    err = capsys.readouterr().err
    assert named in err and "Traceback" not in err


def test_markers_and_path_are_recorded_and_draw_the_mission(run_bag):
    """/auv/markers and /auv/path decode from the bag (with rosbags, from the bag's own schemas): the
    waypoint markers sit on the mission's waypoints in map, the path on the odometry, once a second."""
    with AnyReader([run_bag]) as reader:
        decoded = defaultdict(list)
        for connection, log_time, raw in reader.messages():
            if connection.topic in ("/auv/markers", "/auv/path", "/auv/odom", "/auv/reference"):
                decoded[connection.topic].append((log_time, reader.deserialize(raw, connection.msgtype)))
    mission = [(10.0, 4.0, -3.0), (16.0, 12.0, -3.0)]
    assert len(decoded["/auv/markers"]) >= 5                       # at start, then once a second of 5 s
    _, markers = decoded["/auv/markers"][-1]
    assert markers.markers[0].action == 3                          # DELETEALL first: a replaced mission goes
    by_ns = defaultdict(list)
    for marker in markers.markers[1:]:
        assert marker.header.frame_id == "map"
        by_ns[marker.ns].append(marker)
    position = lambda p: (p.x, p.y, p.z)                           # noqa: E731
    assert [position(m.pose.position) for m in by_ns["waypoints"]] == mission
    assert [position(m.pose.position) for m in by_ns["acceptance"]] == mission
    assert all(m.scale.x == 6.0 for m in by_ns["acceptance"])      # diameter 2 rho_s
    assert [m.text for m in by_ns["labels"]] == ["P", "Q"]
    legs = [position(p) for p in by_ns["legs"][0].points]
    assert legs[1:] == mission and legs[0] == (0.0, 0.0, 0.0)      # from the start, through each waypoint
    stamp = markers.markers[1].header.stamp
    reference = next(r for _, r in decoded["/auv/reference"] if r.header.stamp == stamp)
    assert position(by_ns["los"][0].pose.position) == position(reference.pose.position)

    odometry = {(o.header.stamp.sec, o.header.stamp.nanosec): position(o.pose.pose.position)
                for _, o in decoded["/auv/odom"]}
    _, path = decoded["/auv/path"][-1]
    assert path.header.frame_id == "map" and len(path.poses) >= 5
    assert [p.header.stamp.sec for p in path.poses] == list(range(len(path.poses)))     # t = 0, 1, 2, ... s
    for pose in path.poses:
        assert pose.header.stamp.nanosec == 0
        assert position(pose.pose.position) == odometry[(pose.header.stamp.sec, 0)]


@pytest.mark.parametrize("stop_signal", [signal.SIGINT, signal.SIGTERM])
def test_recorder_stopped_by_a_signal_finalizes_the_bag(tmp_path, domain_id, short_mission, stop_signal):
    directory = tmp_path / "stopped"
    env = dict(os.environ, FASTDDS_BUILTIN_TRANSPORTS="SHM")
    recorder = subprocess.Popen([os.path.join(os.path.dirname(sys.executable), "auv-sil"), "record",
                                 "--bag", str(directory), "--domain-id", str(domain_id)],
                                env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    line = recorder.stdout.readline()
    while line and "recording" not in line:             # wait until it listens (and handles signals)
        line = recorder.stdout.readline()
    # Free-running at real time: the graph waits for no reader it does not count (its streams are volatile), and
    # in lockstep the short mission could be flown before the recorder's readers had matched its writers.
    scenario = load_scenario("paper", {"guidance": {"mission_file": str(short_mission)},
                                       "simulation": {"t_max_s": 120.0}, "sil": {"lockstep": False}})
    try:
        with Graph(scenario, domain_id=domain_id) as graph:
            graph.spin_until(lambda: graph.monitor.complete_stamp() is not None, 120.0)
            recorder.send_signal(stop_signal)
            output, _ = recorder.communicate(timeout=30)
    finally:
        if recorder.poll() is None:
            recorder.kill()
    assert recorder.returncode == 0, output
    messages, complete = read_messages(bag_file(directory))
    assert complete and len(messages) > 100
    with AnyReader([directory]) as reader:
        assert sum(c.msgcount for c in reader.connections) == len(messages)
