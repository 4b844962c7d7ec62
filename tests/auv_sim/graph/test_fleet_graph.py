"""Several vehicles in one lockstep graph and one bag, on one shared clock (auv_sim.graph.shared_clock): each flies
the trajectory it flies alone, bit for bit, to its own end; the bag tells them apart by namespace."""

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rosgraph_msgs.msg import Clock

from auv_msgs_py.core.clock import LAST_TIME_NS
from auv_msgs_py.ros.qos import SHARED_CLOCK_QOS, WRITER_QOS
from auv_msgs_py.ros.topics import CLOCK, DIAGNOSTICS, ODOM, VEHICLE_CLOCK, in_namespace
from auv_msgs_py.ros.wire import clock_data, diagnostic_array_data, read_stamp, read_transforms
from auv_sim.cli.statuses import EXIT_COMPLETE, EXIT_FAULTS, EXIT_INCOMPLETE, EXIT_SIGNAL_BASE, worst_status
from auv_sim.graph.bringup import run_fleet, run_graph
from auv_sim.graph.run_bag import finish_run_bag, open_fleet_bag
from auv_sim.graph.shared_clock import SharedClock
from auv_sim.recording.bag import bag_file, read_messages, read_metadata
from auv_sim.recording.report import make_report
from auv_sim.recording.run_assembler import RunAssembler
from auv_sim.sil.metrics import metrics_from_log
from auv_sim.sil.scenario import load_scenario

TIMING_KEYS = {"solve_time_ms", "wall_time_s", "real_time_factor", "environment"}
AUV_SIL = str(Path(sys.executable).with_name("auv-sil"))


def _clock_after(announcements, namespaces, domain_id):
    """The /clock values a SharedClock of `namespaces` publishes when the plants' announcements
    [(namespace, stamp ns)] come in, in order (each one's /clock, or None for none)."""
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=domain_id)
    executor = SingleThreadedExecutor(context=context)
    clock = SharedClock(namespaces, context=context)
    plants = Node("plants", context=context)
    heard = []
    plants.create_subscription(Clock, CLOCK, lambda data: heard.append(read_stamp(data)), SHARED_CLOCK_QOS, raw=True)
    writers = {ns: plants.create_publisher(Clock, in_namespace(VEHICLE_CLOCK, ns), WRITER_QOS[VEHICLE_CLOCK])
               for ns in namespaces}
    for node in (clock, plants):
        executor.add_node(node)
    try:
        for _ in range(200):        # until each writer and /clock's reader have matched
            executor.spin_once(timeout_sec=0.02)
            if all(w.get_subscription_count() for w in writers.values()) and clock._clock.get_subscription_count():
                break
        answers = []
        for namespace, stamp in announcements:
            before = len(heard)
            writers[namespace].publish(clock_data(stamp))
            for _ in range(25):
                executor.spin_once(timeout_sec=0.02)
            answers.append(heard[-1] if len(heard) > before else None)
        return answers
    finally:
        executor.shutdown()
        for node in (clock, plants):
            node.destroy_node()
        rclpy.try_shutdown(context=context)


def test_the_shared_clock_is_the_earliest_sample_held_once_every_vehicle_has_announced(domain_id):
    ms = 1_000_000
    answers = _clock_after([("/a", 0), ("/b", 0), ("/a", 100 * ms), ("/a", 100 * ms), ("/b", 100 * ms),
                            ("/b", 100 * ms), ("/b", LAST_TIME_NS), ("/a", 200 * ms), ("/a", LAST_TIME_NS)],
                           ["/a", "/b"], domain_id)
    assert answers == [None,            # /b has not announced t_0: nobody flies yet
                       0,               # both at t_0
                       None,            # /a holds its next sample: /b is still at t_0
                       None,            # /a again: still held back by /b (not answered: it is ahead of /clock)
                       100 * ms,        # both at 0.1 s
                       100 * ms,        # /b again at /clock: answered, for a plant that may have missed it
                       None,            # /b's run ended: the clock waits for /a only, which is where it was
                       200 * ms,        # /a alone
                       None]            # every run ended: /clock stays where the last one ended


def two_vehicles(short_mission):
    """Two vehicles, each its own mission and wave seed: the short mission, and the paper's cut at 30 s."""
    return [("/auv1", load_scenario("paper", {"guidance": {"mission_file": str(short_mission)},
                                              "simulation": {"t_max_s": 120.0}})),
            ("/auv2", load_scenario("paper", {"waves": {"seed": 5}, "simulation": {"t_max_s": 30.0}}))]


def test_two_vehicles_in_one_graph_each_fly_their_lone_runs_trajectory_into_one_bag(short_mission, tmp_path,
                                                                                     domain_ids):
    vehicles = two_vehicles(short_mission)
    bag = open_fleet_bag(tmp_path / "fleet", vehicles)
    fleet = run_fleet(vehicles, domain_id=next(domain_ids), bag=bag)
    for (namespace, _), (log, _) in zip(vehicles, fleet):
        finish_run_bag(bag, log=log, namespace=namespace)
    alone = [run_graph(scenario, domain_id=next(domain_ids))[0] for _, scenario in vehicles]
    # The first completes its mission, the second is cut at its own t_max: each ended where it ends alone.
    assert [log.complete for log, _ in fleet] == [True, False] == [log.complete for log in alone]
    for (log, monitor), lone in zip(fleet, alone):
        assert not monitor.faults and log.stop_ns == lone.stop_ns
        for series in ("eta", "nu", "tau"):
            np.testing.assert_array_equal(np.array(getattr(log, series)), np.array(getattr(lone, series)))
        # Each vehicle's solver records are its own MPC's, not the other's (/diagnostics is global).
        assert log.iterations == lone.iterations and log.status == lone.status
        own, expected = metrics_from_log(log), metrics_from_log(lone)
        assert {k: v for k, v in own.items() if k not in TIMING_KEYS} == \
            {k: v for k, v in expected.items() if k not in TIMING_KEYS}

    # One bag: each vehicle's topics in its namespace, one /clock that never goes back, each vehicle's own frames.
    messages, _ = read_messages(bag_file(tmp_path / "fleet"))
    clock = [read_stamp(m.data) for m in messages if m.topic == CLOCK]
    assert clock and all(b >= a for a, b in zip(clock, clock[1:])) and clock[-1] == max(log.stop_ns for log, _ in fleet)
    odometry = {ns: [(read_stamp(m.data), m.log_time) for m in messages if m.topic == in_namespace(ODOM, ns)]
                for ns, _ in vehicles}
    for (namespace, _), (log, _) in zip(vehicles, fleet):
        assert max(stamp for stamp, _ in odometry[namespace]) == log.stop_ns
        # The barrier: a sample is published only once /clock has reached it (the recorder logs at /clock).
        assert all(logged >= stamp for stamp, logged in odometry[namespace])
    frames = {(t.parent, t.child) for m in messages if m.topic in ("/tf", "/tf_static")
              for t in read_transforms(m.data)}
    assert frames == {("map", "auv1/odom"), ("auv1/odom", "auv1/base_link"),
                      ("map", "auv2/odom"), ("auv2/odom", "auv2/base_link")}
    # The report of each vehicle, from the bag alone, is its live run's.
    reports = make_report(tmp_path / "fleet")
    assert list(reports) == ["/auv1", "/auv2"]
    for (namespace, _), (log, _) in zip(vehicles, fleet):
        live = metrics_from_log(log)
        for key in ("mission_complete", "waypoints_reached", "time_to_destination_s", "cross_track_max_m", "faults"):
            assert reports[namespace][key] == live[key], (namespace, key)
        assert (tmp_path / "fleet" / namespace.strip("/") / "report.md").is_file()
    assert json.loads(read_metadata(tmp_path / "fleet")["custom_data"]["vehicles"]) == ["/auv1", "/auv2"]


def test_the_command_line_flies_two_vehicles_with_their_own_settings(short_mission, tmp_path, domain_id):
    """`auv-sil run --vehicles 2 --vehicle-set 2:...`: vehicle 2's seed is the first's + 1, its own settings on top;
    each one's outcome, a report each, and the worst of their exit statuses."""
    done = subprocess.run([AUV_SIL, "run", "--vehicles", "2", "--t-max", "30", "--seed", "3",
                           "--vehicle-set", f"2:guidance.mission_file={short_mission}", "--domain-id", str(domain_id),
                           "--bag", str(tmp_path / "fleet"), "--json", str(tmp_path / "fleet.json")],
                          env=dict(os.environ, FASTDDS_BUILTIN_TRANSPORTS="SHM"), capture_output=True, text=True,
                          timeout=600)
    assert done.returncode == 1, done.stderr        # vehicle 1 is cut at 30 s: incomplete; vehicle 2 completes
    assert "/auv1 (paper, seed 3): MISSION NOT COMPLETE" in done.stdout
    assert "/auv2 (paper, seed 4): mission complete" in done.stdout
    outcome = json.loads((tmp_path / "fleet.json").read_text())
    assert [outcome[ns]["mission_complete"] for ns in ("/auv1", "/auv2")] == [False, True]
    assert all((tmp_path / "fleet" / name / "metrics.json").is_file() for name in ("auv1", "auv2"))


def test_a_vehicles_log_takes_its_own_nodes_diagnostics_and_the_launchers_not_another_vehicles():
    """/diagnostics is global: another vehicle's fault must not end this one's run or count in its faults."""
    def fault_from(node, stamp):
        return diagnostic_array_data(stamp, [(b"\x02", node, "plant diverged", "auv", {"fault": "plant_diverged"})])

    run = RunAssembler("/auv1")
    run.add(DIAGNOSTICS, fault_from("/auv2/plant", 1_000_000_000))
    assert run.diverged_stamp() is None and not run.faults
    run.add(DIAGNOSTICS, fault_from("/auv1/plant", 2_000_000_000))
    run.add(DIAGNOSTICS, fault_from("/recorder", 3_000_000_000))      # the launcher's, every vehicle's
    assert run.diverged_stamp() == 2_000_000_000 and [f[1] for f in run.faults] == ["/auv1/plant", "/recorder"]


def test_the_worst_exit_status_is_the_most_severe_not_the_largest():
    assert worst_status([EXIT_COMPLETE, EXIT_FAULTS]) == EXIT_FAULTS
    assert worst_status([EXIT_FAULTS, EXIT_INCOMPLETE]) == EXIT_INCOMPLETE      # 1 is worse than 3
    assert worst_status([EXIT_INCOMPLETE, EXIT_SIGNAL_BASE + 2]) == EXIT_SIGNAL_BASE + 2


@pytest.mark.parametrize("arguments, named", [
    (["--vehicles", "2", "--processes"], "--processes: several vehicles"),
    (["--vehicles", "2", "--vehicle-set", "3:waves.seed=4"], "--vehicle-set '3:waves.seed=4'"),
    (["--vehicle-set", "2:waves.seed=4"], "--vehicle-set: needs --vehicles 2 or more"),
    (["--vehicles", "2", "--vehicle-set", "2:waves.seed=-4"], "vehicle 2: paper: waves.seed"),
    (["--vehicles", "0"], "--vehicles: expected 1..16"),
    (["--vehicles", "2", "--set", "sil.lockstep=false"], "vehicle 1: sil.lockstep: false"),
    (["--vehicles", "2", "--namespace", "/"], "--namespace /: vehicle 1's namespace '1'"),
    (["--vehicles", "2", "--vehicle-set", "2:nokey"], "--vehicle-set '2:nokey'"),
])
def test_a_bad_fleet_is_refused_before_ros_starts_naming_the_option(arguments, named):
    done = subprocess.run([AUV_SIL, "run", "--no-record", *arguments], capture_output=True, text=True, timeout=120,
                          env=dict(os.environ, FASTDDS_BUILTIN_TRANSPORTS="SHM"))
    assert done.returncode == 2 and named in done.stderr and "Traceback" not in done.stderr, done.stderr
