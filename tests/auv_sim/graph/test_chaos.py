"""The chaos suite: `auv-sil run` under killed nodes, signals and load, checked from outside.

Every test drives the real command line as a user would (a subprocess, its own ROS domain and
temporary directory) and checks the outcome it reports, the processes it leaves (by PID) and
the files it leaves (by path). Bounded: each run has a timeout, each loop a count.
"""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml
from rosbags.highlevel import AnyReader

from auv_sim.sil.metrics import FAULT_KINDS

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


def finish(process, timeout=240):
    try:
        out, err = process.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        process.kill()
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
        process.kill()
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
        process.kill()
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
        process.kill()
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
        process.kill()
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
        process.kill()
    assert status == 128 + stop_signal, output
    assert "Traceback" not in output
    counts = read_whole_bag(bag)                    # the MCAP finalized: rosbags reads it to the end
    assert counts["/auv/odom"] > 0 and counts["/auv/wrench_cmd"] > 0
    metrics = json.loads(out.read_text())
    assert not metrics["mission_complete"] and signal.Signals(stop_signal).name in metrics["failure"]
    assert (bag / "report.md").exists() and json.loads((bag / "metrics.json").read_text())["faults"] == \
        metrics["faults"]
    assert_no_leftovers(nodes, tmpdir)


def test_four_graphs_at_once_fly_what_each_flies_alone(tmp_path, short_mission, domain_ids):
    preset = short_preset(tmp_path, short_mission)
    solo, bag, out, _ = start_run(tmp_path, next(domain_ids), "--processes", "--preset", preset, name="solo")
    status, output = finish(solo)
    assert status == 0, output
    alone = json.loads(out.read_text())
    runs = [start_run(tmp_path, next(domain_ids), "--processes", "--preset", preset, name=f"load{i}")
            for i in range(4)]
    results = [(finish(process), out, bag) for process, bag, out, _ in runs]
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


FLOODER = '''
import math, sys, time
import numpy as np
import rclpy
from nav_msgs.msg import Odometry, Path
from geometry_msgs.msg import PoseStamped, WrenchStamped
from auv_msgs_py.ros.conversions import odometry_msg, path_msg, reference_msg, wrench_msg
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
# GID (README, Bad messages). Stamped 0 it raced the plant's first state and, now and then, won.)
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
    flooder = subprocess.Popen([sys.executable, str(script), str(per_topic), str(rate)], env=env,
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


def test_a_failure_while_spawning_stops_what_was_started(tmp_path, monkeypatch, domain_id):
    from auv_sim.graph import bringup
    from auv_sim.graph.bringup import GraphFailure, Supervisor, ros_parameters
    from auv_sim.sil.scenario import load_scenario
    real_command, started = bringup._command, []
    monkeypatch.setattr(bringup, "_command", lambda name: "/nonexistent/mpc_node" if name == "mpc_node"
                        else real_command(name))
    real_popen = subprocess.Popen

    def recording_popen(*args, **kwargs):
        process = real_popen(*args, **kwargs)
        started.append(process)
        return process
    monkeypatch.setattr(bringup.subprocess, "Popen", recording_popen)
    with pytest.raises(GraphFailure, match="cannot start mpc_node"):
        Supervisor(ros_parameters(load_scenario("paper")), domain_id, tmp_path)
    assert len(started) == 2                                     # the plant and guidance were running
    assert all(process.poll() is not None for process in started)
    assert not any(alive(process.pid) for process in started)
