"""The navigation filter in the lockstep graph (`navigation.enabled` under `auv-sil run`): the plant hands
each sample's measurements over with a list of them, the navigation node fuses exactly those and says
which estimate serves the sample, the MPC node predicts it to the sample (latency-aware control) and
guidance plans from that state. The graph flies the plain loop's trajectory bit for bit, in one
process and as processes, and a respawned navigation node gives the same estimates, rebuilt from the
plant's history or resumed from its checkpoint."""

import os
import signal

import numpy as np
import pytest
from rosbags.highlevel import AnyReader

from auv_msgs_py.core.clock import sample_ns
from auv_msgs_py.core.params import nest
from auv_msgs_py.ros.topics import CONTROL_ODOM, NAVIGATION_EPOCH, NAVIGATION_ODOM, SENSOR_HANDOVER
from auv_sim.graph.bringup import Graph, run_graph
from auv_sim.graph.flight import fly_to_the_end
from auv_sim.graph.run_bag import finish_run_bag, open_run_bag
from auv_sim.sil.metrics import failure_reason
from auv_sim.sil.scenario import load_scenario
from auv_sim.sil.simulation import simulate

SAMPLE_TIME = 0.1
# The navigation box's kind of vehicle: every navigation sensor on, the IMU 0.15 s late (so the estimate
# each sample gets is 2 samples old), the DVL and USBL late as their defaults make them.
NAVIGATION = {"mpc.solver": "daqp", "vehicle.inertia_about": "center_of_gravity", "navigation.enabled": True,
              "controller.observer.enabled": True, "sensors.imu.enabled": True, "sensors.dvl.enabled": True,
              "sensors.depth.enabled": True, "sensors.usbl.enabled": True, "sensors.imu.delay_s": 0.15}


def navigation_scenario(t_max, latency=True):
    return load_scenario("tuned", nest({**NAVIGATION, "controller.latency.enabled": latency,
                                        "simulation.t_max_s": t_max}))


def assert_same_flight(graph_log, plain_log):
    for name in ("eta", "nu", "tau", "reference"):
        flown, expected = np.asarray(getattr(graph_log, name)), np.asarray(getattr(plain_log, name))
        assert flown.shape == expected.shape and np.array_equal(flown, expected), name


@pytest.mark.parametrize("latency", [True, False], ids=["latency-aware", "as-if-present"])
def test_the_lockstep_graph_flies_the_plain_loops_navigation_bit_for_bit(tmp_path, domain_id, latency):
    scenario = navigation_scenario(12.0, latency)
    plain = simulate(scenario)
    bag = open_run_bag(tmp_path / "navigation", scenario)
    log, _ = run_graph(scenario, domain_id=domain_id, bag=bag)
    finish_run_bag(bag, log, failure_reason(log, scenario.mission))
    assert log.fault is None and len(log.eta) == 121
    assert_same_flight(log, plain)

    # The chain as recorded: one handover, one epoch and one planned state per sample; each epoch names
    # the estimate the plain loop's controllers got at that sample (2 samples old once the IMU's samples
    # arrive), and each estimate is published once, stamped with its own time.
    taken_at = [row[0] for row in plain.navigation]
    assert taken_at[30:] == list(range(28, 119))
    with AnyReader([bag.directory]) as reader:
        topics = {c.topic: c for c in reader.connections}
        assert topics[NAVIGATION_EPOCH].msgtype == "sensor_msgs/msg/TimeReference"
        assert topics[SENSOR_HANDOVER].msgtype == "diagnostic_msgs/msg/DiagnosticArray"

        def messages(topic):
            return [reader.deserialize(data, topics[topic].msgtype)
                    for _, _, data in reader.messages(connections=[topics[topic]])]

        def stamp(time):
            return time.sec * 1_000_000_000 + time.nanosec
        epochs = [(stamp(m.header.stamp), stamp(m.time_ref)) for m in messages(NAVIGATION_EPOCH)]
        estimates = [stamp(m.header.stamp) for m in messages(NAVIGATION_ODOM)]
        planned = [stamp(m.header.stamp) for m in messages(CONTROL_ODOM)]
        handovers = messages(SENSOR_HANDOVER)
    # A re-sent sample (the plant re-sends its state while it waits at t_0) brings the same answer again.
    epochs, estimates, planned = (list(dict.fromkeys(sent)) for sent in (epochs, estimates, planned))
    handovers = list({stamp(m.header.stamp): m for m in handovers}.values())
    assert epochs == [(sample_ns(k, SAMPLE_TIME), sample_ns(at, SAMPLE_TIME)) for k, at in enumerate(taken_at)]
    assert estimates == [sample_ns(at, SAMPLE_TIME) for at in sorted(set(taken_at))]
    assert planned == [sample_ns(k, SAMPLE_TIME) for k in range(121)]
    assert [stamp(m.header.stamp) for m in handovers] == [sample_ns(k, SAMPLE_TIME) for k in range(121)]
    # 8 IMU samples a sample once they arrive, a depth reading every 0.05 s, DVL pings and fixes between.
    counts = [len(m.status[0].values) for m in handovers]
    assert counts[0] == 0 and all(counts[k] >= 10 for k in range(3, 121))


def test_as_processes_the_graph_flies_the_plain_loops_navigation_bit_for_bit(domain_id):
    scenario = navigation_scenario(8.0)
    log, _ = run_graph(scenario, processes=True, domain_id=domain_id)
    assert log.fault is None
    assert_same_flight(log, simulate(scenario))


@pytest.mark.parametrize(("killed_at_s", "resumed"), [(4.0, None), (7.0, 50)], ids=["before-a-checkpoint", "after-one"])
def test_a_killed_navigation_node_is_respawned_and_gives_the_same_estimates(domain_id, killed_at_s, resumed):
    """Killed at 4 s, before its first checkpoint (50 samples answered, at 5 s), the respawned node rebuilds
    the estimates from the launch and the plant's history; killed at 7 s it loads the checkpoint (its log says
    so) and fuses the history from there. Either way the run is the plain loop's bit for bit."""
    scenario = navigation_scenario(12.0)
    with Graph(scenario, processes=True, domain_id=domain_id) as graph:
        monitor = graph.monitor
        assert graph.spin_until(lambda: (monitor.latest_stamp or 0) >= killed_at_s * 1e9, 120.0)
        os.kill(graph.supervisor.processes["navigation_node"].pid, signal.SIGKILL)
        log = fly_to_the_end(graph, None, None)
        node_log = graph.supervisor.log_tail("navigation_node", lines=400)
    assert log.fault is None and len(log.eta) == 121
    restarts = log.faults.as_dict()["node_restarts"]
    assert restarts["count"] == 1 and [event["node"] for event in restarts["events"]] == ["navigation_node"]
    if resumed is None:
        assert "resumed from" not in node_log, node_log
    else:
        assert f"navigation-checkpoint.pickle at sample {resumed}" in node_log, node_log
    assert_same_flight(log, simulate(scenario))
