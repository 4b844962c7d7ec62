"""The live view's Parameters capability: the Foxglove app's Parameters panel lists, sets and
follows the parameters of the graph's nodes (every node on the domain that has parameter
services: plant, guidance, mpc, the monitor, the recorder or bridge; in-process or node processes alike).

They are named as the ROS foxglove_bridge names them, "<fully qualified node name>.<parameter
name>" ("/auv/mpc.mpc.q"). A FoxgloveParameters node in the graph's context is their client: the
server's threads (a ParameterListener, which auv_sim.graph.foxglove_bridge.LiveServer starts its
server with) send the requests on the nodes' parameter services and wait for the answers, which
the graph's executor takes on its own thread (never spun from here), for at most
PARAMETER_TIMEOUT_S. A set is the node's to accept or refuse (read-only, out of range, refused by
its own checks): the client gets the values as the node then holds them, and a refusal's reason
as an error status.

A change made elsewhere (`auv-sil param set`, `ros2 param set`, a parameter_schedule, another
client's set) reaches the clients that follow the parameter too: the node announces it on
/parameter_events and ParameterUpdates has the server send it on. Not through foxglove-sdk's
WebSocketServer.publish_parameter_values: that call holds the GIL while it waits for the server's
parameter-subscription lock, and the server holds that lock while it waits for the GIL to tell
the Python listener of a client's (un)subscription, a deadlock of the whole process whichever
Python thread makes the call. ParameterUpdates is instead a client of the server on the loopback
(the websockets library), which sends each change as a setParameters request: the listener
recognises it and answers with the values as they came, and the server's own Rust code, holding
no GIL, sends them to the clients that follow them.
"""

import threading
import time

from foxglove.websocket import Parameter, ParameterType, ServerListener, StatusLevel
from rcl_interfaces.msg import ParameterEvent
from rcl_interfaces.msg import ParameterType as RosType
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.parameter import Parameter as RosParameter
from rclpy.parameter import parameter_value_to_python
from rclpy.parameter_client import AsyncParameterClient
from rclpy.qos import qos_profile_parameter_events

from auv_msgs_py.ros.parameters import beyond_int64, declared_type_value
from auv_msgs_py.ros.topics import PARAMETER_EVENTS, VEHICLE_NAMESPACE

GRAPH_NODES = ("plant", "guidance", "mpc")          # always asked (a warning status while one is not up)
PARAMETER_TIMEOUT_S = 5.0       # for one get or set request of a client, all its nodes together
SERVICE_WAIT_S = 1.0            # for a node's parameter services to be discovered, within that
DISCOVERY_PERIOD_S = 1.0        # how often the domain is looked at for more nodes with parameter services
PARAMETER_SEPARATOR = "."       # "/auv/mpc" + "." + "mpc.q": the ROS foxglove_bridge's naming
LIST_PARAMETERS_SERVICE = "/list_parameters"    # every node with parameter services has "<node>/list_parameters"
HIDDEN_PREFIX = "_"             # rcl's hidden nodes (`auv-sil param`'s client): not listed


def graph_node_names(namespace=VEHICLE_NAMESPACE):
    """The fully qualified names of the graph's nodes with parameters, for the vehicle in `namespace`."""
    return tuple(f"{namespace.rstrip('/')}/{node}" for node in GRAPH_NODES)


class ParameterRequestError(RuntimeError):
    """A node's parameter services could not answer (not discovered, no answer in time, or failed)."""


def parameter_name(node, name):
    """The name a Foxglove client knows a node's parameter by: "/auv/mpc" and "mpc.q" give "/auv/mpc.mpc.q"."""
    return f"{node}{PARAMETER_SEPARATOR}{name}"


def split_parameter_name(full_name):
    """(fully qualified node name, parameter name) of a client's parameter name, None if it names neither.

    The node's name ends at the first PARAMETER_SEPARATOR (ROS node names have none), as in the
    ROS foxglove_bridge: "/auv/mpc.mpc.q" is the parameter "mpc.q" of the node "/auv/mpc".
    """
    node, separator, name = full_name.partition(PARAMETER_SEPARATOR)
    if not separator or not name or not node.startswith("/"):
        return None
    return node, name


def to_foxglove(full_name, value):
    """A ROS ParameterValue message as a foxglove Parameter of that name.

    Doubles and double arrays carry the float64 type hint, so that a whole number (5.0) stays a
    double in the app and comes back as one; a value not set comes back unset (the server then
    sends nothing for it).

    Parameters
    ----------
    full_name : str
        The client's name of the parameter ("/auv/mpc.mpc.q").
    value : rcl_interfaces.msg.ParameterValue
        Its value, as the node's parameter services answer it.

    Returns
    -------
    foxglove.websocket.Parameter
    """
    native = parameter_value_to_python(value)
    if value.type == RosType.PARAMETER_NOT_SET:
        return Parameter(full_name)
    if value.type == RosType.PARAMETER_DOUBLE:
        return Parameter(full_name, value=float(native), type=ParameterType.Float64)
    if value.type == RosType.PARAMETER_DOUBLE_ARRAY:
        return Parameter(full_name, value=[float(v) for v in native], type=ParameterType.Float64Array)
    if value.type == RosType.PARAMETER_BYTE_ARRAY:
        return Parameter(full_name, value=b"".join(native), type=ParameterType.ByteArray)
    return Parameter(full_name, value=native)


def to_ros(name, parameter, declared_type):
    """A client's value for a node's parameter as an rclpy Parameter, in the type the node declared.

    Converted as `auv-sil param set` converts a value (auv_msgs_py.ros.parameters.declared_type_value),
    but JSON has one kind of number: a whole float for an integer is an int too, base64 bytes a byte
    array. Any other mismatch is kept as the client sent it, for the node to refuse with its reason.

    Parameters
    ----------
    name : str
        The parameter's name on its node ("mpc.q").
    parameter : foxglove.websocket.Parameter
        What the client sent (its value unset: a request to undeclare it).
    declared_type : int
        The node's type of the parameter (rcl_interfaces.msg.ParameterType), from its current value.

    Returns
    -------
    rclpy.parameter.Parameter

    Raises
    ------
    TypeError
        The value is no ROS parameter value at all (a mapping, a list of mixed kinds).
    """
    value = parameter.get_value()
    if value is None:
        return RosParameter(name, RosParameter.Type.NOT_SET)
    if beyond_int64(value):
        raise ValueError(f"{name}: an integer beyond int64, which no ROS parameter holds")
    converted = declared_type_value(value, declared_type, whole_floats=True)
    if converted is not None:
        return RosParameter(name, RosParameter.Type(declared_type), converted)  # an empty list too
    return RosParameter(name, value=value)          # its own type: the node refuses a wrong one, saying so


class ParameterListener(ServerListener):
    """The server's Parameters capability: what foxglove-sdk calls on its threads, answered by the
    LiveServer's `parameters` (the graph's FoxgloveParameters), and its `updates` (ParameterUpdates).

    Before the graph is up (or after it is gone) there is nothing to list and a set is refused
    with an error status. The server itself sends a set's answer to the client that asked (with
    its request id) and to the clients that follow those parameters; a set from `updates` is
    answered with the values it carries, which the server so sends on to the clients that follow
    them. The (un)subscribe callbacks run while the server holds its subscription lock: they
    only note the names.

    Parameters
    ----------
    server : LiveServer
        The live view whose clients ask.
    """

    def __init__(self, server):
        self._server = server

    def on_parameters_subscribe(self, param_names):
        self._server.updates.follow(param_names)

    def on_parameters_unsubscribe(self, param_names):
        self._server.updates.follow(param_names, followed=False)

    def on_get_parameters(self, client, param_names, request_id=None):
        if self._server.updates.claims(request_id):
            self._server.updates.client_id = client.id
            return []
        parameters = self._server.parameters
        if parameters is None:
            return []
        try:
            return parameters.get(param_names)
        except Exception as exc:    # the server's thread gets an answer, whatever failed
            self._server.status(f"cannot get parameters: {exc}")
            return []

    def on_set_parameters(self, client, parameters, request_id=None):
        if self._server.updates.sent(client):
            return parameters           # changes made elsewhere, for the server to send on
        graph = self._server.parameters
        if graph is None:
            self._server.status("cannot set parameters: the graph's nodes are not up")
            return [Parameter(p.name) for p in parameters]
        try:
            return graph.set(parameters)
        except Exception as exc:    # likewise
            self._server.status(f"cannot set parameters: {exc}")
            return [Parameter(p.name) for p in parameters]


class FoxgloveParameters(Node):
    """The client of the graph's nodes' parameter services, for a LiveServer's Parameters capability.

    Created in the graph's context and spun by its executor, like any node of the graph; `get`
    and `set` are called on the server's threads: they send the requests
    (rclpy.parameter_client.AsyncParameterClient: list_parameters, get_parameters, get_parameter_types,
    set_parameters) and wait for the executor to deliver the answers, for at most `timeout` seconds per request,
    one request at a time. The nodes served are `nodes`, and every other node on the domain
    that has parameter services (looked for every DISCOVERY_PERIOD_S, on the executor's thread;
    hidden ones left out). A change a node announces on /parameter_events (a set from anywhere:
    `ros2 param set`, a scheduled change) goes to the server's ParameterUpdates, for the
    clients that follow the parameter.

    Parameters
    ----------
    server : LiveServer
        The live view whose clients ask; this node is its `parameters` until destroyed.
    nodes : sequence of str
        The nodes (fully qualified names; by default the graph's, in the vehicle's default namespace) whose
        parameters are always asked for.
    timeout : float
        Wall time [s] for one client request, all its nodes together.
    **kwargs
        For rclpy.node.Node (context).
    """

    def __init__(self, server, nodes=None, timeout=PARAMETER_TIMEOUT_S, **kwargs):
        super().__init__("foxglove_parameters", start_parameter_services=False, **kwargs)
        self.server = server
        self.timeout = timeout
        # Replaced whole when a node is found (the executor's thread), read once per request (the server's).
        self._remotes = {node: AsyncParameterClient(self, node) for node in nodes or graph_node_names()}
        self._lock = threading.Lock()       # one request at a time, whichever client and thread
        self.create_subscription(ParameterEvent, PARAMETER_EVENTS, self._on_parameter_event,
                                 qos_profile_parameter_events)
        self.create_timer(DISCOVERY_PERIOD_S, self._discover, clock=Clock(clock_type=ClockType.STEADY_TIME))
        self._discover()
        server.parameters = self

    def _discover(self):
        found = {}
        for service, _ in self.get_service_names_and_types():
            node = service.removesuffix(LIST_PARAMETERS_SERVICE)
            if (node != service and node.startswith("/") and node not in self._remotes
                    and not node.rpartition("/")[2].startswith(HIDDEN_PREFIX)):
                found[node] = AsyncParameterClient(self, node)
        if found:
            self._remotes = {**self._remotes, **found}

    def _on_parameter_event(self, event):
        """A node's new or changed parameters, to the clients that follow them (ParameterUpdates)."""
        self.server.updates.push([to_foxglove(parameter_name(event.node, p.name), p.value)
                                  for p in (*event.new_parameters, *event.changed_parameters)])

    def destroy_node(self):
        if self.server.parameters is self:
            self.server.parameters = None
        return super().destroy_node()

    def get(self, names):
        """The named parameters (client names; none: every parameter of every node) as foxglove Parameters.

        A name of no node of the graph, or one its node does not declare, is left out; a node
        whose services do not answer is left out with a warning status.
        """
        deadline = time.monotonic() + self.timeout
        remotes = self._remotes
        with self._lock:
            if names:
                wanted = {}
                for full_name in names:
                    split = split_parameter_name(full_name)
                    if split is not None and split[0] in remotes:
                        wanted.setdefault(split[0], []).append(split[1])
            else:
                wanted = dict.fromkeys(remotes)
            parameters = []
            for node, node_names in wanted.items():
                try:
                    values = self._values(node, node_names, deadline)
                except ParameterRequestError as exc:
                    self.server.status(str(exc), StatusLevel.Warning)
                    continue
                parameters += [to_foxglove(parameter_name(node, name), value) for name, value in values.items()]
            return parameters

    def set(self, parameters):
        """Set the client's parameters on their nodes; the values as the nodes then hold them.

        Each parameter is set on its own (a refused one leaves the others be). A refusal (the
        node's reason: read-only, type, range, its own checks; or no such node or parameter; or
        no answer) is sent to the clients as an error status naming the parameter, and the
        answer holds the node's value unchanged.

        Parameters
        ----------
        parameters : list of foxglove.websocket.Parameter
            As the client sent them (names "/node.parameter").

        Returns
        -------
        list of foxglove.websocket.Parameter
            One per parameter asked, in order: its node's value now (unset if there is none).
        """
        deadline = time.monotonic() + self.timeout
        refusals, answers = [], {}
        remotes = self._remotes
        with self._lock:
            by_node = {}
            for parameter in parameters:
                split = split_parameter_name(parameter.name)
                if split is None or split[0] not in remotes:
                    refusals.append(f"{parameter.name}: no parameter of the graph's nodes "
                                    f"({', '.join(remotes)}); names are <node>{PARAMETER_SEPARATOR}<parameter>")
                    continue
                by_node.setdefault(split[0], {})[split[1]] = parameter
            for node, asked in by_node.items():
                try:
                    answers.update(self._set_on(node, asked, deadline, refusals))
                except ParameterRequestError as exc:
                    refusals.append(f"{', '.join(parameter_name(node, name) for name in asked)}: {exc}")
        for refusal in refusals:
            self.server.status(f"parameter not set: {refusal}")
        return [answers.get(parameter.name, Parameter(parameter.name)) for parameter in parameters]

    def _set_on(self, node, asked, deadline, refusals):
        current = self._values(node, list(asked), deadline)
        requests = []
        for name, parameter in asked.items():
            if name not in current:
                refusals.append(f"{parameter.name}: {node} has no parameter {name}")
                continue
            try:
                requests.append(to_ros(name, parameter, current[name].type))
            except (TypeError, ValueError) as exc:
                refusals.append(f"{parameter.name}: not a ROS parameter value ({exc})")
        if requests:
            # Atomically: a request is the node's to take whole or refuse whole (N and Nu together).
            result = self._call(node, self._remotes[node].set_parameters_atomically(requests), deadline,
                                "set_parameters_atomically").result
            if not result.successful:
                names = ", ".join(parameter_name(node, request.name) for request in requests)
                refusals.append(f"{names}: {result.reason or 'refused by the node'}")
            try:
                current = self._values(node, list(current), deadline)      # as the node holds them now
            except ParameterRequestError as exc:
                self.server.status(f"{node}: its parameters could not be read back after the set ({exc})",
                                   StatusLevel.Warning)
                return {}
        return {parameter_name(node, name): to_foxglove(parameter_name(node, name), value)
                for name, value in current.items()}

    def _values(self, node, names, deadline):
        """{parameter name: ParameterValue} of a node: these names (those it declares), or all (None)."""
        client = self._remotes[node]
        ready_by = min(deadline, time.monotonic() + SERVICE_WAIT_S)
        while not client.services_are_ready():
            if time.monotonic() > ready_by or self.server.stopped:
                raise ParameterRequestError(f"{node}: its parameter services are not reachable "
                                            "(the node is not up yet, or it died)")
            time.sleep(0.02)
        if names is None:
            names = list(self._call(node, client.list_parameters(), deadline, "list_parameters").result.names)
        values = self._call(node, client.get_parameters(names), deadline, "get_parameters").values
        if len(values) == len(names):
            return dict(zip(names, values))
        # A name declared without a value (a vehicle description's key its file leaves out) empties rclpy's whole
        # answer: its type says so (NOT_SET), so the others are asked for again, at once.
        types = self._call(node, client.get_parameter_types(names), deadline, "get_parameter_types").types
        if len(types) == len(names):
            names = [name for name, kind in zip(names, types) if kind != RosType.PARAMETER_NOT_SET]
            values = self._call(node, client.get_parameters(names), deadline, "get_parameters").values
            if len(values) == len(names):
                return dict(zip(names, values))
        # So does a name the node does not declare (its types' answer is empty too): then one name at a time.
        found = {}
        for name in names:
            values = self._call(node, client.get_parameters([name]), deadline, "get_parameters").values
            if values:
                found[name] = values[0]
        return found

    def _call(self, node, future, deadline, what):
        """The answer of a request sent, once the graph's executor has taken it (never spun here)."""
        answered = threading.Event()
        future.add_done_callback(lambda _: answered.set())
        while not future.done():
            remaining = deadline - time.monotonic()
            if remaining <= 0 or self.server.stopped:
                future.cancel()             # rclpy forgets the request
                raise ParameterRequestError(f"{node}: no answer to {what} within {self.timeout:g} s")
            answered.wait(min(remaining, 0.1))
        if future.cancelled() or future.exception() is not None:
            raise ParameterRequestError(f"{node}: {what} failed ({future.exception() or 'cancelled'})")
        return future.result()
