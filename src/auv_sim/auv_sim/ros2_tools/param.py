"""`auv-sil param list|describe|get|set`: what `ros2 param list|describe|get|set` do, for the user
whose ROS 2 comes from PyPI (no ros2 CLI), over a node's standard parameter services
(rclpy.parameter_client.AsyncParameterClient).

`connect` finds the node on its ROS domain and yields a `Remote` (`connect_all`: one for every
node there that has parameter services, as `ros2 param list` without a node lists them); each
request is a function of it that returns what the node answered, or raises: a ConfigError naming the parameter or
the value (an unknown name, a value not of the declared type: exit status 2 on the command
line), or NodeNotFound naming the node and the domain (no such node, or it did not answer,
within the timeout: exit status 1). A value to set is read as YAML, as `ros2 param set` reads
it, then converted to the type the node declared (auv_sim.ros2_tools.param_text.parse_value);
whether the node takes it is the node's to say (`SetParametersResult`). The lines `ros2 param`
prints are auv_sim.ros2_tools.param_text's.
"""

import os
import time
from contextlib import contextmanager
from dataclasses import dataclass

import rclpy
from rcl_interfaces.msg import ParameterValue
from rclpy.exceptions import NameValidationException
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter_client import AsyncParameterClient
from rclpy.signals import SignalHandlerOptions
from rclpy.validate_full_topic_name import validate_full_topic_name
from rclpy.validate_namespace import validate_namespace
from rclpy.validate_node_name import validate_node_name

from auv_msgs_py.core.params import ConfigError
from auv_msgs_py.ros.dds import DISCOVERY_TIMEOUT_S, use_sil_dds
from auv_msgs_py.ros.topics import VEHICLE_NAMESPACE
from auv_sim.ros2_tools.param_text import parse_value

CLIENT_NODE = "_auv_sil_param"      # the client's node, hidden (a leading underscore), + the process id
HIDDEN_PREFIX = "_"                 # rcl's hidden nodes, which `ros2 param list` leaves out
PARAMETER_SERVICE = "/list_parameters"      # the service every node with parameter services has
SETTLE_S = 0.5          # the domain's nodes with parameters unchanged this long: discovery has found them
POLL_S = 0.05


class NodeNotFound(ConfigError):
    """No node of that name answered on the domain within the timeout; the message names both."""


@dataclass
class Remote:
    """A node found on a ROS domain, and the client that talks to its parameter services.

    Attributes
    ----------
    name : str
        The node's fully qualified name ('/auv/mpc').
    domain_id : int
        The ROS domain it was found on.
    timeout : float
        Seconds each request waits for the node's answer.
    client : rclpy.parameter_client.AsyncParameterClient
        The parameter client, on this process's own node.
    executor : rclpy.executors.Executor
        The executor that spins the client's node until an answer comes.
    """

    name: str
    domain_id: int
    timeout: float
    client: AsyncParameterClient
    executor: SingleThreadedExecutor


def node_name(text):
    """A node's fully qualified name, checked by rcl's rules before any node exists.

    Parameters
    ----------
    text : str
        '/auv/mpc', or a relative name, taken in the vehicle's default namespace, where the graph's nodes are
        ('mpc' is '/auv/mpc'; `ros2 param` would take it in the root namespace, as '/mpc').

    Returns
    -------
    str
        The fully qualified name ('/auv/mpc').

    Raises
    ------
    ConfigError
        `text` is not a node name; the message names it, with rcl's reason.
    """
    full = text if text.startswith("/") else f"{VEHICLE_NAMESPACE}/{text}"
    namespace, _, name = full.rpartition("/")
    try:
        validate_namespace(namespace or "/")
        validate_node_name(name)
        validate_full_topic_name(full)      # a fully qualified node name is one ('//mpc' is not)
    except NameValidationException as exc:
        # rcl's reason, less its 'Invalid node name: ' (and 'topic' where the full name's check said it)
        reason = str(exc).splitlines()[0].split(": ", 1)[-1].rstrip(":").replace("topic name", "node name")
        raise ConfigError(f"NODE: expected a ROS 2 node name, got {text!r} ({reason})") from None
    return full


@contextmanager
def _client_node(domain_id):
    """This process's hidden client node on the domain, and the executor that spins it; ROS is shut down after."""
    use_sil_dds()           # this process's participant joins the graph's DDS settings (auv_msgs_py.ros.dds)
    context = rclpy.Context()
    rclpy.init(args=[], context=context, domain_id=domain_id, signal_handler_options=SignalHandlerOptions.NO)
    local = executor = None
    try:
        local = Node(f"{CLIENT_NODE}_{os.getpid()}", context=context, start_parameter_services=False)
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(local)
        yield local, executor
    finally:
        if executor is not None:
            executor.shutdown()
        if local is not None:
            local.destroy_node()
        rclpy.try_shutdown(context=context)


@contextmanager
def connect(node, domain_id=None, timeout=DISCOVERY_TIMEOUT_S):
    """Find `node` on the domain and yield a Remote to send it requests; ROS is shut down after.

    Parameters
    ----------
    node : str
        The node's name, as `node_name` takes it.
    domain_id : int, optional
        The ROS_DOMAIN_ID; None: the environment's.
    timeout : float
        Seconds to wait for the node and its parameter services, then for each answer.

    Yields
    ------
    Remote

    Raises
    ------
    ConfigError
        `node` is not a node name.
    NodeNotFound
        The node, or its parameter services, did not appear within `timeout`.
    """
    full = node_name(node)
    with _client_node(domain_id) as (local, executor):
        remote = Remote(full, local.context.get_domain_id(), timeout, AsyncParameterClient(local, full), executor)
        _wait_for(remote, local)
        yield remote


@contextmanager
def connect_all(domain_id=None, timeout=DISCOVERY_TIMEOUT_S):
    """Yield a Remote for every node on the domain that has parameter services, sorted as
    `ros2 param list` sorts them (by name); hidden nodes (a leading underscore) are left out.

    Without a daemon that already knows the graph, the domain's nodes are the ones discovery has
    found once their set has not changed for SETTLE_S.

    Parameters
    ----------
    domain_id : int, optional
        The ROS_DOMAIN_ID; None: the environment's.
    timeout : float
        Seconds to wait for the first node with parameters, then for each node's services and answers.

    Yields
    ------
    list of Remote

    Raises
    ------
    NodeNotFound
        No node with parameter services appeared within `timeout`, or one's services vanished.
    """
    with _client_node(domain_id) as (local, executor):
        domain = local.context.get_domain_id()
        names = _nodes_with_parameters(local, executor, timeout, domain)
        remotes = [Remote(name, domain, timeout, AsyncParameterClient(local, name), executor) for name in names]
        for remote in remotes:
            _wait_for(remote, local)
        yield remotes


def _nodes_with_parameters(local, executor, timeout, domain):
    """The fully qualified names of the domain's visible nodes that have parameter services, once settled."""
    deadline = time.monotonic() + timeout
    found, settled_at = set(), None
    while True:
        now = set()
        for service, _ in local.get_service_names_and_types():
            node = service.removesuffix(PARAMETER_SERVICE)
            if node != service and node and not node.rpartition("/")[2].startswith(HIDDEN_PREFIX):
                now.add(node)
        if now != found:
            found, settled_at = now, time.monotonic()
        elif found and time.monotonic() - settled_at >= SETTLE_S:
            break
        if time.monotonic() >= deadline:
            if found:
                break
            raise NodeNotFound(f"no node with parameters on ROS domain {domain} within {timeout:g} s "
                               f"(is the graph running there? `auv-sil run --domain-id {domain}`)")
        executor.spin_once(timeout_sec=POLL_S)
    return sorted(found, key=lambda full: (full.rpartition("/")[2], full))     # ros2's order: by the bare name


def _wait_for(remote, local):
    """Spin until the node is in the graph and its parameter services are matched; NodeNotFound after the timeout."""
    namespace, _, name = remote.name.rpartition("/")
    deadline = time.monotonic() + remote.timeout
    while True:
        present = (name, namespace or "/") in local.get_node_names_and_namespaces()
        if present and remote.client.services_are_ready():
            return
        if time.monotonic() >= deadline:
            break
        remote.executor.spin_once(timeout_sec=POLL_S)
    if present:
        raise NodeNotFound(f"node {remote.name} is on ROS domain {remote.domain_id}, but its parameter services "
                           f"did not appear within {remote.timeout:g} s")
    raise NodeNotFound(f"no node {remote.name} on ROS domain {remote.domain_id} within {remote.timeout:g} s "
                       f"(is the graph running there? `auv-sil run --domain-id {remote.domain_id}`; "
                       "its nodes are /auv/plant, /auv/guidance and /auv/mpc, in the vehicle's namespace)")


def _answer(remote, future, request):
    """The response of a request's future, once the node has answered; NodeNotFound after the timeout."""
    remote.executor.spin_until_future_complete(future, timeout_sec=remote.timeout)
    if not future.done():
        future.cancel()
        raise NodeNotFound(f"node {remote.name} on ROS domain {remote.domain_id} did not answer {request} "
                           f"within {remote.timeout:g} s")
    if future.exception() is not None:
        raise NodeNotFound(f"node {remote.name} on ROS domain {remote.domain_id}: {request} failed: "
                           f"{future.exception()}")
    return future.result()


def _unknown(remote, name):
    return ConfigError(f"{name}: no such parameter on node {remote.name} "
                       f"(`auv-sil param list {remote.name}` lists them)")


def list_parameters(remote):
    """Every parameter name the node has declared, sorted (`ros2 param list NODE`).

    Parameters
    ----------
    remote : Remote

    Returns
    -------
    list of str
    """
    response = _answer(remote, remote.client.list_parameters(), "list_parameters")
    return sorted(response.result.names)


def describe_parameters(remote, names):
    """The node's descriptors of `names` (type, description, read-only, ranges), in that order.

    Parameters
    ----------
    remote : Remote
    names : list of str

    Returns
    -------
    list of rcl_interfaces.msg.ParameterDescriptor

    Raises
    ------
    ConfigError
        A name the node has not declared (it answers none of them then), naming the first.
    """
    if not names:
        return []
    descriptors = _answer(remote, remote.client.describe_parameters(list(names)), "describe_parameters").descriptors
    if len(descriptors) != len(names):
        known = set(list_parameters(remote))
        raise _unknown(remote, next((n for n in names if n not in known), names[0]))
    return list(descriptors)


def get_parameter(remote, name):
    """The parameter's value, as the node holds it now.

    Parameters
    ----------
    remote : Remote
    name : str
        The dotted name ('mpc.q').

    Returns
    -------
    rcl_interfaces.msg.ParameterValue
        Of type PARAMETER_NOT_SET for a parameter declared without a value (a vehicle description's
        optional key the vehicle file does not set): rclpy answers it as it answers an undeclared name,
        with no value, which the node's list tells apart.

    Raises
    ------
    ConfigError
        The node has declared no parameter `name`.
    """
    values = _answer(remote, remote.client.get_parameters([name]), "get_parameters").values
    if len(values) == 1:
        return values[0]
    if name in list_parameters(remote):
        return ParameterValue()         # declared, not set: value_text's "Parameter not set."
    raise _unknown(remote, name)


def set_parameter(remote, name, text):
    """Set one parameter from its text (`parse_value`, against the type the node describes).

    Parameters
    ----------
    remote : Remote
    name : str
        The dotted name ('mpc.q').
    text : str
        The value, YAML ('[5, 5, 5, 1, 1, 1]').

    Returns
    -------
    rcl_interfaces.msg.SetParametersResult
        What the node said: `successful`, and its `reason` (why it refused: read-only, out of
        range, what its on-set callback says).

    Raises
    ------
    ConfigError
        The node has declared no parameter `name`, or the value is not of its type.
    """
    descriptor, = describe_parameters(remote, [name])
    parameter = parse_value(name, text, descriptor.type)
    return _answer(remote, remote.client.set_parameters([parameter]), "set_parameters").results[0]
