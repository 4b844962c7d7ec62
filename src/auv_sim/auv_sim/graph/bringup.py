"""Bring up the SIL graph for one scenario, run it to mission complete or t_max (auv_sim.graph.flight), shut it
down.

In-process (default): the plant, guidance and MPC nodes (and with navigation.enabled the navigation
node, guidance then remapped onto the MPC's /auv/control/odom) and a monitor on one executor in a
context of their own. `processes=True`: the installed node executables as separate OS processes
talking over DDS (shared memory only, auv_sim.graph.supervisor), the monitor in this process. Either
way the nodes get the scenario's parameters (overrides included) and the result is a RunLog made
from what the monitor heard on the topics.

The nodes are managed nodes (auv_msgs_py.ros.lifecycle): the graph brings each up (configure, then
activate) as it starts it, in-process here and in its own executable as a process; a node respawned, or
added in-process, is brought up alike. With `unconfigured` every node is left unconfigured, for a user's
lifecycle manager to drive over the lifecycle services: the run then waits without a bound for the loop's
first step past t_0 (until a stop request), and from it on as every run does.
"""

import sys
import tempfile
import time
from dataclasses import dataclass
from typing import Optional

import rclpy
from rclpy.experimental import EventsExecutor
from rclpy.parameter import Parameter
from rclpy.signals import SignalHandlerOptions

from auv_guidance.guidance_node import GuidanceNode
from auv_guidance.navigation_node import NavigationNode
from auv_mpc.mpc_node import MpcNode
from auv_msgs_py.ros.dds import use_sil_dds
from auv_msgs_py.ros.lifecycle import ManagedNode, bring_up, shut_down
from auv_msgs_py.ros.shm import graph_domain, remove_stale_files
from auv_msgs_py.ros.topics import (
    TOPIC_TYPES,
    TRANSFORM_TOPICS,
    VEHICLE_NAMESPACE,
    check_namespace,
    in_namespace,
)
from auv_sim.graph import flight
from auv_sim.graph.failure import GraphFailure
from auv_sim.graph.foxglove_bridge import FoxgloveBridge
from auv_sim.graph.foxglove_parameters import FoxgloveParameters, graph_node_names
from auv_sim.graph.monitor import Monitor, NewestSample
from auv_sim.graph.node_parameters import expected_readers, graph_nodes, odometry_listeners, ros_parameters
from auv_sim.graph.shared_clock import SharedClock
from auv_sim.graph.supervisor import Supervisor, exit_description
from auv_sim.plant_node import PlantNode
from auv_sim.recording.recorder import Recorder
from auv_sim.sil.scenario import Scenario

# The in-process graph's node of each executable (auv_sim.graph.node_parameters.graph_nodes).
NODE_CLASSES = {"plant_node": PlantNode, "navigation_node": NavigationNode, "guidance_node": GuidanceNode,
                "mpc_node": MpcNode}


@dataclass
class GraphVehicle:
    """One vehicle of a graph: its namespace and scenario, the parameters its nodes get, and the launcher's
    monitor and newest-sample reader of its topics (each None until the graph has made it)."""

    namespace: str
    scenario: Scenario
    parameters: Optional[dict] = None
    monitor: Optional[Monitor] = None
    newest: Optional[NewestSample] = None


def _vehicle_parameters(scenario, recorded, shared_clock):
    """The parameters a vehicle's nodes get: its scenario's, and the readers its writers wait for.

    The plant holds t_0 until guidance, MPC, monitor, newest-sample reader (and recorder) all listen, and no
    node answers before every reader of its streams listens (the streams are volatile: auv_msgs_py.ros.qos).
    Beside other vehicles, its plant is on the graph's shared clock."""
    navigation = scenario.navigation is not None and scenario.navigation.enabled
    return {**ros_parameters(scenario),
            "sil.min_subscribers": odometry_listeners(navigation, recorded=recorded),
            "sil.expected_readers": expected_readers(navigation, recorded=recorded,
                                                     thrusters=scenario.thrust_limits is not None,
                                                     telemetry=scenario.controller.thruster_telemetry),
            **({"sil.shared_clock": True} if shared_clock else {})}


class Graph:
    """A running SIL graph: the nodes (in-process or as processes), a monitor, one executor.

    Use as a context manager; `spin_until` drives it and supervises the node processes.
    Tests reach the in-process nodes through `nodes` to stop or replace one mid-run.
    """

    def __init__(self, scenario: Scenario, processes=False, domain_id=None, bag=None, live=None,
                 unconfigured=False, namespace=VEHICLE_NAMESPACE, more=()):
        self.vehicles = [GraphVehicle(check_namespace(ns), sc) for ns, sc in ((namespace, scenario), *more)]
        if len({vehicle.namespace for vehicle in self.vehicles}) < len(self.vehicles):
            raise ValueError("each vehicle of a graph needs a namespace of its own")
        fleet = len(self.vehicles) > 1
        if fleet and (processes or unconfigured or live is not None):
            raise ValueError("several vehicles fly in-process only, brought up by the launcher, without a live view")
        self.scenario, self.namespace = scenario, namespace
        self.unconfigured = unconfigured
        for vehicle in self.vehicles:
            vehicle.parameters = _vehicle_parameters(vehicle.scenario, recorded=bag is not None, shared_clock=fleet)
        self.parameters = self.vehicles[0].parameters
        self.recorder = self.live = None
        self.supervisor = None
        self.context = rclpy.Context()
        self.nodes = {}
        self._workdir = tempfile.TemporaryDirectory(prefix="auv-sil-")
        try:
            # This process's participant joins the node processes' DDS settings (auv_msgs_py.ros.dds;
            # they take effect if it is the process's first participant, as it is under `auv-sil`).
            use_sil_dds()
            # Before the graph's first participant: shared memory a killed run left on this domain can stall it at t_0.
            stale = remove_stale_files([graph_domain(domain_id)])
            if stale.removed:
                print(f"auv-sil: {stale}", file=sys.stderr)
            # rclpy's signal handlers stay off: the caller's StopRequest turns signals into an orderly stop.
            rclpy.init(context=self.context, domain_id=domain_id, signal_handler_options=SignalHandlerOptions.NO)
            # rclpy's C++ events executor: twice the speed of SingleThreadedExecutor here, same trajectory.
            self.executor = EventsExecutor(context=self.context)
            for vehicle in self.vehicles:
                # Alone, in the root namespace (/sil_monitor); beside others, each in its vehicle's.
                where = {"namespace": vehicle.namespace} if fleet else {}
                vehicle.monitor = self.add(Monitor, vehicle, use_sim_time=True, vehicle_namespace=vehicle.namespace,
                                           **where)
                # Never spun: read when asked.
                vehicle.newest = NewestSample(context=self.context, vehicle_namespace=vehicle.namespace, **where)
            self.monitor, self.newest = self.vehicles[0].monitor, self.vehicles[0].newest
            if fleet:                   # one /clock for them all (auv_sim.graph.shared_clock)
                self.attach(SharedClock([vehicle.namespace for vehicle in self.vehicles], context=self.context))
            if bag is not None:
                # With the transform tree (made from /auv/odom on any machine) and rclpy's /parameter_events:
                # what was set on which node, and when (sim time).
                self.recorder = self.attach(Recorder(bag, vehicles=[vehicle.namespace for vehicle in self.vehicles],
                                                     with_parameter_events=True, context=self.context,
                                                     parameter_overrides=[Parameter("use_sim_time", value=True)]))
            self.live = live            # a LiveServer, fed by the recorder's subscriptions, else by a bridge's
            if live is not None and self.recorder is not None:
                # The live view knows the vehicle's topics by their default-namespace names (its layout's).
                names = {in_namespace(topic, namespace): topic for topic in (*TOPIC_TYPES, *TRANSFORM_TOPICS)}
                self.recorder.listeners.append(lambda topic, data, at: live.log(names.get(topic, topic), data, at))
            elif live is not None:
                self.attach(FoxgloveBridge(live, vehicle_namespace=namespace, context=self.context))
            if live is not None:        # its Parameters panel: the nodes' parameter services, recorded or not
                self.attach(FoxgloveParameters(live, nodes=graph_node_names(namespace), context=self.context))
            if processes:
                self.supervisor = Supervisor(self.parameters, domain_id, self._workdir.name, unconfigured, namespace)
            else:
                for vehicle in self.vehicles:
                    navigation = vehicle.scenario.navigation is not None and vehicle.scenario.navigation.enabled
                    for executable, remaps in graph_nodes(navigation).items():
                        self.add(NODE_CLASSES[executable], vehicle, use_sim_time=executable != "plant_node",
                                 remaps=remaps, namespace=vehicle.namespace)
        except BaseException:
            self.close()
            raise

    def add(self, node_class, vehicle=None, use_sim_time=False, remaps=(), **kwargs):
        """Create a node of `node_class` (given `kwargs`: a vehicle's node its `namespace`) with the parameters of
        `vehicle` (a GraphVehicle; by default the graph's first) and `remaps` ([(from, to)]), bring it up if it is
        a managed node (unless the graph is `unconfigured`) and spin it."""
        parameters = {**(vehicle or self.vehicles[0]).parameters, "use_sim_time": use_sim_time}
        arguments = ["--ros-args", *(arg for old, new in remaps for arg in ("-r", f"{old}:={new}"))] if remaps else None
        node = node_class(context=self.context, cli_args=arguments,
                          parameter_overrides=[Parameter(n, value=v) for n, v in parameters.items()], **kwargs)
        if isinstance(node, ManagedNode) and not self.unconfigured:
            try:
                bring_up(node)
            except BaseException:
                node.destroy_node()
                raise
        return self.attach(node)

    def attach(self, node):
        """Spin a node made elsewhere (in this graph's context) with the graph; `nodes` has it by its fully qualified
        name ('/auv/mpc')."""
        self.nodes[node.get_fully_qualified_name()] = node
        self.executor.add_node(node)
        return node

    def remove(self, name):
        """Stop one in-process node (its fully qualified name), as if it had died."""
        node = self.nodes.pop(name)
        self.executor.remove_node(node)
        node.destroy_node()

    def spin_until(self, done, timeout, progress=None):
        """Spin until done() is true, False after `timeout` s. A node process that died is
        counted (node_exits) and respawned (node_restarts); a dead plant raises GraphFailure."""
        deadline = time.monotonic() + timeout
        while not done():
            self.executor.spin_once(timeout_sec=0.05)
            if progress:
                progress.update(self.newest)
            if self.supervisor:
                self._supervise()
            if time.monotonic() > deadline:
                return False
        return True

    def _supervise(self):
        for executable, returncode in self.supervisor.dead():
            how = exit_description(returncode)
            said = f"{executable} exited ({', '.join(f'{k} {v}' for k, v in how.items())})"
            # At the loop's sample, not the monitor's: in lockstep the loop waits at the sample the node died in.
            noticed_ns = time.time_ns()
            at = self.newest.refresh().stamp if executable == "plant_node" else self.newest.settled(noticed_ns)
            self.monitor.fault("node_exits", said, {"node": executable, **how}, at)
            if executable == "plant_node":
                raise GraphFailure(f"{said}: the plant owns the graph's state and time, the run ends\n"
                                   + self.supervisor.log_tail(executable))
            print(f"auv-sil: {said}; respawned", file=sys.stderr)
            self.supervisor.respawn(executable)
            self.monitor.fault("node_restarts", f"{executable} respawned", {"node": executable}, at)

    def caught_up(self, stop, vehicle=None):
        """The vehicle's monitor (by default the graph's first vehicle's) holds every sample up to `stop`, and the
        recorder every message that monitor heard (so that the report from the bag counts what the live run
        counted)."""
        vehicle = vehicle or self.vehicles[0]
        if vehicle.monitor.missing_up_to(stop, vehicle.scenario.sample_time):
            return False
        if self.recorder is None:
            return True
        return all(self.recorder.bag.count(in_namespace(topic, vehicle.namespace)) >= heard
                   for topic, heard in vehicle.monitor.heard.items())

    def close(self):
        if self.live is not None:       # the live view ends with the graph
            self.live.stop()
        if self.supervisor is not None:
            executor = getattr(self, "executor", None)
            self.supervisor.stop(spin=(lambda: executor.spin_once(timeout_sec=0.02)) if executor else None)
            self.supervisor = None
        if self.recorder is not None:
            self.recorder.close()
        for name in list(self.nodes):
            shut_down(self.nodes[name])
            self.remove(name)
        for vehicle in getattr(self, "vehicles", ()):
            if vehicle.newest is not None:
                vehicle.newest.destroy_node()
        if getattr(self, "executor", None) is not None:
            self.executor.shutdown()
        rclpy.try_shutdown(context=self.context)
        self._workdir.cleanup()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False


def run_graph(scenario: Scenario, processes=False, domain_id=None, progress=None, bag=None, stop=None,
              live=None, unconfigured=False, namespace=VEHICLE_NAMESPACE):
    """Run the scenario through the ROS graph to mission complete, t_max, a plant that diverged
    or died, or a stop request (`stop`, a StopRequest: SIGINT, SIGTERM, SIGHUP); (RunLog, monitor).

    With `bag` (a BagWriter) every topic of the graph is recorded into it; it is
    finalized when the graph shuts down, whatever the outcome. With `live` (a
    foxglove_bridge.LiveServer) every topic streams to it; it stops with the graph. With `unconfigured`
    the nodes wait for a lifecycle manager (module docstring). The vehicle's nodes and topics are in `namespace`
    (auv_msgs_py.ros.topics; the trajectory is the same in any).
    """
    with Graph(scenario, processes, domain_id, bag, live, unconfigured, namespace) as graph:
        try:
            return flight.fly_to_the_end(graph, progress, stop), graph.monitor
        finally:
            if progress:
                progress.close()


def run_fleet(vehicles, domain_id=None, progress=None, bag=None, stop=None):
    """Several vehicles in one lockstep graph, each its scenario in its namespace (`vehicles`: [(namespace,
    Scenario)]), on one shared clock (auv_sim.graph.shared_clock), each to its own end, all recorded into `bag`;
    [(RunLog, monitor)] in their order. In-process; each vehicle flies the trajectory it flies alone."""
    (namespace, scenario), *more = vehicles
    with Graph(scenario, domain_id=domain_id, bag=bag, namespace=namespace, more=more) as graph:
        try:
            return list(zip(flight.fly_to_the_end(graph, progress, stop), (v.monitor for v in graph.vehicles)))
        finally:
            if progress:
                progress.close()
