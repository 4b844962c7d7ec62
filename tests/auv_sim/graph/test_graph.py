"""The ROS 2 graph, nodes spun in-process: lockstep equals the plain loop; faults are survived."""

import json
import math
import os
import signal
import subprocess
import sys

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseStamped, WrenchStamped
from nav_msgs.msg import Odometry, Path
from rclpy.node import Node
from ros_messages import odometry_msg, reference_msg, wrench_msg

from auv_mpc.mpc_node import MpcNode
from auv_msgs_py.ros.conversions import path_msg
from auv_msgs_py.ros.qos import LATCHED_QOS, STREAM_QOS
from auv_msgs_py.ros.topics import DIAGNOSTICS, ODOM, REFERENCE, WAYPOINTS, WRENCH_CMD
from auv_sim.graph.bringup import Graph, run_graph
from auv_sim.graph.node_parameters import ros_parameters, write_parameter_file
from auv_sim.sil.metrics import metrics_from_log
from auv_sim.sil.scenario import load_scenario
from auv_sim.sil.simulation import simulate

TIMING_KEYS = {"solve_time_ms", "wall_time_s", "real_time_factor"}


def short_scenario(mission, **sections):
    overrides = {"guidance": {"mission_file": str(mission)}, "simulation": {"t_max_s": 120.0}}
    for name, values in sections.items():
        overrides.setdefault(name, {}).update(values)
    return load_scenario("paper", overrides)


def assert_same_run(plain, graph, dropped=False):
    """Same trajectory (every sample within 1e-9) and the same metrics but for timing; with
    `dropped`, the graph's faults may count refused messages (and only those)."""
    assert len(plain.eta) == len(graph.eta) and len(plain.tau) == len(graph.tau)
    np.testing.assert_allclose(np.array(graph.eta), np.array(plain.eta), rtol=0, atol=1e-9)
    np.testing.assert_allclose(np.array(graph.nu), np.array(plain.nu), rtol=0, atol=1e-9)
    np.testing.assert_allclose(np.array(graph.tau), np.array(plain.tau), rtol=0, atol=1e-9)
    plain_metrics, graph_metrics = metrics_from_log(plain), metrics_from_log(graph)
    if dropped:             # a second odometry publisher, and what it sent refused
        assert graph_metrics["faults"]["dropped_messages"]["count"] > 0
        assert graph_metrics["faults"]["foreign_publishers"]["count"] == 1
        for kind in ("dropped_messages", "foreign_publishers"):
            graph_metrics["faults"][kind] = plain_metrics["faults"][kind]
    for key in set(plain_metrics) - TIMING_KEYS:
        expected = plain_metrics[key]
        if isinstance(expected, float):
            assert graph_metrics[key] == pytest.approx(expected, rel=1e-9, abs=1e-12), key
        elif isinstance(expected, list):
            np.testing.assert_allclose(graph_metrics[key], expected, rtol=1e-9, err_msg=key)
        else:
            assert graph_metrics[key] == expected, key


def test_lockstep_graph_flies_the_plain_loops_trajectory(paper_scenario, paper_run, domain_id):
    graph_log, monitor = run_graph(paper_scenario, domain_id=domain_id)
    assert graph_log.complete and not monitor.faults
    assert_same_run(paper_run[0], graph_log)


def test_lockstep_graph_on_daqp_flies_the_plain_loops_trajectory(short_mission, domain_id):
    # The backend is a parameter like any other: the MPC node declares and reads it.
    scenario = short_scenario(short_mission, mpc={"solver": "daqp"})
    assert scenario.mpc.solver == "daqp"
    plain = simulate(scenario)
    graph_log, monitor = run_graph(scenario, domain_id=domain_id)
    assert plain.complete and graph_log.complete and not monitor.faults
    assert set(graph_log.status) == {"optimal"}
    assert_same_run(plain, graph_log)


@pytest.mark.parametrize("processes", [False, True])
def test_a_scalar_for_a_vector_reaches_the_nodes_as_the_plain_loop_reads_it(short_mission, domain_id, processes):
    # `--set mpc.d_bar=0` (the CLI's own example): the plain loop broadcasts it, and so must the nodes'
    # parameters; the graph raised a ROS type error (or a TypeError) for it before.
    scenario = load_scenario("paper", {"guidance": {"mission_file": str(short_mission)}, "input_bound": 2000,
                                       "mpc": {"d_bar": 0, "solver": "daqp"}, "simulation": {"t_max_s": 120.0}})
    assert ros_parameters(scenario)["mpc.d_bar"] == [0.0] * 6
    assert ros_parameters(scenario)["input_bound"] == [2000.0] * 6
    plain = simulate(scenario)
    graph_log, monitor = run_graph(scenario, processes=processes, domain_id=domain_id)
    assert plain.complete and graph_log.complete and not monitor.faults
    assert_same_run(plain, graph_log)


def test_lockstep_graph_with_the_observer_flies_the_plain_loops_trajectory(short_mission, domain_id):
    """The MPC node runs the observer (its state across samples in the node) on a plant with less
    damping and noisy velocity: the graph flies the plain loop's samples, and the estimate it
    publishes on /auv/disturbance_estimate is the plain loop's, sample for sample."""
    scenario = short_scenario(short_mission, mpc={"solver": "daqp"},
                              plant={"model_error": {"damping_scale": 0.8}},
                              sensors={"odometry": {"linear_velocity_noise_std_mps": [0.03] * 3,
                                                    "angular_velocity_noise_std_degps": [0.3] * 3}},
                              controller={"observer": {"enabled": True}})
    plain = simulate(scenario)
    graph_log, monitor = run_graph(scenario, domain_id=domain_id)
    assert plain.complete and graph_log.complete and not monitor.faults
    assert_same_run(plain, graph_log)
    assert len(plain.disturbance_estimate) == len(plain.tau)
    assert np.max(np.abs(np.array(plain.disturbance_estimate))) > 10.0
    np.testing.assert_allclose(np.array(graph_log.disturbance_estimate), np.array(plain.disturbance_estimate),
                               rtol=0, atol=1e-9)


class DiagnosticsListener(Node):
    """Keeps the newest key/values each node put on /diagnostics."""

    def __init__(self, context):
        super().__init__("diagnostics_listener", context=context)
        self.latest = {}
        self.create_subscription(DiagnosticArray, DIAGNOSTICS, self._on_array, STREAM_QOS)

    def _on_array(self, msg):
        for entry in msg.status:
            self.latest.setdefault(entry.name, {}).update({kv.key: kv.value for kv in entry.values})


class BadPublisher(Node):
    """Publishes one of each kind of unusable message, over and over."""

    def __init__(self, context):
        super().__init__("bad_publisher", context=context)
        odom = self.create_publisher(Odometry, ODOM, STREAM_QOS)
        reference = self.create_publisher(PoseStamped, REFERENCE, STREAM_QOS)
        wrench = self.create_publisher(WrenchStamped, WRENCH_CMD, STREAM_QOS)
        waypoints = self.create_publisher(Path, WAYPOINTS, LATCHED_QOS)
        nan_odom = odometry_msg(np.zeros(6), np.zeros(6), 0)
        nan_odom.pose.pose.position.x = math.nan
        zero_quaternion = odometry_msg(np.zeros(6), np.zeros(6), 0)
        orientation = zero_quaternion.pose.pose.orientation
        orientation.x = orientation.y = orientation.z = orientation.w = 0.0
        odom_frame = reference_msg(np.zeros(6), 0)
        odom_frame.header.frame_id = "odom"
        inf_reference = reference_msg(np.zeros(6), 0)
        inf_reference.pose.position.z = math.inf
        nan_wrench = wrench_msg(np.zeros(6), 0)
        nan_wrench.wrench.force.y = math.nan
        bad_path = path_msg([(1.0, 2.0, -3.0), (4.0, 5.0, -6.0)], 0)
        bad_path.poses[1].pose.position.x = math.inf
        self._sends = [(odom, nan_odom), (odom, zero_quaternion), (reference, odom_frame),
                       (reference, inf_reference), (wrench, nan_wrench), (waypoints, bad_path)]
        self.create_timer(0.05, self._publish)

    def _publish(self):
        for publisher, msg in self._sends:
            publisher.publish(msg)


def test_bad_messages_are_dropped_counted_and_change_nothing(short_mission, domain_id, capfd):
    scenario = short_scenario(short_mission)
    with Graph(scenario, domain_id=domain_id) as graph:
        listener = graph.attach(DiagnosticsListener(graph.context))
        graph.attach(BadPublisher(graph.context))
        assert graph.spin_until(lambda: graph.monitor.complete_stamp() is not None, 120.0)
        graph.spin_until(lambda: False, 1.5)          # let the 1 Hz diagnostics report the counts
        stop = graph.monitor.complete_stamp()
        graph.spin_until(lambda: graph.monitor.has_everything_up_to(stop), 5.0)
        log = graph.monitor.run_log(stop, scenario.sample_time, scenario.input_bound, 1.0)
        counts = dict(listener.latest)
    assert_same_run(simulate(scenario), log, dropped=True)
    by_topic = log.faults.as_dict()["dropped_messages"]["by_topic"]
    assert by_topic["/auv/odom"].keys() == {"pose.pose.position: not finite",
                                            "pose.pose.orientation: zero-norm quaternion"}
    assert by_topic["/auv/reference"].keys() == {"header.frame_id: unexpected frame", "pose.position: not finite"}
    assert by_topic["/auv/wrench_cmd"].keys() == {"wrench.force: not finite"}
    assert by_topic["/auv/waypoints"].keys() == {"poses[1].pose.position: not finite"}
    assert int(counts["/auv/guidance"]["dropped /auv/odom"]) > 0
    assert int(counts["/auv/guidance"]["dropped /auv/waypoints"]) > 0
    assert int(counts["/auv/mpc"]["dropped /auv/odom"]) > 0
    assert int(counts["/auv/mpc"]["dropped /auv/reference"]) > 0
    assert int(counts["/auv/plant"]["dropped /auv/wrench_cmd"]) > 0
    logs = capfd.readouterr().err
    for problem in ("pose.pose.position: not finite", "pose.pose.orientation: quaternion of zero norm",
                    "header.frame_id: expected 'map', got 'odom'", "pose.position: not finite",
                    "wrench.force: not finite", "poses[1].pose.position: not finite"):
        assert problem in logs, problem


def test_plant_survives_a_dead_mpc_and_the_loop_recovers(short_mission, domain_id):
    scenario = short_scenario(short_mission, sil={"command_timeout_s": 0.05, "resend_period_s": 0.02})
    with Graph(scenario, domain_id=domain_id) as graph:
        monitor = graph.monitor
        assert graph.spin_until(lambda: (monitor.latest_stamp or 0) >= 3e9, 60.0)
        graph.remove("/auv/mpc")
        died_at = monitor.latest_stamp

        def fallbacks():
            return [fault for fault in monitor.faults if fault[1] == "/auv/plant"]
        assert graph.spin_until(lambda: len(fallbacks()) >= 5, 30.0)
        assert all("no wrench" in message and "zero wrench" in message for _, _, message in fallbacks())
        fallback_stamps = [stamp for stamp, _, _ in fallbacks()]
        graph.spin_until(lambda: all(s in monitor.applied for s in fallback_stamps), 5.0)
        for stamp in fallback_stamps:
            np.testing.assert_array_equal(monitor.applied[stamp], 0.0)
        assert all(stamp >= died_at for stamp in fallback_stamps)

        graph.add(MpcNode, use_sim_time=True)
        restarted_at = monitor.latest_stamp
        assert graph.spin_until(lambda: len([s for s in monitor.solver if s > restarted_at]) >= 30, 60.0)
        assert graph.spin_until(lambda: monitor.complete_stamp() is not None, 120.0)
        late_faults = [fault for fault in fallbacks() if fault[0] > restarted_at + 1e9]
        assert not late_faults


class MissionPublisher(Node):
    """Publishes a replacement mission on /auv/waypoints once the run is under way."""

    def __init__(self, context, points):
        super().__init__("mission_publisher", context=context)
        self._publisher = self.create_publisher(Path, WAYPOINTS, LATCHED_QOS)
        self._points = points

    def send(self):
        self._publisher.publish(path_msg(self._points, 0))


def test_a_path_published_at_run_time_replaces_the_mission(short_mission, domain_id):
    scenario = short_scenario(short_mission)
    new_points = [(-6.0, 8.0, -5.0), (-10.0, 2.0, -5.0)]
    with Graph(scenario, domain_id=domain_id) as graph:
        monitor = graph.monitor
        sender = graph.attach(MissionPublisher(graph.context, new_points))
        assert graph.spin_until(lambda: (monitor.latest_stamp or 0) >= 2e9, 60.0)
        sender.send()
        assert graph.spin_until(lambda: monitor.complete_stamp() is not None, 120.0)
        final = monitor.progress[-1]
        np.testing.assert_array_equal(final.waypoints_enu, new_points)
        assert [index for index, _ in final.reached] == [0, 1]
        positions = np.array([eta[:3] for eta, _ in monitor.states.values()])
        first_ned = np.array([new_points[0][1], new_points[0][0], -new_points[0][2]])
        assert np.min(np.linalg.norm(positions - first_ned, axis=1)) <= scenario.guidance.sphere_of_acceptance


def test_separate_processes_complete_the_paper_mission(tmp_path, domain_id):
    out = tmp_path / "metrics.json"
    env = dict(os.environ, FASTDDS_BUILTIN_TRANSPORTS="SHM")
    done = subprocess.run([os.path.join(os.path.dirname(sys.executable), "auv-sil"), "run", "--processes",
                           "--domain-id", str(domain_id), "--json", str(out), "--bag", str(tmp_path / "bag")],
                          capture_output=True, text=True, env=env, timeout=600)
    assert done.returncode == 0, done.stdout + done.stderr
    metrics = json.loads(out.read_text())
    assert metrics["waypoints_reached"] == metrics["waypoints_total"] == 4
    assert max(metrics["tau_max_abs"]) <= 2000.0
    # Recorded from the separate processes too, and reported from the bag alike.
    assert json.loads((tmp_path / "bag" / "metrics.json").read_text()) == metrics


def test_free_running_graph_flies_the_mission(short_mission, domain_id):
    # The plant on a wall timer (10x real time), the MPC on the newest reference of an age it accepts.
    scenario = short_scenario(short_mission, sil={"lockstep": False, "real_time_factor": 10.0,
                                                  "max_reference_age_s": 0.25})
    with Graph(scenario, domain_id=domain_id) as graph:
        monitor = graph.monitor
        assert graph.spin_until(lambda: monitor.complete_stamp() is not None, 120.0)
        stop = monitor.complete_stamp()
        graph.spin_until(lambda: monitor.has_everything_up_to(stop), 5.0)
        log = monitor.run_log(stop, scenario.sample_time, scenario.input_bound, 1.0)
    assert log.complete and len(log.reached) == 2
    solved = sum(1 for stamp in monitor.applied if stamp in monitor.solver)
    assert solved >= 0.9 * len(log.tau)          # nearly every sample ran on an MPC answer


def test_the_plant_integrates_no_further_than_the_missions_end(short_mission, domain_id):
    """The graph ends where the plain loop ends: the last state the plant publishes is the one guidance
    answered with a complete mission, however long the launcher takes to notice (as processes: in one
    process the launcher's spin is the plant's too)."""
    scenario = short_scenario(short_mission)
    plain = simulate(scenario)
    graph_log, monitor = run_graph(scenario, processes=True, domain_id=domain_id)
    assert graph_log.complete and plain.complete
    assert_same_run(plain, graph_log)
    assert max(monitor.states) == graph_log.stop_ns == round(plain.time[-1] * 1e9)


def test_the_plant_integrates_no_further_than_t_max(short_mission, domain_id):
    scenario = short_scenario(short_mission, simulation={"t_max_s": 3.0})
    graph_log, monitor = run_graph(scenario, processes=True, domain_id=domain_id)
    assert not graph_log.complete
    assert max(monitor.states) == graph_log.stop_ns == 3_000_000_000
    assert len(graph_log.tau) == 30 == len(simulate(scenario).tau)


def test_with_exit_at_end_the_plant_process_ends_at_t_max(tmp_path, short_mission, domain_id):
    """`sil.exit_at_end` (what sil.launch.py sets): the plant's process ends by itself, status 0, at the run's
    end, after its readers have its last state; guidance and the MPC keep running until stopped."""
    scenario = short_scenario(short_mission, simulation={"t_max_s": 2.0}, sil={"exit_at_end": True})
    parameters = tmp_path / "parameters.yaml"
    write_parameter_file(ros_parameters(scenario), parameters)
    env = dict(os.environ, FASTDDS_BUILTIN_TRANSPORTS="SHM", ROS_DOMAIN_ID=str(domain_id))
    bin_dir = os.path.dirname(sys.executable)
    nodes = {name: subprocess.Popen([os.path.join(bin_dir, name), "--ros-args", "--params-file", str(parameters)],
                                    env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
             for name in ("plant_node", "guidance_node", "mpc_node")}
    try:
        plant_output, _ = nodes["plant_node"].communicate(timeout=120)
        assert nodes["plant_node"].returncode == 0, plant_output
        assert "t_max = 2.00 s reached: the plant stops" in plant_output
        assert all(nodes[name].poll() is None for name in ("guidance_node", "mpc_node"))
    finally:
        for process in nodes.values():
            if process.poll() is None:
                process.send_signal(signal.SIGINT)
        for process in nodes.values():
            try:
                process.communicate(timeout=30)
            except subprocess.TimeoutExpired:
                process.kill()
                process.communicate()
