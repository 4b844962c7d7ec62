"""The chaos suite: `auv-sil run` under killed nodes, signals and load, checked from outside.

Every test drives the real command line as a user would (a subprocess, its own ROS domain and
temporary directory) and checks the outcome it reports, the processes it leaves (by PID) and
the files it leaves (by path). Bounded: each run has a timeout, each loop a count.
"""

import json
import os
import random
import re
import signal
import subprocess
import sys
import threading
import time
from collections import Counter
from datetime import datetime
from pathlib import Path

import pytest
import rclpy
import yaml
from rosbags.highlevel import AnyReader
from rosgraph_msgs.msg import Clock

from auv_msgs_py.ros.qos import RECORD_CLOCK_QOS
from auv_msgs_py.ros.shm import MIN_AGE_S, SHM_DIRECTORY, domain_ports
from auv_msgs_py.ros.topics import CLOCK, ODOM
from auv_sim.graph.supervisor import GUIDANCE_PROGRESS_FILE
from auv_sim.sil.metrics import FAULT_KINDS

# These tests load the machine on purpose (busy loops, four graphs at once, a flood, 20 kills): under
# pytest-xdist they run one after another on one worker, as in a single process, never beside each other.
pytestmark = pytest.mark.xdist_group("chaos")

AUV_SIL = os.path.join(os.path.dirname(sys.executable), "auv-sil")
TIMING_KEYS = {"solve_time_ms", "wall_time_s", "real_time_factor"}
NODE_EXECUTABLES = ("plant_node", "guidance_node", "mpc_node")


def short_preset(tmp_path, mission):
    """The paper preset flying the short mission (about 25 s of sim time)."""
    text = Path(__file__).parents[3].joinpath("src/auv_sim/auv_sim/config/paper.yaml").read_text()
    path = tmp_path / "short-preset.yaml"
    path.write_text(text.replace("mission_file: missions/paper.yaml", f"mission_file: {mission}"))
    return path


def start_run(tmp_path, domain_id, *options, name="run"):
    """`auv-sil run` in its own TMPDIR; (process, bag directory, json path, tmpdir)."""
    tmpdir = tmp_path / f"{name}-tmp"
    tmpdir.mkdir()
    bag, out = tmp_path / f"{name}-bag", tmp_path / f"{name}.json"
    env = dict(os.environ, FASTDDS_BUILTIN_TRANSPORTS="SHM", TMPDIR=str(tmpdir))
    process = subprocess.Popen([AUV_SIL, "run", "--domain-id", str(domain_id), "--bag", str(bag),
                                "--json", str(out), *map(str, options)],
                               env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    return process, bag, out, tmpdir


def children(pid):
    """{pid: executable name} of the node processes whose parent is `pid`."""
    found = {}
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            stat = (entry / "stat").read_text()
            cmdline = (entry / "cmdline").read_bytes().split(b"\0")
        except OSError:
            continue
        ppid = int(stat.rsplit(")", 1)[1].split()[1])
        name = next((n for n in NODE_EXECUTABLES if any(arg.endswith(n.encode()) for arg in cmdline[:2])), None)
        if ppid == pid and name:
            found[int(entry.name)] = name
    return found


def alive(pid):
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return False
    return stat.rsplit(")", 1)[1].split()[0] != "Z"


def wait_for(condition, timeout, period=0.05):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        value = condition()
        if value:
            return value
        time.sleep(period)
    return None


def give_up(process):
    """SIGKILL a run the test gives up on (a step failed, a timeout) with its node processes, which
    would fly on as orphans and load every test after it. A run that has ended is left as it is: what
    it left behind is for the test to find."""
    if process.poll() is not None:
        return
    nodes = children(process.pid)
    process.kill()
    for pid in nodes:
        try:
            os.killpg(pid, signal.SIGKILL)      # each node leads its process group
        except ProcessLookupError:
            pass


def finish(process, timeout=240):
    try:
        out, err = process.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        give_up(process)
        out, err = process.communicate()
        pytest.fail(f"auv-sil run did not end within {timeout} s:\n{out}\n{err}")
    return process.returncode, out + err


def read_whole_bag(bag):
    """Every message of the bag through rosbags (it refuses a file without a valid end)."""
    with AnyReader([bag]) as reader:
        counts = {}
        for connection, _, _ in reader.messages():
            counts[connection.topic] = counts.get(connection.topic, 0) + 1
    return counts


def assert_no_leftovers(pids, tmpdir):
    still = [pid for pid in pids if alive(pid)]
    assert not still, f"processes left: {still}"
    assert not list(Path(tmpdir).glob("auv-sil-*")), list(Path(tmpdir).iterdir())


def test_a_killed_mpc_is_respawned_counted_and_the_mission_completes(tmp_path, short_mission, domain_id):
    kills = 20
    process, bag, out, tmpdir = start_run(tmp_path, domain_id, "--processes", "--preset",
                                          short_preset(tmp_path, short_mission), "--t-max", 600)
    seen, killed = set(), 0
    try:
        for _ in range(kills):
            # A fresh MPC that has been up long enough to answer (its imports alone take a while).
            pid = wait_for(lambda: next((p for p, n in children(process.pid).items()
                                         if n == "mpc_node" and p not in seen), None), 60)
            assert pid, "no MPC process to kill"
            seen.add(pid)
            time.sleep(0.4)
            if process.poll() is not None:
                break
            os.kill(pid, signal.SIGKILL)
            killed += 1
        seen.update(children(process.pid))
        status, output = finish(process)
    finally:
        give_up(process)
    assert killed == kills, output
    metrics = json.loads(out.read_text())
    faults = metrics["faults"]
    assert status == 3, output
    assert metrics["mission_complete"]
    assert faults["node_exits"]["count"] == kills and faults["node_restarts"]["count"] == kills, faults
    assert {e["node"] for e in faults["node_exits"]["events"]} == {"mpc_node"}
    assert {e.get("signal") for e in faults["node_exits"]["events"]} == {"SIGKILL"}
    assert json.loads((bag / "metrics.json").read_text())["faults"] == faults
    assert_no_leftovers(seen, tmpdir)


def test_a_killed_guidance_carries_on_its_mission_and_the_trajectory_is_unchanged(tmp_path, domain_id, paper_run):
    """Guidance killed three times during the paper's mission (after 30, 70 and 120 s of sim
    time: the later kills past waypoints A and B, reached at 54.2 and 98.2 s) carries on from the
    progress it kept; the lockstep loop waits for it, so the run flies the plain loop's trajectory
    bit for bit. The bag's counts lag the loop under load (by 30 s of sim time seen here), so the
    last kill is well before the mission's end (186.4 s); the worst moment for a kill is
    auv_guidance's test_guidance_node."""
    kill_after_commands = (300, 700, 1200)          # MPC commands in the bag, 0.1 s of sim time each
    process, bag, out, tmpdir = start_run(tmp_path, domain_id, "--processes", "--t-max", 600)
    seen = set()
    try:
        for commands in kill_after_commands:
            assert wait_for(lambda commands=commands: _recorded(bag, "/auv/wrench_cmd") >= commands, 120), commands
            pid = wait_for(lambda: next((p for p, n in children(process.pid).items()
                                         if n == "guidance_node" and p not in seen), None), 60)
            assert pid, "no guidance process to kill"
            seen.add(pid)
            os.kill(pid, signal.SIGKILL)
        seen.update(children(process.pid))
        status, output = finish(process)
    finally:
        give_up(process)
    metrics = json.loads(out.read_text())
    faults = metrics["faults"]
    assert status == 3, output
    assert faults["node_exits"]["count"] == len(kill_after_commands) == faults["node_restarts"]["count"], faults
    assert {e["node"] for e in faults["node_exits"]["events"]} == {"guidance_node"}
    plain = json.loads(json.dumps(paper_run[1]))
    for key in set(plain) - TIMING_KEYS - {"faults"}:
        assert metrics[key] == plain[key], key      # bit for bit: the same floats
    assert_no_leftovers(seen, tmpdir)


def test_a_killed_plant_ends_the_run_naming_it_and_keeps_the_bag(tmp_path, domain_id):
    process, bag, out, tmpdir = start_run(tmp_path, domain_id, "--processes", "--t-max", 600)
    try:
        # Killed once the loop runs (the bag's first chunk is on disk), early in the paper's mission.
        assert wait_for(lambda: _messages_flowing(bag), 90)
        nodes = children(process.pid)
        pid = next(p for p, n in nodes.items() if n == "plant_node")
        os.kill(pid, signal.SIGKILL)
        status, output = finish(process)
    finally:
        give_up(process)
    assert status == 1, output
    assert "plant_node exited (signal SIGKILL)" in output
    metrics = json.loads(out.read_text())
    assert not metrics["mission_complete"] and "plant_node" in metrics["failure"]
    assert metrics["faults"]["node_exits"]["events"][0]["node"] == "plant_node"
    assert read_whole_bag(bag)["/auv/odom"] > 0
    assert (bag / "report.md").exists()
    assert_no_leftovers(nodes, tmpdir)


def _recorded(bag, topic):
    """Messages on `topic` the bag's metadata counts (the recorder rewrites it every second)."""
    try:
        info = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    except (OSError, yaml.YAMLError, KeyError, TypeError):
        return 0
    counts = {t["topic_metadata"]["name"]: t["message_count"] for t in info.get("topics_with_message_count") or []}
    return counts.get(topic, 0)


def _messages_flowing(bag):
    """The loop runs: the bag counts 100 commands of the MPC (10 s of sim time).

    Odometry alone does not say so: the plant re-sends its first state until the MPC answers,
    and a node process can take seconds to start on a loaded machine.
    """
    return _recorded(bag, "/auv/wrench_cmd") >= 100


def test_a_run_stopped_at_once_still_says_why(tmp_path, domain_id):
    """Stopped before (or just after) its first samples, a run's --json outcome is never empty."""
    process, bag, out, tmpdir = start_run(tmp_path, domain_id, "--processes", "--t-max", 600)
    try:
        assert wait_for(lambda: out.exists(), 60)        # the run has checked its outputs
        process.send_signal(signal.SIGINT)
        status, output = finish(process, timeout=60)
    finally:
        give_up(process)
    assert status == 128 + signal.SIGINT and "Traceback" not in output, output
    outcome = json.loads(out.read_text())
    assert outcome["mission_complete"] is False and outcome["failure"], outcome
    assert set(outcome["faults"]) == set(FAULT_KINDS), outcome        # what was counted by then, every kind


@pytest.mark.parametrize("mode", ["in-process", "processes"])
@pytest.mark.parametrize("stop_signal", [signal.SIGINT, signal.SIGTERM, signal.SIGHUP],
                         ids=["SIGINT", "SIGTERM", "SIGHUP"])
def test_a_signal_ends_the_run_in_order(tmp_path, domain_id, mode, stop_signal):
    options = ["--processes"] if mode == "processes" else []
    process, bag, out, tmpdir = start_run(tmp_path, domain_id, *options, "--t-max", 600)
    try:
        assert wait_for(lambda: _messages_flowing(bag), 90), "the run never got going"
        nodes = children(process.pid)
        assert len(nodes) == (3 if options else 0)
        process.send_signal(stop_signal)
        status, output = finish(process, timeout=60)
    finally:
        give_up(process)
    assert status == 128 + stop_signal, output
    assert "Traceback" not in output
    counts = read_whole_bag(bag)                    # the MCAP finalized: rosbags reads it to the end
    assert counts["/auv/odom"] > 0 and counts["/auv/wrench_cmd"] > 0
    metrics = json.loads(out.read_text())
    assert not metrics["mission_complete"] and signal.Signals(stop_signal).name in metrics["failure"]
    assert (bag / "report.md").exists() and json.loads((bag / "metrics.json").read_text())["faults"] == \
        metrics["faults"]
    assert_no_leftovers(nodes, tmpdir)


@pytest.mark.long
def test_four_graphs_at_once_fly_what_each_flies_alone(tmp_path, short_mission, domain_ids):
    preset = short_preset(tmp_path, short_mission)
    solo, bag, out, _ = start_run(tmp_path, next(domain_ids), "--processes", "--preset", preset, name="solo")
    status, output = finish(solo)
    assert status == 0, output
    alone = json.loads(out.read_text())
    runs = [start_run(tmp_path, next(domain_ids), "--processes", "--preset", preset, name=f"load{i}")
            for i in range(4)]
    try:
        results = [(finish(process), out, bag) for process, bag, out, _ in runs]
    finally:
        for process, *_ in runs:
            give_up(process)
    for (status, output), out, bag in results:
        assert status == 0, output
        metrics = json.loads(out.read_text())
        for key in set(alone) - TIMING_KEYS:
            assert metrics[key] == alone[key], key          # bit for bit: the same floats
        assert all(entry["count"] == 0 for entry in metrics["faults"].values())
        # A healthy run loses nothing: the bag holds every sample's odometry and command.
        counts = read_whole_bag(bag)
        samples = round(metrics["simulated_time_s"] / 0.1)
        assert counts["/auv/odom"] >= samples + 1 and counts["/auv/wrench_cmd"] >= samples
        assert counts["/auv/wrench_applied"] >= samples


SUPPORT = Path(__file__).resolve().parents[2] / "support"      # tests/support, for the flooder's process

FLOODER = '''
import math, sys, time
sys.path.insert(0, sys.argv[3])         # tests/support: the message builders the tests share
import numpy as np
import rclpy
from nav_msgs.msg import Odometry, Path
from geometry_msgs.msg import PoseStamped, WrenchStamped
from ros_messages import odometry_msg, reference_msg, wrench_msg
from auv_msgs_py.ros.conversions import path_msg
from auv_msgs_py.ros.qos import LATCHED_QOS, STREAM_QOS
per_topic, rate = int(sys.argv[1]), float(sys.argv[2])
rclpy.init()
node = rclpy.create_node("flooder")
odom = node.create_publisher(Odometry, "/auv/odom", STREAM_QOS)
reference = node.create_publisher(PoseStamped, "/auv/reference", STREAM_QOS)
wrench = node.create_publisher(WrenchStamped, "/auv/wrench_cmd", STREAM_QOS)
waypoints = node.create_publisher(Path, "/auv/waypoints", LATCHED_QOS)
FAR = 1e9      # ns: stamps far in the future (1e6 s) for the plausible ones

def odometry(change, stamp=0):
    msg = odometry_msg(np.zeros(6), np.zeros(6), stamp)
    change(msg)
    return msg

def reference_(change):
    msg = reference_msg(np.zeros(6), 0)
    change(msg)
    return msg

def wrench_(change):
    msg = wrench_msg(np.zeros(6), 0)
    change(msg)
    return msg

def setattr_(path, value):
    def change(msg):
        *parents, leaf = path.split(".")
        target = msg
        for name in parents:
            target = getattr(target, name)
        setattr(target, leaf, value)
    return change

odoms = [odometry(setattr_("pose.pose.position.x", math.nan)), odometry(setattr_("twist.twist.linear.y", math.inf)),
         odometry(setattr_("pose.pose.position.z", 1e30)), odometry(setattr_("twist.twist.angular.z", 1e9)),
         odometry(lambda m: [setattr(m.pose.pose.orientation, a, 0.0) for a in "xyzw"]),
         odometry(setattr_("header.frame_id", "odom")), odometry(setattr_("child_frame_id", "imu")),
         odometry(lambda m: None, stamp=10**6 * 10**9),          # plausible, from the future
         odometry(lambda m: None, stamp=-10**9)]                 # plausible, from before the run: always the past
# (A plausible odometry stamped with the current sample cannot be refused: rclpy gives no publisher
# GID (docs/graph.md, bad messages). Stamped 0 it raced the plant's first state and, now and then, won.)
references = [reference_(setattr_("pose.position.x", math.nan)), reference_(setattr_("pose.position.y", 1e30)),
              reference_(setattr_("header.frame_id", "odom")),
              reference_(lambda m: [setattr(m.pose.orientation, a, 0.0) for a in "xyzw"])]
wrenches = [wrench_(setattr_("wrench.force.x", math.nan)), wrench_(setattr_("wrench.torque.z", 1e30)),
            wrench_(setattr_("header.frame_id", "map"))]
huge = path_msg([(float(i), 0.0, -1.0) for i in range(10_000)], 0)
bad_path = path_msg([(1.0, 2.0, -3.0), (math.inf, 5.0, -6.0)], 0)
sent = {"/auv/odom": 0, "/auv/reference": 0, "/auv/wrench_cmd": 0, "/auv/waypoints": 0}
time.sleep(1.0)                     # discovery
period, started = 1.0 / rate, time.monotonic()
for i in range(per_topic):
    odom.publish(odoms[i % len(odoms)])
    reference.publish(references[i % len(references)])
    wrench.publish(wrenches[i % len(wrenches)])
    waypoints.publish(huge if i % 100 == 0 else bad_path)
    for topic in sent:
        sent[topic] += 1
    delay = started + (i + 1) * period - time.monotonic()
    if delay > 0:
        time.sleep(delay)
print(sent, flush=True)
node.destroy_node()
rclpy.shutdown()
'''


@pytest.mark.long
def test_a_flood_of_bad_messages_changes_nothing_and_every_kind_is_counted(tmp_path, domain_id, paper_run):
    """The paper mission as processes under a flood: its trajectory is the plain loop's (which the
    clean lockstep graph flies bit for bit). The paper mission, not a short one: its loop runs
    long enough (10-20 s) that every node has discovered the flooder while it runs (a lost DDS
    discovery announcement costs seconds; the nodes read volatile and see only what comes after)."""
    per_topic, rate = 10_000, 1000.0          # messages per input topic, per second
    domain = domain_id
    script = tmp_path / "flooder.py"
    script.write_text(FLOODER)
    env = dict(os.environ, FASTDDS_BUILTIN_TRANSPORTS="SHM", ROS_DOMAIN_ID=str(domain))
    flooder = subprocess.Popen([sys.executable, str(script), str(per_topic), str(rate), str(SUPPORT)], env=env,
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        time.sleep(2.0)                   # the flood is on before the graph starts
        process, bag, out, tmpdir = start_run(tmp_path, domain, "--processes", name="flood")
        status, output = finish(process)
        flood_out, flood_err = flooder.communicate(timeout=120)
    finally:
        flooder.kill()
    assert "{'/auv/odom': 10000" in flood_out, flood_err
    assert status == 3, output                                  # complete, with faults
    alone, flooded = json.loads(json.dumps(paper_run[1])), json.loads(out.read_text())
    assert flooded["faults"]["node_exits"]["count"] == 0        # no node died
    for key in set(alone) - TIMING_KEYS - {"faults"}:
        assert flooded[key] == alone[key], key                  # bit for bit: the same floats
    faults = flooded["faults"]
    assert faults["foreign_publishers"]["count"] >= 1
    by_topic = faults["dropped_messages"]["by_topic"]
    assert set(by_topic) >= {"/auv/odom", "/auv/reference", "/auv/wrench_cmd", "/auv/waypoints"}, (by_topic, output)
    assert set(by_topic["/auv/odom"]) >= {
        "pose.pose.position: not finite", "twist.twist.linear: not finite", "pose.pose.position: out of bounds",
        "twist.twist.angular: out of bounds", "pose.pose.orientation: zero-norm quaternion",
        "header.frame_id: unexpected frame", "child_frame_id: unexpected frame", "header.stamp: in the future",
        "header.stamp: in the past"}, by_topic["/auv/odom"]
    assert set(by_topic["/auv/reference"]) >= {
        "pose.position: not finite", "pose.position: out of bounds", "header.frame_id: unexpected frame",
        "pose.orientation: zero-norm quaternion"}, by_topic["/auv/reference"]
    assert set(by_topic["/auv/wrench_cmd"]) >= {
        "wrench.force: not finite", "wrench.torque: out of bounds", "header.frame_id: unexpected frame"}
    assert set(by_topic["/auv/waypoints"]) >= {"poses: too many waypoints", "poses[1].pose.position: not finite"}
    for entry in faults.values():           # every count is a count of something seen, with its time
        assert (entry["count"] == 0) == (entry["first_time_s"] is None)


# `auv-sil` as a user runs it, saying when its loop started (wall clock): the run measures that
# (RunLog.start_up_s, from the node processes' spawn) but its outcome leaves it out.
TIMED_AUV_SIL = """
import sys, time
from auv_sim import cli
from auv_sim.graph import flight
fly_to_the_end = flight.fly_to_the_end

def timed(graph, *args):
    started = time.time()
    log = fly_to_the_end(graph, *args)
    print(f"loop started at {started + log.start_up_s:.6f}, {log.start_up_s:.6f} s after the node processes' spawn",
          flush=True)
    return log

flight.fly_to_the_end = timed
sys.exit(cli.main())
"""
NODE_LOGGERS = ("auv.plant", "auv.guidance", "auv.mpc")     # rcl names a logger by the node's namespace and name
LOG_FORMAT = "[{severity}] [{time}] [{name}]: {message}"


def _domain_files(domain_id):
    """{name: mtime} of the files of the domain's Fast DDS ports in /dev/shm."""
    ports, found = domain_ports(domain_id), {}
    for path in SHM_DIRECTORY.iterdir():
        match = re.fullmatch(r"(?:sem\.)?fastrtps_port(\d+)(?:_el|_sl|_mutex)?", path.name)
        if match and int(match[1]) in ports:
            try:
                found[path.name] = path.lstat().st_mtime
            except FileNotFoundError:
                continue
    return found


def _nodes_started(log_dir):
    """Wall time at which the last of the three nodes had started: its first log line, written at the
    end of its constructor, its participant and every reader and writer made."""
    first = {}
    for path in Path(log_dir).glob("*.log"):
        for line in path.read_text().splitlines():
            match = re.match(r"\[INFO\] \[(\d+\.\d+)\] \[([\w.]+)\]", line)
            if match and match[2] in NODE_LOGGERS:
                first.setdefault(match[2], float(match[1]))
    assert set(first) == set(NODE_LOGGERS), first
    return max(first.values())


def _kill_mid_run(tmp_path, domain_id, name, rng):
    """`auv-sil run --processes` SIGKILLed with every node while its loop runs."""
    tmpdir = tmp_path / name
    (tmpdir / "ros-log").mkdir(parents=True)
    env = dict(os.environ, FASTDDS_BUILTIN_TRANSPORTS="SHM", TMPDIR=str(tmpdir), ROS_LOG_DIR=str(tmpdir / "ros-log"))
    process = subprocess.Popen([AUV_SIL, "run", "--processes", "--domain-id", str(domain_id), "--no-record",
                                "--t-max", "600"], env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                               text=True)

    def loop_on():
        """Guidance writes its progress file before the reference of the first sample."""
        return bool(list(tmpdir.glob(f"auv-sil-*/{GUIDANCE_PROGRESS_FILE}")))
    try:
        wait_for(lambda: process.poll() is not None or loop_on(), 90)
        time.sleep(rng.uniform(1.2, 2.0))       # into the loop (the paper's mission flies for 10 s and more)
        going = loop_on() and process.poll() is None
    finally:
        nodes = children(process.pid)
        process.kill()
        for pid in nodes:
            try:
                os.killpg(pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
        _, errors = process.communicate()
    assert going and len(nodes) == 3, f"{name}: the run to kill did not get going (nodes {nodes}):\n{errors}"
    assert wait_for(lambda: not any(alive(pid) for pid in nodes), 10), "a node outlived its SIGKILL"


def _spread(values):
    values = sorted(values)
    return "/".join(f"{v:.3f}" for v in (values[0], values[len(values) // 2], values[-1]))


@pytest.mark.long
def test_a_run_killed_with_its_nodes_never_breaks_the_next_on_its_domain(tmp_path, short_mission, domain_id):
    """A `--processes` run SIGKILLed with all its nodes mid-run, 20 times on one domain: Fast DDS
    leaves their shared-memory ports and segments (eProsima/Fast-DDS#5053, #5469), which once stalled
    the next run at t_0. After each kill the next run on the domain removes them (what the kill left
    on the domain's ports and more: every dead process's segment), its loop starts within 2 s of its
    nodes' start (the node processes' imports, seconds on a loaded machine, are not counted) and the
    mission completes without a fault."""
    kills, rng = 20, random.Random(5053)
    left_by_kills, removed_by_next, holds, start_ups = [], [], [], []
    for round_ in range(kills):
        _kill_mid_run(tmp_path, domain_id, f"killed-{round_}", rng)
        left = _domain_files(domain_id)
        assert left, "the kill left no shared-memory port (then there is nothing to test)"
        # Older than the cleaner's age limit when the next run looks (files younger are never judged).
        time.sleep(max(0.0, max(left.values()) + MIN_AGE_S - time.time()))
        tmpdir = tmp_path / f"next-{round_}"
        (tmpdir / "ros-log").mkdir(parents=True)
        env = dict(os.environ, FASTDDS_BUILTIN_TRANSPORTS="SHM", TMPDIR=str(tmpdir),
                   ROS_LOG_DIR=str(tmpdir / "ros-log"), RCUTILS_CONSOLE_OUTPUT_FORMAT=LOG_FORMAT)
        out = tmpdir / "outcome.json"
        done = subprocess.run([sys.executable, "-c", TIMED_AUV_SIL, "run", "--processes", "--domain-id",
                               str(domain_id), "--no-record", "--set", f"guidance.mission_file={short_mission}",
                               "--json", str(out)], env=env, capture_output=True, text=True, timeout=120)
        output = done.stdout + done.stderr
        assert done.returncode == 0, f"round {round_}: {output}"            # complete, no fault
        assert json.loads(out.read_text())["mission_complete"]
        loop = re.search(r"loop started at (\d+\.\d+), (\d+\.\d+) s after", done.stdout)
        removed = re.search(r"removed (\d+) Fast DDS shared-memory file", done.stderr)
        assert loop and removed, output
        assert int(removed[1]) >= len(left), (round_, left, output)
        hold = float(loop[1]) - _nodes_started(tmpdir / "ros-log")
        assert hold < 2.0, f"round {round_}: the loop started {hold:.2f} s after the nodes:\n{output}"
        left_by_kills.append(len(left))
        removed_by_next.append(int(removed[1]))
        holds.append(hold)
        start_ups.append(float(loop[2]))
    print(f"\n{kills} kills; files the kills left on the domain's ports: {sum(left_by_kills)}, removed by the next "
          f"runs (with every dead process's segment): {sum(removed_by_next)}; the loop after the nodes' start "
          f"(min/median/max) {_spread(holds)} s, after their spawn {_spread(start_ups)} s")


# An outcome on time under load: `auv-sil run --processes` beside three busy loops, its MPC killed
# five times. The launcher's monitor runs behind the loop there (it takes every message in turn,
# on one thread with the recorder); what must not lag is taken from the newest sample DDS holds.
# - Each node exit's time in the outcome is the sample the loop waited at for the dead MPC: the
#   bag holds the plant's re-sends of that state (odometry recorded more than once at one stamp).
# - Each progress line is at most 1 s of wall time behind the loop: the wall time the line says
#   it was written at, against the wall time the plant published the sample after the one it
#   shows (its /clock message's DDS source timestamp, as this test reads them all; a loop waiting
#   for a respawned MPC has not moved on). Both are the system's clock, so neither this test's own
#   delays under the load nor the pipe's count.

BUSY_LOOPS = 3
KILLS = 5
MAX_PROGRESS_LAG_S = 1.0


class ClockWatch:
    """When the plant published each sim time: (sim time [s], its DDS source timestamp [s, system clock])."""

    def __init__(self, domain_id):
        self.samples = []
        self._context = rclpy.Context()
        rclpy.init(context=self._context, domain_id=domain_id)
        self._node = rclpy.create_node("clock_watch", context=self._context)
        self._reader = self._node.create_subscription(Clock, CLOCK, lambda _: None, RECORD_CLOCK_QOS)
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._watch, daemon=True)
        self._thread.start()

    def _watch(self):
        while not self._stop.wait(0.01):
            with self._reader.handle:
                while (taken := self._reader.handle.take_message(Clock, False)) is not None:
                    clock, info = taken[0].clock, taken[1]
                    self.samples.append((clock.sec + clock.nanosec * 1e-9, info["source_timestamp"] * 1e-9))

    def moved_past(self, sim_time):
        """The wall time the plant first published a sim time after `sim_time`, None if it never did
        (as far as this watch saw): from then on a line showing `sim_time` is behind the loop."""
        return next((wall for sim, wall in self.samples if sim > sim_time + 1e-6), None)

    def close(self):
        self._stop.set()
        self._thread.join(timeout=5)
        self._node.destroy_node()
        rclpy.try_shutdown(context=self._context)


def busy_loops(count, seconds):
    return [subprocess.Popen([sys.executable, "-c", f"import time\nend = time.time() + {seconds}\n"
                              "while time.time() < end: pass"]) for _ in range(count)]


def odometry_resent_at(bag):
    """Stamps [s] at which the bag holds more than one odometry message (the plant re-sent its state)."""
    with AnyReader([bag]) as reader:
        connections = [c for c in reader.connections if c.topic == ODOM]
        stamps = Counter()
        for connection, _, raw in reader.messages(connections=connections):
            header = reader.deserialize(raw, connection.msgtype).header
            stamps[header.stamp.sec * 1_000_000_000 + header.stamp.nanosec] += 1
    return sorted(stamp * 1e-9 for stamp, count in stamps.items() if count > 1)


@pytest.mark.long
def test_fault_times_and_the_progress_line_keep_up_under_load(tmp_path, domain_id):
    loops = busy_loops(BUSY_LOOPS, 300)
    watch = ClockWatch(domain_id)
    lines = []                      # the run's stderr
    try:
        process, bag, out, _ = start_run(tmp_path, domain_id, "--processes", "--preset", "paper", "--t-max", 400)

        def read_stderr():
            lines.extend(process.stderr)
        reader = threading.Thread(target=read_stderr, daemon=True)
        reader.start()
        assert wait_for(lambda: watch.samples and watch.samples[-1][0] > 1.0, 120), "the loop did not start"
        seen, killed = set(), 0
        for _ in range(KILLS):
            pid = wait_for(lambda: next((p for p, n in children(process.pid).items()
                                         if n == "mpc_node" and p not in seen), None), 60)
            assert pid, "no MPC process to kill"
            seen.add(pid)
            # The loop runs on with this MPC (5 s of sim time past the last kill), and the monitor falls behind.
            at = watch.samples[-1][0]
            wait_for(lambda at=at: process.poll() is not None or watch.samples[-1][0] > at + 5.0, 120)
            if process.poll() is not None:
                break
            os.kill(pid, signal.SIGKILL)
            killed += 1
        status = process.wait(timeout=400)
        reader.join(timeout=10)
        process.stdout.close()
        process.stderr.close()
    finally:
        give_up(process)
        for loop in loops:
            loop.kill()
        watch.close()
    assert killed == KILLS, "".join(lines)
    assert status == 3, "".join(lines)

    faults = json.loads(out.read_text())["faults"]
    exits = [event["time_s"] for event in faults["node_exits"]["events"]]
    assert len(exits) == KILLS, faults
    assert len(set(exits)) == KILLS, exits          # five deaths at five samples
    # A respawned MPC killed before this loaded launcher discovered its writers takes the samples it
    # solved with it (a dead writer repairs nothing): those are counted missing, and nothing else is.
    assert {kind for kind, entry in faults.items() if entry["count"]} <= {"node_exits", "node_restarts",
                                                                         "missing_samples"}, faults
    waited_at = odometry_resent_at(bag)
    sample = 0.1
    for time_s in exits:
        nearest = min(waited_at, key=lambda t: abs(t - time_s))
        assert abs(nearest - time_s) <= sample + 1e-9, (time_s, exits, waited_at)
    assert faults["node_exits"]["first_time_s"] == min(exits)

    progress = [line.split(" | ") for line in lines if line.startswith("t =")]
    assert len(progress) >= 3, lines
    lags = []
    # The last line is the run's end, written once the loop has ended (as the launcher then waits for
    # the last samples to settle): the lines before it are the live ones that must keep up.
    for fields in progress[:-1]:
        sim_time = float(fields[0].split()[2])
        written = datetime.fromisoformat(fields[-1].strip()).timestamp()
        moved = watch.moved_past(sim_time)
        lags.append(0.0 if moved is None else max(0.0, written - moved))
    assert max(lags) <= MAX_PROGRESS_LAG_S, lags
