"""The MPC node as a managed node, driven over the lifecycle services by a client: unconfigured and
inactive it publishes nothing; active it answers; deactivated it stops its output (free-running with one
zero wrench, in lockstep with none: the plant waits); a refused parameter fails the configure, naming it."""

import numpy as np
import pytest
from geometry_msgs.msg import PoseStamped, WrenchStamped
from lifecycle_client import LifecycleClient
from nav_msgs.msg import Odometry
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter

from auv_mpc.mpc_node import MpcNode
from auv_msgs_py.core.clock import sample_ns
from auv_msgs_py.ros.qos import INPUT_QOS, STREAM_QOS
from auv_msgs_py.ros.topics import ODOM, REFERENCE, WRENCH_CMD
from auv_msgs_py.ros.wire import odometry_data, read_wrench, reference_data
from auv_sim.graph.node_parameters import ros_parameters
from auv_sim.sil.scenario import load_scenario

SAMPLE_TIME = 0.1
QUIET_S = 1.0           # wall time a node that must publish nothing is watched for


class Rig:
    """An MPC node, a driver that sends it odometry and references and keeps its wrenches, and a lifecycle
    client, all on one executor."""

    def __init__(self, context, overrides):
        parameters = {**ros_parameters(load_scenario("paper")), **overrides}
        self.mpc = MpcNode(context=context, parameter_overrides=[Parameter(n, value=v) for n, v in parameters.items()])
        self.driver = Node("driver", context=context)
        self._odometry = self.driver.create_publisher(Odometry, ODOM, STREAM_QOS)
        self._reference = self.driver.create_publisher(PoseStamped, REFERENCE, STREAM_QOS)
        self.wrenches = []          # (stamp [ns], tau) as received
        self.driver.create_subscription(WrenchStamped, WRENCH_CMD, lambda data: self.wrenches.append(read_wrench(data)),
                                        INPUT_QOS, raw=True)
        self.executor = SingleThreadedExecutor(context=context)
        self.lifecycle = LifecycleClient(context, self.spin)
        for node in (self.mpc, self.driver, self.lifecycle):
            self.executor.add_node(node)

    def spin(self, done, timeout=10.0):
        for _ in range(int(timeout / 0.01)):
            if done():
                return True
            self.executor.spin_once(timeout_sec=0.01)
        return done()

    def send(self, k):
        """The reference and then the odometry of sample k (the vehicle at rest at the origin, the reference
        ahead): free-running the MPC solves on each odometry with the newest reference it holds."""
        stamp = sample_ns(k, SAMPLE_TIME)
        self._reference.publish(reference_data(np.array([5.0, 0.0, 1.0, 0.0, 0.0, 0.0]), stamp))
        if self.mpc.active:
            assert self.spin(lambda: self.mpc._reference is not None and self.mpc._reference[0] == stamp)
        self._odometry.publish(odometry_data(np.zeros(6), np.zeros(6), stamp))

    def matched(self):
        return self.spin(lambda: self._odometry.get_subscription_count() and self._reference.get_subscription_count()
                         and self.driver.count_publishers(WRENCH_CMD))

    def quiet(self):
        """No wrench comes while the rig spins QUIET_S."""
        heard = len(self.wrenches)
        self.spin(lambda: False, QUIET_S)
        return len(self.wrenches) == heard

    def close(self):
        self.executor.shutdown()
        for node in (self.mpc, self.driver, self.lifecycle):
            node.destroy_node()


@pytest.fixture
def rig(ros_context, request):
    rig = Rig(ros_context, request.param)
    yield rig
    rig.close()


@pytest.mark.parametrize("rig", [{"sil.lockstep": False}], indirect=True)
def test_free_running_the_mpc_answers_only_while_active_and_its_deactivation_sends_a_zero_wrench(rig):
    assert rig.lifecycle.state("mpc") == "unconfigured"
    assert rig.driver.count_publishers(WRENCH_CMD) == 0 and rig.driver.count_subscribers(ODOM) == 0
    assert rig.lifecycle.change("mpc", "configure") and rig.lifecycle.state("mpc") == "inactive"
    assert rig.matched()
    rig.send(0)
    assert rig.quiet()                              # configured, not active: nothing
    assert rig.lifecycle.change("mpc", "activate") and rig.lifecycle.state("mpc") == "active"
    rig.send(1)
    assert rig.spin(lambda: len(rig.wrenches) == 1)
    assert rig.wrenches[0][0] == sample_ns(1, SAMPLE_TIME) and np.any(rig.wrenches[0][1] != 0.0)
    assert rig.lifecycle.change("mpc", "deactivate") and rig.lifecycle.state("mpc") == "inactive"
    assert rig.spin(lambda: len(rig.wrenches) == 2)     # the thrusters stopped at once
    np.testing.assert_array_equal(rig.wrenches[1][1], np.zeros(6))
    rig.send(2)
    assert rig.quiet()
    assert rig.lifecycle.change("mpc", "activate")
    rig.send(3)
    assert rig.spin(lambda: len(rig.wrenches) == 3) and rig.wrenches[2][0] == sample_ns(3, SAMPLE_TIME)


@pytest.mark.parametrize("rig", [{}], indirect=True)
def test_in_lockstep_a_deactivated_mpc_sends_nothing_and_answers_the_held_sample_once_active(rig):
    for transition in ("configure", "activate"):
        assert rig.lifecycle.change("mpc", transition)
    assert rig.matched()
    rig.send(0)
    assert rig.spin(lambda: len(rig.wrenches) == 1)
    assert rig.lifecycle.change("mpc", "deactivate")
    rig.send(1)
    assert rig.quiet()                              # no zero wrench: the plant waits for the sample's answer
    assert rig.lifecycle.change("mpc", "activate")
    rig.send(1)                                     # the plant's and guidance's re-sends of the held sample
    held = sample_ns(1, SAMPLE_TIME)
    assert rig.spin(lambda: any(stamp == held for stamp, _ in rig.wrenches))
    assert all(not np.all(tau == 0.0) for _, tau in rig.wrenches)     # answers, never a zero wrench


@pytest.mark.parametrize("rig", [{}], indirect=True)
def test_cleanup_releases_the_publishers_and_subscriptions_and_a_new_configure_flies_again(rig):
    for transition in ("configure", "activate", "deactivate", "cleanup"):
        assert rig.lifecycle.change("mpc", transition), transition
    assert rig.lifecycle.state("mpc") == "unconfigured"
    assert rig.spin(lambda: rig.driver.count_publishers(WRENCH_CMD) == 0 and rig.driver.count_subscribers(ODOM) == 0)
    assert rig.mpc.get_parameter("mpc.horizon").value == 10        # declared still, read again by the configure
    for transition in ("configure", "activate"):
        assert rig.lifecycle.change("mpc", transition), transition
    assert rig.matched()
    rig.send(0)
    assert rig.spin(lambda: len(rig.wrenches) == 1)
    assert rig.lifecycle.change("mpc", "shutdown") and rig.lifecycle.state("mpc") == "finalized"
    assert rig.spin(lambda: rig.driver.count_publishers(WRENCH_CMD) == 0 and rig.driver.count_subscribers(ODOM) == 0)


@pytest.mark.parametrize(("rig", "named"), [
    ({"mpc.horizon": 0}, "mpc.horizon"),                                   # out of its declared range (rclpy's)
    ({"mpc.horizon": 3, "mpc.control_horizon": 5}, "mpc.control_horizon"),  # refused by the MPC's reader
    ({"controller.oracle": True}, "controller.oracle"),                     # refused by the node: no true plant
    ({"controller.thruster_telemetry": True}, "controller.thruster_telemetry"),  # the node takes no thruster report
], indirect=["rig"])
def test_a_refused_parameter_fails_the_configure_naming_it(rig, named, capfd):
    assert not rig.lifecycle.change("mpc", "configure")
    assert rig.lifecycle.state("mpc") == "unconfigured"
    assert named in rig.mpc.configure_error and "Traceback" not in rig.mpc.configure_error
    logged = capfd.readouterr().err            # the node's log, as its console (and /rosout) has it
    assert f"[auv.mpc]: configure refused: {rig.mpc.configure_error}" in logged and "Traceback" not in logged
    assert rig.driver.count_publishers(WRENCH_CMD) == 0 and rig.driver.count_subscribers(ODOM) == 0
    assert not rig.lifecycle.change("mpc", "configure")       # the same parameters, the same refusal
    assert rig.mpc.transition_exception is None
