"""The live view's Parameters capability: a client speaking the Foxglove WebSocket protocol lists,
sets and follows the nodes' parameters, as the ROS foxglove_bridge names them; a set is the node's
to take or refuse, and a refusal's reason comes back as an error status."""

import json
import os
import subprocess
import sys
import threading
import time

import numpy as np
import pytest
import rclpy
from foxglove.websocket import Parameter
from rcl_interfaces.msg import ParameterDescriptor, ParameterType, SetParametersResult
from rclpy.experimental import EventsExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter as RosParameter
from websockets.sync.client import connect

from auv_msgs_py.core.params import flatten
from auv_msgs_py.ros.node_support import StopRequest
from auv_sim.graph.bringup import run_graph
from auv_sim.graph.foxglove_bridge import LiveServer
from auv_sim.graph.foxglove_parameters import FoxgloveParameters, split_parameter_name, to_ros
from auv_sim.graph.run_bag import open_run_bag
from auv_sim.sil.scenario import load_scenario
from auv_sim.sil.simulation import simulate

SUBPROTOCOL = "foxglove.sdk.v1"         # what foxglove-sdk 0.30 accepts (Sec-WebSocket-Protocol)
STATUS_ERROR = 2


def connect_for_parameters(port):
    """A connection whose incoming queue has no bound: the server's time messages, which a parameter
    session does not read between its requests, would otherwise stall the closing handshake."""
    return connect(f"ws://127.0.0.1:{port}", subprotocols=[SUBPROTOCOL], open_timeout=10, max_queue=None)


class ParameterSession:
    """A Foxglove client's parameter requests (getParameters, setParameters, subscribeParameterUpdates)
    over one connection: each request's answer (the parameterValues with its id), and what else came
    meanwhile: status messages, and parameterValues without an id (updates of followed parameters)."""

    def __init__(self, socket):
        self.socket, self.statuses, self.updates, self._requests = socket, [], [], 0

    def _take(self, timeout, answer_id=None):
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            try:
                message = self.socket.recv(timeout=max(0.01, deadline - time.monotonic()))
            except TimeoutError:
                break
            if not isinstance(message, str):
                continue
            message = json.loads(message)
            if message["op"] == "status":
                self.statuses.append(message)
            elif message["op"] == "parameterValues":
                if answer_id is not None and message.get("id") == answer_id:
                    return {p["name"]: p for p in message["parameters"]}
                self.updates.append(message)
        if answer_id is not None:
            raise AssertionError(f"no answer to request {answer_id} within {timeout} s")
        return None

    def request(self, op, timeout=20.0, **fields):
        self._requests += 1
        answer_id = f"request-{self._requests}"
        self.socket.send(json.dumps({"op": op, "id": answer_id, **fields}))
        return self._take(timeout, answer_id)

    def get(self, names=()):
        """{name: {"name", "value", "type"?}} of the parameters named (none: all of them)."""
        return self.request("getParameters", parameterNames=list(names))

    def set_parameters(self, parameters):
        return self.request("setParameters", parameters=parameters)

    def follow(self, names):
        self.socket.send(json.dumps({"op": "subscribeParameterUpdates", "parameterNames": list(names)}))

    def updated_to(self, name, value, timeout=10.0):
        """Whether an update of `name` to `value` is sent to this client within `timeout` s."""
        deadline = time.monotonic() + timeout
        while True:
            if any(p["name"] == name and p["value"] == value for update in self.updates
                   for p in update["parameters"]):
                return True
            if time.monotonic() > deadline:
                return False
            self._take(0.2)

    def errors(self):
        return [status["message"] for status in self.statuses if status["level"] == STATUS_ERROR]


def test_client_names_are_node_dot_parameter_and_json_numbers_take_the_declared_type():
    assert split_parameter_name("/mpc.mpc.q") == ("/mpc", "mpc.q")
    assert split_parameter_name("/mpc.sample_time_s") == ("/mpc", "sample_time_s")
    assert split_parameter_name("/auv/mpc.mpc.q") == ("/auv/mpc", "mpc.q")       # a node in a namespace
    assert split_parameter_name("mpc.q") is None and split_parameter_name("/mpc") is None
    double_array = to_ros("mpc.q", Parameter("/mpc.mpc.q", value=[4, 4, 4, 1, 1, 1]),
                          ParameterType.PARAMETER_DOUBLE_ARRAY)
    assert double_array.type_ == RosParameter.Type.DOUBLE_ARRAY and list(double_array.value) == [4.0] * 3 + [1.0] * 3
    assert to_ros("x", Parameter("/a.x", value=2), ParameterType.PARAMETER_DOUBLE).value == 2.0
    assert to_ros("n", Parameter("/a.n", value=12.0), ParameterType.PARAMETER_INTEGER).value == 12
    assert to_ros("v", Parameter("/a.v", value=[]), ParameterType.PARAMETER_DOUBLE_ARRAY).type_ == \
        RosParameter.Type.DOUBLE_ARRAY
    # A mismatch is left for the node to refuse, with its reason.
    assert to_ros("x", Parameter("/a.x", value="fast"), ParameterType.PARAMETER_DOUBLE).type_ == \
        RosParameter.Type.STRING


class TunableMpc(Node):
    """A stand-in for the MPC node: a writable mpc.q its own check refuses non-positive weights of,
    a read-only sample_time_s."""

    def __init__(self, **kwargs):
        super().__init__("mpc", namespace="/auv", **kwargs)
        self.declare_parameter("mpc.q", [5.0, 5.0, 5.0, 0.1, 0.1, 0.1])
        self.declare_parameter("sample_time_s", 0.1, ParameterDescriptor(read_only=True))
        self.add_on_set_parameters_callback(self._check)

    def _check(self, parameters):
        for parameter in parameters:
            if parameter.name == "mpc.q" and min(parameter.value) <= 0:
                return SetParametersResult(successful=False, reason="mpc.q: every weight must be > 0")
        return SetParametersResult(successful=True)


def test_the_parameters_panel_lists_sets_and_follows_a_nodes_parameters(domain_id):
    """On the graph's executor (rclpy's events executor, spun here), with only an MPC node up."""
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=domain_id)
    executor = EventsExecutor(context=context)
    live = LiveServer(port=0)
    mpc = TunableMpc(context=context)
    parameters = FoxgloveParameters(live, context=context)
    for node in (mpc, parameters):
        executor.add_node(node)
    seen, failures = {}, []

    def client():
        try:
            with connect_for_parameters(live.port) as socket:
                session = ParameterSession(socket)
                seen["all"] = session.get()
                seen["unreachable"] = [s["message"] for s in session.statuses]
                session.follow(["/auv/mpc.mpc.q"])
                seen["set"] = session.set_parameters([{"name": "/auv/mpc.mpc.q", "value": [4, 4, 4, 1, 1, 1]}])
                seen["followed"] = session.updated_to("/auv/mpc.mpc.q", [4.0, 4.0, 4.0, 1.0, 1.0, 1.0])
                seen["refused"] = session.set_parameters([
                    {"name": "/auv/mpc.mpc.q", "value": [1, 1, 1, 0, 1, 1]}, {"name": "/monitor.x", "value": 1}])
                # One request to one node is taken whole or refused whole: a valid q with a read-only one.
                seen["atomic"] = session.set_parameters([
                    {"name": "/auv/mpc.mpc.q", "value": [2, 2, 2, 1, 1, 1]},
                    {"name": "/auv/mpc.sample_time_s", "value": 0.2}])
                seen["errors"] = session.errors()
                seen["after"] = session.get(["/auv/mpc.mpc.q", "/auv/mpc.sample_time_s", "/auv/mpc.no_such"])
                seen["set_elsewhere"] = True        # the main thread sets it on the node itself
                time.sleep(0.5)
                seen["elsewhere"] = session.get(["/auv/mpc.mpc.q"])
        except BaseException as exc:        # reported by the main thread
            failures.append(exc)

    thread = threading.Thread(target=client, daemon=True)
    thread.start()
    deadline = time.monotonic() + 60
    try:
        while thread.is_alive() and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.05)
            if seen.pop("set_elsewhere", False):
                mpc.set_parameters([RosParameter("mpc.q", value=[3.0, 3.0, 3.0, 1.0, 1.0, 1.0])])
        assert not thread.is_alive(), "the client did not finish"
    finally:
        live.stop()
        for node in (mpc, parameters):
            executor.remove_node(node)
            node.destroy_node()
        executor.shutdown()
        rclpy.shutdown(context=context)
    if failures:
        raise failures[0]

    # Every parameter of the node that answers, typed; the absent plant and guidance are said to be so.
    assert set(seen["all"]) == {"/auv/mpc.mpc.q", "/auv/mpc.sample_time_s", "/auv/mpc.use_sim_time",
                                "/auv/mpc.start_type_description_service"}
    assert seen["all"]["/auv/mpc.mpc.q"] == {"name": "/auv/mpc.mpc.q", "type": "float64_array",
                                         "value": [5.0, 5.0, 5.0, 0.1, 0.1, 0.1]}
    assert any("/auv/plant" in m and "not reachable" in m for m in seen["unreachable"])
    assert any("/auv/guidance" in m and "not reachable" in m for m in seen["unreachable"])
    # A set the node takes comes back as it now holds it, and to the clients that follow it.
    assert seen["set"]["/auv/mpc.mpc.q"]["value"] == [4.0, 4.0, 4.0, 1.0, 1.0, 1.0]
    assert seen["followed"]
    # Refused (the node's own check; read-only; no such node): unchanged, each reason an error status.
    assert seen["refused"]["/auv/mpc.mpc.q"]["value"] == [4.0, 4.0, 4.0, 1.0, 1.0, 1.0]
    assert "/monitor.x" not in seen["refused"]
    assert seen["atomic"]["/auv/mpc.mpc.q"]["value"] == [4.0, 4.0, 4.0, 1.0, 1.0, 1.0]
    assert seen["atomic"]["/auv/mpc.sample_time_s"]["value"] == 0.1
    errors = seen["errors"]
    assert any("/auv/mpc.mpc.q" in m and "every weight must be > 0" in m for m in errors), errors
    assert any("/auv/mpc.sample_time_s" in m and "read-only" in m for m in errors), errors
    assert any("/monitor.x" in m for m in errors), errors
    assert set(seen["after"]) == {"/auv/mpc.mpc.q", "/auv/mpc.sample_time_s"}
    assert seen["after"]["/auv/mpc.mpc.q"]["value"] == [4.0, 4.0, 4.0, 1.0, 1.0, 1.0]
    # A change made elsewhere (here the node's own set) is what the client gets when it asks again.
    assert seen["elsewhere"]["/auv/mpc.mpc.q"]["value"] == [3.0, 3.0, 3.0, 1.0, 1.0, 1.0]


@pytest.fixture
def long_mission(tmp_path):
    """One waypoint 1 km away: a run that lasts until the test stops it."""
    path = tmp_path / "long.yaml"
    path.write_text("frame_id: map\nwaypoints:\n  - {name: FAR, x: 1000.0, y: 0.0, z: -3.0}\n")
    return path


def run_with_parameter_client(script, domain_id, mission, processes=False, bag_directory=None):
    """Run the paper preset on `mission` with a live view; `script(session)` talks to it from a
    thread, once the three nodes' parameters are listed, and the run is stopped when it returns.
    What the script returned, the parameters first listed, and the run's log."""
    scenario = load_scenario("paper", {"guidance": {"mission_file": str(mission)},
                                       "simulation": {"t_max_s": 5000.0}})
    live = LiveServer(port=0)
    stop = StopRequest(signals=())
    outcome = {}

    def client():
        try:
            with connect_for_parameters(live.port) as socket:
                session = ParameterSession(socket)
                deadline = time.monotonic() + 60            # node processes come up in some seconds
                while True:
                    listed = session.get()
                    nodes = {split_parameter_name(name)[0] for name in listed}
                    if nodes >= {"/auv/plant", "/auv/guidance", "/auv/mpc"}:
                        break
                    assert time.monotonic() < deadline, f"only {sorted(nodes)} listed"
                    time.sleep(0.2)
                outcome["listed"] = listed
                outcome["result"] = script(session)
                stop.requested = True
        except BaseException as exc:
            outcome["failure"] = exc
        finally:
            stop.requested = True

    thread = threading.Thread(target=client, daemon=True)
    try:
        thread.start()
        bag = open_run_bag(bag_directory, scenario) if bag_directory is not None else None
        log, _ = run_graph(scenario, processes=processes, domain_id=domain_id, live=live, bag=bag, stop=stop)
    finally:
        live.stop()
        thread.join(timeout=30)
    if "failure" in outcome:
        raise outcome["failure"]
    assert not log.complete             # stopped by the test, mid-mission
    return outcome["result"], outcome["listed"], log


@pytest.mark.parametrize("processes, recorded", [(False, True), (True, False)],
                         ids=["in-process-recorded", "processes-unrecorded"])
def test_a_runs_parameters_are_listed_with_the_presets_values_and_a_read_only_one_stays(
        processes, recorded, domain_id, long_mission, tmp_path):
    def script(session):
        session.follow(["/auv/mpc.sample_time_s"])
        answer = session.set_parameters([{"name": "/auv/mpc.sample_time_s", "value": 0.2}])
        return answer, session.errors(), session.updated_to("/auv/mpc.sample_time_s", 0.1)

    (answer, errors, followed), listed, _ = run_with_parameter_client(
        script, domain_id, long_mission, processes, tmp_path / "bag" if recorded else None)
    preset = flatten(load_scenario("paper").parameters)
    assert listed["/auv/mpc.mpc.q"] == {"name": "/auv/mpc.mpc.q", "type": "float64_array", "value": preset["mpc.q"]}
    assert listed["/auv/mpc.mpc.r"]["value"] == preset["mpc.r"]
    assert listed["/auv/guidance.guidance.sphere_of_acceptance_m"]["value"] == preset["guidance.sphere_of_acceptance_m"]
    assert listed["/auv/plant.waves.seed"]["value"] == preset["waves.seed"]
    # A vehicle description's key the Naminow-D's file leaves out has no value to show; every other is there.
    assert "/auv/plant.vehicle.linear_damping" not in listed and listed["/auv/plant.vehicle.length_m"]["value"] == 3.0
    # The sample time is read-only on every node: refused by rclpy, saying so; the value stays.
    assert answer["/auv/mpc.sample_time_s"]["value"] == preset["sample_time_s"] == 0.1 and followed
    assert any("/auv/mpc.sample_time_s" in m and "read-only" in m for m in errors), errors


def test_the_mpcs_weights_set_mid_run_are_what_it_then_holds(domain_id, long_mission):
    """Needs mpc.q to be a dynamic parameter of the MPC node (read-only before that: this fails)."""
    new_q = [4.0, 4.0, 4.0, 1.0, 1.0, 1.0]

    def script(session):
        session.follow(["/auv/mpc.mpc.q"])
        answer = session.set_parameters([{"name": "/auv/mpc.mpc.q", "value": [4, 4, 4, 1, 1, 1]}])
        errors = session.errors()
        if errors:                      # refused (read-only before mpc.q is dynamic): the reason is the failure
            return answer, errors, False, None
        time.sleep(0.5)                 # some samples flown with it
        return answer, errors, session.updated_to("/auv/mpc.mpc.q", new_q), session.get(["/auv/mpc.mpc.q"])

    (answer, errors, followed, later), _, log = run_with_parameter_client(script, domain_id, long_mission)
    assert not errors, errors
    assert answer["/auv/mpc.mpc.q"]["value"] == new_q
    assert followed
    assert later["/auv/mpc.mpc.q"]["value"] == new_q
    # And the MPC flew with it from one sample on: what the same change scheduled there flies.
    [change] = log.parameter_changes
    assert (change.node, change.name, change.new) == ("mpc", "mpc.q", new_q)
    scheduled = simulate(load_scenario("paper", {"guidance": {"mission_file": str(long_mission)}, "simulation": {
        "t_max_s": log.time[-1], "parameter_schedule": [{"t_s": change.time_s, "set": {"mpc.q": new_q}}]}}))
    assert len(scheduled.eta) == len(log.eta)
    np.testing.assert_allclose(np.array(log.eta), np.array(scheduled.eta), rtol=0, atol=1e-9)


def test_a_change_made_elsewhere_reaches_the_clients_that_follow_it_and_every_node_is_listed(domain_id):
    """A set on the node itself (as `auv-sil param set` or a schedule makes it) is sent to the client
    that follows the parameter, through the server's loopback client, which watches no channel; a
    node beyond the three (here a monitor's stand-in) is found on the domain and listed."""
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=domain_id)
    executor = EventsExecutor(context=context)
    live = LiveServer(port=0)
    mpc, monitor = TunableMpc(context=context), Node("sil_monitor", context=context)
    parameters = FoxgloveParameters(live, context=context)
    nodes = (mpc, monitor, parameters)
    for node in nodes:
        executor.add_node(node)
    seen, failures, new_q = {}, [], [3.0, 3.0, 3.0, 1.0, 1.0, 1.0]

    def client():
        try:
            with connect_for_parameters(live.port) as socket:
                session = ParameterSession(socket)
                deadline = time.monotonic() + 20
                while "/sil_monitor.use_sim_time" not in (listed := session.get()):
                    assert time.monotonic() < deadline, f"the monitor is not listed: {sorted(listed)}"
                    time.sleep(0.2)
                seen["listed"] = listed
                session.follow(["/auv/mpc.mpc.q"])
                time.sleep(0.2)                     # the server has taken the subscription
                seen["set_elsewhere"] = True        # the main thread sets it on the node itself
                seen["followed"] = session.updated_to("/auv/mpc.mpc.q", new_q)
                seen["unfollowed_updates"] = [p["name"] for u in session.updates for p in u["parameters"]
                                              if p["name"] != "/auv/mpc.mpc.q"]
                seen["watched"] = [topic for topic, channel in live.channels.items() if channel.has_sinks()]
        except BaseException as exc:        # reported by the main thread
            failures.append(exc)

    thread = threading.Thread(target=client, daemon=True)
    thread.start()
    deadline = time.monotonic() + 60
    try:
        while thread.is_alive() and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.05)
            if seen.pop("set_elsewhere", False):
                mpc.set_parameters([RosParameter("mpc.q", value=new_q)])
                monitor.set_parameters([RosParameter("use_sim_time", value=True)])     # followed by no client
        assert not thread.is_alive(), "the client did not finish"
    finally:
        live.stop()
        for node in nodes:
            executor.remove_node(node)
            node.destroy_node()
        executor.shutdown()
        rclpy.shutdown(context=context)
    if failures:
        raise failures[0]
    assert seen["listed"]["/sil_monitor.use_sim_time"]["value"] is False
    assert "/auv/mpc.mpc.q" in seen["listed"]
    assert seen["followed"]
    assert seen["unfollowed_updates"] == []          # only what the client follows
    assert seen["watched"] == []                     # the loopback client subscribes no channel


# Run in a process of its own: a deadlock between foxglove-sdk's lock and the GIL would hang the
# test's interpreter too, so the test's timeout could never fire.
SUBSCRIBE_WHILE_CHANGED = """
import json, sys, threading, time
import rclpy
from rclpy.experimental import EventsExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from websockets.sync.client import connect
from auv_sim.graph.foxglove_bridge import LiveServer
from auv_sim.graph.foxglove_parameters import FoxgloveParameters

context = rclpy.Context()
rclpy.init(context=context, domain_id=int(sys.argv[1]))
executor = EventsExecutor(context=context)
live = LiveServer(port=0)
mpc = Node("mpc", context=context)
mpc.declare_parameter("gain", 0.0)
parameters = FoxgloveParameters(live, context=context)
for node in (mpc, parameters):
    executor.add_node(node)
done, last = threading.Event(), {}

def churn():
    # Every subscription of a name no client followed yet, and every last unsubscription, has the
    # server call its Python listener while holding its subscription lock.
    with connect(f"ws://127.0.0.1:{live.port}", subprotocols=["foxglove.sdk.v1"], max_queue=None) as socket:
        socket.send(json.dumps({"op": "subscribeParameterUpdates", "parameterNames": ["/mpc.gain"]}))
        for i in range(300):
            fresh = [f"/mpc.other_{i}"]
            socket.send(json.dumps({"op": "subscribeParameterUpdates", "parameterNames": fresh}))
            socket.send(json.dumps({"op": "unsubscribeParameterUpdates", "parameterNames": fresh}))
        deadline = time.monotonic() + 20
        while time.monotonic() < deadline and last.get("value") != 199.0:
            try:
                message = json.loads(socket.recv(timeout=0.2))
            except TimeoutError:
                continue
            if message["op"] == "parameterValues":
                for p in message["parameters"]:
                    if p["name"] == "/mpc.gain":
                        last["value"] = p["value"]
    done.set()

thread = threading.Thread(target=churn, daemon=True)
thread.start()
for i in range(200):            # changes made elsewhere, meanwhile
    mpc.set_parameters([Parameter("gain", value=float(i))])
    for _ in range(3):
        executor.spin_once(timeout_sec=0.01)
while not done.is_set():
    executor.spin_once(timeout_sec=0.05)
live.stop()
print("last", last.get("value"))
"""


def test_changes_sent_on_while_clients_subscribe_and_unsubscribe_never_deadlock(domain_id):
    done = subprocess.run([sys.executable, "-c", SUBSCRIBE_WHILE_CHANGED, str(domain_id)],
                          env=dict(os.environ, FASTDDS_BUILTIN_TRANSPORTS="SHM"), capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 0, done.stderr
    assert done.stdout.splitlines()[-1] == "last 199.0", done.stdout + done.stderr     # the newest change arrived
