"""The vehicle in a namespace of its own: the graph under /fleet/auv2 flies the default graph's trajectory, its
topics and nodes are all in that namespace (the global ones outside it), and its bag reports as the live run."""

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from rclpy.node import Node

from auv_msgs_py.ros.topics import (
    CLOCK,
    DIAGNOSTICS,
    TOPIC_TYPES,
    TRANSFORM_TOPICS,
    VEHICLE_NAMESPACE,
    check_namespace,
    in_namespace,
    relative,
)
from auv_sim.graph.bringup import Graph, run_graph
from auv_sim.graph.run_bag import finish_run_bag, open_run_bag
from auv_sim.recording.bag import read_metadata
from auv_sim.recording.report import make_report
from auv_sim.sil.metrics import metrics_from_log
from auv_sim.sil.scenario import load_scenario

NAMESPACE = "/fleet/auv2"
GLOBAL_TOPICS = {CLOCK, DIAGNOSTICS, *TRANSFORM_TOPICS}
TIMING_KEYS = {"solve_time_ms", "wall_time_s", "real_time_factor"}


def test_a_vehicle_topic_moves_with_the_namespace_and_a_global_one_stays():
    for topic in TOPIC_TYPES:
        moved = in_namespace(topic, NAMESPACE)
        if topic in GLOBAL_TOPICS:
            assert moved == topic and relative(topic) == topic
        else:
            # The default namespace's name is the relative name under /auv, the moved one under NAMESPACE.
            assert topic == f"{VEHICLE_NAMESPACE}/{relative(topic)}" and moved == f"{NAMESPACE}/{relative(topic)}"
    for bad in ("auv2", "/auv2/", "/2auv", "/a-b", "//auv", "/äuv"):
        with pytest.raises(ValueError, match="namespace"):
            check_namespace(bad)


def short_scenario(mission):
    return load_scenario("paper", {"guidance": {"mission_file": str(mission)}, "simulation": {"t_max_s": 120.0}})


def _graph_names(graph, namespace):
    """(topics, nodes) the graph's own participants have on the domain: what `ros2 topic list` and `ros2 node
    list` would show of it."""
    probe = Node("namespace_probe", context=graph.context)
    graph.executor.add_node(probe)
    try:
        graph.spin_until(lambda: any(name == "plant" for name, _ in probe.get_node_names_and_namespaces()), 30)
        topics = {name for name, _ in probe.get_topic_names_and_types()}
        nodes = {(ns, name) for name, ns in probe.get_node_names_and_namespaces()}
    finally:
        graph.executor.remove_node(probe)
        probe.destroy_node()
    return topics, nodes


@pytest.mark.parametrize("processes", [False, True])
def test_the_graph_in_a_namespace_flies_the_default_graphs_trajectory(short_mission, domain_ids, tmp_path,
                                                                      processes):
    """In-process, and as processes started with `-r __ns:=`: every state, command and metric the same (the
    lockstep chain is the same in any namespace); the bag holds the vehicle's topics under the namespace only,
    and the report made from it equals the live run's metrics."""
    scenario = short_scenario(short_mission)
    default, _ = run_graph(scenario, processes=processes, domain_id=next(domain_ids))
    bag = open_run_bag(tmp_path / "bag", scenario, NAMESPACE)
    moved, monitor = run_graph(scenario, processes=processes, domain_id=next(domain_ids), bag=bag,
                               namespace=NAMESPACE)
    finish_run_bag(bag, log=moved)
    assert default.complete and moved.complete and not monitor.faults
    for series in ("eta", "nu", "tau"):
        np.testing.assert_array_equal(np.array(getattr(moved, series)), np.array(getattr(default, series)))
    live = metrics_from_log(moved)
    expected = metrics_from_log(default)
    assert {k: v for k, v in live.items() if k not in TIMING_KEYS | {"environment"}} == \
        {k: v for k, v in expected.items() if k not in TIMING_KEYS | {"environment"}}

    assert read_metadata(tmp_path / "bag")["custom_data"]["namespace"] == NAMESPACE
    recorded = {topic["topic_metadata"]["name"]: topic["message_count"]
                for topic in read_metadata(tmp_path / "bag")["topics_with_message_count"]}
    assert not [name for name in recorded if name.startswith(VEHICLE_NAMESPACE + "/")]
    assert recorded[in_namespace("/auv/odom", NAMESPACE)] > 0 and recorded["/tf"] > 0
    assert all(name in GLOBAL_TOPICS or name.startswith(NAMESPACE + "/") or name == "/parameter_events"
               for name in recorded), sorted(recorded)
    report = make_report(tmp_path / "bag")
    for key in ("mission_complete", "waypoints_reached", "time_to_destination_s", "cross_track_max_m", "faults"):
        assert report[key] == live[key], key


def test_every_node_and_topic_of_a_namespaced_graph_is_in_its_namespace(short_mission, domain_id):
    """As `ros2 node list` and `ros2 topic list` see the graph: the vehicle's nodes are NAMESPACE/plant, ...;
    no topic of the vehicle's is left under the default namespace."""
    with Graph(short_scenario(short_mission), domain_id=domain_id, namespace=NAMESPACE) as graph:
        topics, nodes = _graph_names(graph, NAMESPACE)
    assert {(NAMESPACE, "plant"), (NAMESPACE, "guidance"), (NAMESPACE, "mpc")} <= nodes
    assert not [node for node in nodes if node[0] == VEHICLE_NAMESPACE]
    vehicle_topics = {t for t in topics if t not in GLOBAL_TOPICS and t != "/parameter_events"
                      and not t.startswith("/rosout")}
    assert vehicle_topics and all(t.startswith(NAMESPACE + "/") for t in vehicle_topics), sorted(vehicle_topics)


def test_a_bad_namespace_is_refused_before_ros_starts(tmp_path):
    done = subprocess.run([str(Path(sys.executable).with_name("auv-sil")), "run", "--namespace", "/auv-2",
                           "--no-record"], env=dict(os.environ, FASTDDS_BUILTIN_TRANSPORTS="SHM"),
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 2, done.stderr
    assert "--namespace" in done.stderr and "'/auv-2'" in done.stderr and "Traceback" not in done.stderr
