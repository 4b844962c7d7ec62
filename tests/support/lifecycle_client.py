"""A lifecycle manager for the tests: drives managed nodes over the standard lifecycle_msgs services, as
`ros2 lifecycle set` or Nav2's lifecycle manager does."""

import time

from lifecycle_msgs.msg import Transition
from lifecycle_msgs.srv import ChangeState, GetState
from rclpy.node import Node

from auv_msgs_py.ros.topics import VEHICLE_NAMESPACE

SERVICE_TIMEOUT_S = 30.0        # wall time a service may take to be discovered and to answer


def _full(node_name):
    return node_name if node_name.startswith("/") else f"{VEHICLE_NAMESPACE}/{node_name}"


class LifecycleClient(Node):
    """Calls `NODE/change_state` and `NODE/get_state`, NODE a fully qualified name or one of the vehicle's nodes in
    its default namespace ('mpc': /auv/mpc); `spin(done, timeout)` spins whatever executor holds it (and the nodes,
    if they are in-process) until done() or `timeout` seconds, True if done."""

    def __init__(self, context, spin, name="lifecycle_manager"):
        super().__init__(name, context=context)
        self._spin = spin
        self._service_clients = {}

    def change(self, node_name, transition):
        """Request the transition labelled `transition` ("configure", "activate", "deactivate", "cleanup",
        "shutdown") of `node_name`; its response's success."""
        return self._call(ChangeState, f"{_full(node_name)}/change_state",
                          ChangeState.Request(transition=Transition(label=transition))).success

    def state(self, node_name):
        """The label of the node's current state ("unconfigured", "inactive", "active", "finalized")."""
        return self._call(GetState, f"{_full(node_name)}/get_state", GetState.Request()).current_state.label

    def _call(self, service_type, service, request):
        client = self._service_clients.get(service)
        if client is None:
            client = self._service_clients[service] = self.create_client(service_type, service)
        deadline = time.monotonic() + SERVICE_TIMEOUT_S
        assert self._spin(client.service_is_ready, SERVICE_TIMEOUT_S), f"{service} never appeared"
        future = client.call_async(request)
        assert self._spin(future.done, max(0.0, deadline - time.monotonic())), f"{service} never answered"
        return future.result()
