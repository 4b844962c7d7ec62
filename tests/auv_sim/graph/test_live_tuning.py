"""Tuning while it flies, through the ROS graph: a set on the MPC's parameter services is taken at
one sample, recorded (the outcome, /parameter_events in the bag), and flies exactly what the same
change scheduled at that sample flies in the plain loop; a refused set changes nothing."""

from pathlib import Path

import numpy as np
import pytest
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient
from rosbags.highlevel import AnyReader

from auv_msgs_py.ros.node_support import StopRequest
from auv_sim.graph.bringup import Graph, run_graph
from auv_sim.graph.flight import fly_to_the_end
from auv_sim.graph.run_bag import finish_run_bag, open_run_bag
from auv_sim.recording.report import load_run
from auv_sim.sil.scenario import load_scenario
from auv_sim.sil.simulation import simulate

NEW_Q = [20.0, 20.0, 20.0, 1.0, 1.0, 1.0]
SET_AFTER_NS = 3_000_000_000


def scenario_of(mission, **simulation):
    return load_scenario("paper", {"guidance": {"mission_file": str(mission)},
                                   "simulation": {"t_max_s": 60.0, **simulation}})


def fly_setting(scenario, domain_id, parameters, bag=None):
    """Fly the scenario through the in-process graph, setting `parameters` on the MPC (atomically)
    once the loop is past SET_AFTER_NS; (the node's answer, the RunLog)."""
    with Graph(scenario, domain_id=domain_id, bag=bag) as graph:
        client_node = graph.attach(_client_node(graph))
        client = AsyncParameterClient(client_node, "/auv/mpc")
        assert graph.spin_until(lambda: client.services_are_ready(), 30.0), "no parameter services on /mpc"
        assert graph.spin_until(lambda: (graph.monitor.latest_stamp or 0) >= SET_AFTER_NS, 60.0)
        future = client.set_parameters_atomically(parameters)
        assert graph.spin_until(future.done, 30.0), "no answer from /mpc"
        log = fly_to_the_end(graph, None, None)
        if bag is not None:
            finish_run_bag(bag, log)
    return future.result().result, log


def _client_node(graph):
    import rclpy
    return rclpy.create_node("tuner", context=graph.context)


def test_a_live_change_is_taken_at_one_sample_recorded_and_flies_as_the_same_change_scheduled(
        tmp_path, short_mission, domain_id):
    scenario = scenario_of(short_mission)
    bag = open_run_bag(tmp_path / "bag", scenario)
    answer, live = fly_setting(scenario, domain_id, [Parameter("mpc.q", value=NEW_Q)], bag)
    assert answer.successful, answer.reason
    assert len(live.parameter_changes) == 1
    change = live.parameter_changes[0]
    assert (change.node, change.name, change.new) == ("mpc", "mpc.q", NEW_Q)
    assert change.old == scenario.parameters["mpc"]["q"]
    assert change.time_s >= SET_AFTER_NS / 1e9

    # The same change, scheduled at the sample the live one took effect at, in the plain loop.
    scheduled = simulate(scenario_of(short_mission, parameter_schedule=[
        {"t_s": change.time_s, "set": {"mpc.q": NEW_Q}}]))
    assert scheduled.parameter_changes == live.parameter_changes
    assert len(scheduled.eta) == len(live.eta)
    np.testing.assert_allclose(np.array(live.eta), np.array(scheduled.eta), rtol=0, atol=1e-9)
    np.testing.assert_allclose(np.array(live.tau), np.array(scheduled.tau), rtol=0, atol=1e-9)
    # ... and the change is the MPC's behaviour from that sample on: the unchanged run parts there.
    unchanged = simulate(scenario)
    k = int(round(change.time_s / scenario.sample_time))
    np.testing.assert_array_equal(np.array(unchanged.tau[:k]), np.array(scheduled.tau[:k]))
    assert np.max(np.abs(np.array(unchanged.tau[k]) - np.array(scheduled.tau[k]))) > 1.0      # [N]

    # The bag: the report lists the change as the live run did, and rclpy's /parameter_events holds it.
    recorded, _ = load_run(tmp_path / "bag")
    assert recorded.parameter_changes == live.parameter_changes
    with AnyReader([tmp_path / "bag"]) as reader:
        connections = [c for c in reader.connections if c.topic == "/parameter_events"]
        events = [reader.deserialize(raw, c.msgtype) for c, _, raw in reader.messages(connections=connections)]
    changed = [(event.node, p.name, list(p.value.double_array_value)) for event in events
               for p in event.changed_parameters]
    assert ("/auv/mpc", "mpc.q", NEW_Q) in changed


@pytest.mark.parametrize("parameters, words", [
    ([Parameter("mpc.r", value=[0.0] * 6)], "mpc.r: expected a list of 6 numbers"),
    ([Parameter("mpc.q", value=NEW_Q), Parameter("mpc.control_horizon", value=40)],
     "mpc.control_horizon: expected 1 <= Nu <= N"),
    ([Parameter("vehicle.length_m", value=4.0)], "read-only"),
    ([Parameter("use_sim_time", value=False)], "use_sim_time: read-only while the run flies"),
])
def test_a_refused_set_says_why_and_the_run_is_the_one_without_it(short_mission, domain_id, parameters, words):
    scenario = scenario_of(short_mission)
    answer, live = fly_setting(scenario, domain_id, parameters)
    assert not answer.successful and words in answer.reason
    assert live.parameter_changes == []
    plain = simulate(scenario)
    assert len(plain.eta) == len(live.eta)
    np.testing.assert_allclose(np.array(live.eta), np.array(plain.eta), rtol=0, atol=1e-9)
    np.testing.assert_allclose(np.array(live.tau), np.array(plain.tau), rtol=0, atol=1e-9)


@pytest.mark.parametrize("processes", [False, True])
def test_a_scheduled_change_flies_in_the_graph_as_in_the_plain_loop(short_mission, domain_id, processes):
    # Node processes get the schedule as the JSON text of a string parameter, from the launcher's file.
    scenario = scenario_of(short_mission, parameter_schedule=[
        {"t_s": 4.0, "set": {"mpc.q": NEW_Q, "guidance.circle_of_acceptance_m": 1.5}},
        {"t_s": 9.0, "set": {"mpc.horizon": 14, "mpc.control_horizon": 3}}])
    graph, _ = run_graph(scenario, processes=processes, domain_id=domain_id)
    plain = simulate(scenario)
    assert graph.parameter_changes == plain.parameter_changes
    assert [(c.time_s, c.name) for c in plain.parameter_changes] == [
        (4.0, "guidance.circle_of_acceptance_m"), (4.0, "mpc.q"), (9.0, "mpc.horizon"), (9.0, "mpc.control_horizon")]
    assert len(graph.eta) == len(plain.eta)
    np.testing.assert_allclose(np.array(graph.eta), np.array(plain.eta), rtol=0, atol=1e-9)


def test_a_scheduled_change_is_set_on_the_nodes_parameters_and_announced(tmp_path, short_mission, domain_id):
    scenario = scenario_of(short_mission, parameter_schedule=[
        {"t_s": 2.0, "set": {"mpc.q": NEW_Q, "guidance.circle_of_acceptance_m": 1.5}}])
    bag = open_run_bag(tmp_path / "bag", scenario)
    with Graph(scenario, domain_id=domain_id, bag=bag) as graph:
        log = fly_to_the_end(graph, None, None)
        finish_run_bag(bag, log)
        assert list(graph.nodes["/auv/mpc"].get_parameter("mpc.q").value) == NEW_Q
        assert graph.nodes["/auv/guidance"].get_parameter("guidance.circle_of_acceptance_m").value == 1.5
    with AnyReader([tmp_path / "bag"]) as reader:
        connections = [c for c in reader.connections if c.topic == "/parameter_events"]
        events = [reader.deserialize(raw, c.msgtype) for c, _, raw in reader.messages(connections=connections)]
    changed = {(event.node, p.name) for event in events for p in event.changed_parameters}
    assert {("/auv/mpc", "mpc.q"), ("/auv/guidance", "guidance.circle_of_acceptance_m")} <= changed


def test_a_respawned_mpc_flies_on_with_the_values_it_was_tuned_to(tmp_path, domain_id):
    far = tmp_path / "far.yaml"         # one waypoint 1 km away: the loop flies on however long this takes
    far.write_text("frame_id: map\nwaypoints:\n  - {name: FAR, x: 1000.0, y: 0.0, z: -3.0}\n")
    scenario = load_scenario("paper", {"guidance": {"mission_file": str(far)}, "simulation": {"t_max_s": 3000.0}})
    with Graph(scenario, processes=True, domain_id=domain_id) as graph:
        client_node = graph.attach(_client_node(graph))
        client = AsyncParameterClient(client_node, "/auv/mpc")
        assert graph.spin_until(lambda: client.services_are_ready(), 60.0), "no parameter services on /mpc"
        assert graph.spin_until(lambda: (graph.monitor.latest_stamp or 0) >= SET_AFTER_NS, 120.0)
        future = client.set_parameters_atomically([Parameter("mpc.q", value=NEW_Q)])
        assert graph.spin_until(future.done, 30.0) and future.result().result.successful
        kept = Path(graph._workdir.name) / "mpc_node-tuning.json"
        assert graph.spin_until(kept.exists, 60.0), "the MPC kept no tuning file"
        graph.supervisor.processes["mpc_node"].kill()
        killed_at = graph.newest.refresh().stamp
        # The respawned node flies (the loop is 2 s of sim time on): it took its predecessor's values
        # at its first sample, which may be the very sample the first one took them at.
        def resumed():
            return ("flies on with the values of" in graph.supervisor.log_tail("mpc_node", 40)
                    and (graph.newest.refresh().stamp or 0) > killed_at + 2_000_000_000)
        log_tail = graph.supervisor.log_tail
        assert graph.spin_until(resumed, 240.0), "no resumed MPC; its log:\n" + log_tail("mpc_node", 40)
        for _ in range(6):                          # the respawned node's services, once discovery has them
            ask = client.get_parameters(["mpc.q"])
            if graph.spin_until(ask.done, 10.0):
                break
        assert ask.done(), "the respawned MPC's parameter services never answered"
        stop = StopRequest(signals=())
        stop.requested = True           # the run ends here: its log to this sample
        log = fly_to_the_end(graph, None, stop)
    assert list(ask.result().values[0].double_array_value) == NEW_Q
    assert log.faults.count("node_restarts") == 1
    assert [(c.node, c.name, c.new) for c in log.parameter_changes] == [("mpc", "mpc.q", NEW_Q)]   # once
