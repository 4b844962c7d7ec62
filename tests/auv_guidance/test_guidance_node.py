"""The guidance node keeps its mission's progress so that a restarted one carries on: the file
holds the progress behind a reference before that reference leaves, so a node killed at the
worst moment (its reference of the sample that reached a waypoint sent, nothing else) is
followed by one that sends, sample for sample, the same bytes as the uninterrupted node."""

import pytest
import rclpy
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Odometry
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter

from auv_guidance.core.progress import read_progress
from auv_guidance.guidance_node import GuidanceNode
from auv_msgs_py.core.params import ConfigError
from auv_msgs_py.ros.conversions import sample_ns
from auv_msgs_py.ros.qos import INPUT_QOS, STREAM_QOS
from auv_msgs_py.ros.topics import ODOM, REFERENCE
from auv_msgs_py.ros.wire import odometry_data, read_odometry, read_reference
from auv_sim.graph.bringup import ros_parameters


class Driver(Node):
    """Sends the paper run's odometry one sample at a time and keeps each reference's bytes."""

    def __init__(self, context):
        super().__init__("driver", context=context)
        self._odometry = self.create_publisher(Odometry, ODOM, STREAM_QOS)
        self.references = {}
        self.create_subscription(PoseStamped, REFERENCE, self._on_reference, INPUT_QOS, raw=True)

    def _on_reference(self, data):
        self.references[read_reference(data)[0]] = bytes(data)

    def fly(self, executor, samples):
        """Each (stamp, odometry bytes) in turn, the next once its reference is back; that reference's bytes."""
        sent = []
        for stamp, odometry in samples:
            self._odometry.publish(odometry)
            for _ in range(2000):
                if stamp in self.references:
                    break
                executor.spin_once(timeout_sec=0.01)
            sent.append(self.references.pop(stamp, None))
        return sent


@pytest.fixture
def graph(domain_id):
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=domain_id)
    executor = SingleThreadedExecutor(context=context)
    try:
        yield context, executor
    finally:
        executor.shutdown()
        rclpy.try_shutdown(context=context)


def test_a_guidance_killed_after_the_reference_that_reached_a_waypoint_is_carried_on_exactly(
        graph, paper_run, paper_scenario, tmp_path):
    context, executor = graph
    log, _ = paper_run
    dt = paper_scenario.sample_time
    reached_a = next(time for index, time in log.reached if index == 0)
    switch = int(round(reached_a / dt))                 # the sample that reached waypoint A
    samples = [(sample_ns(k, dt), odometry_data(log.eta[k], log.nu[k], sample_ns(k, dt)))
               for k in range(switch + 40)]
    progress_file = tmp_path / "progress.yaml"

    def guidance(**extra):
        parameters = {**ros_parameters(paper_scenario), **extra}
        node = GuidanceNode(context=context, parameter_overrides=[Parameter(n, value=v) for n, v in parameters.items()])
        executor.add_node(node)
        return node

    def kill(node):
        executor.remove_node(node)
        node.destroy_node()

    driver = Driver(context)
    executor.add_node(driver)
    uninterrupted = guidance()
    expected = driver.fly(executor, samples)
    kill(uninterrupted)
    assert None not in expected

    first = guidance(**{"guidance.progress_file": str(progress_file)})
    at_publish = {}                 # what the file held as each reference left the node
    publish = first._reference.publish

    def spy(data):
        at_publish[len(at_publish)] = read_progress(progress_file)
        publish(data)
    first._reference.publish = spy
    assert driver.fly(executor, samples[:switch + 1]) == expected[:switch + 1]
    kill(first)                     # right after the reference that reached A: its status may never have left
    mission = paper_scenario.mission
    first_pose = tuple(read_odometry(samples[0][1])[1])       # as the node decoded it
    assert all(p.mission == mission and p.first_pose_ned == first_pose for p in at_publish.values())
    assert [len(p.reached_at_ns) for p in at_publish.values()] == [0] * switch + [1]
    assert at_publish[switch].reached_at_ns == (sample_ns(switch, dt),)

    restarted = guidance(**{"guidance.progress_file": str(progress_file)})
    # The plant re-sends the newest sample to a new listener; then the loop goes on.
    assert driver.fly(executor, samples[switch:]) == expected[switch:]
    assert read_progress(progress_file).reached_at_ns == (sample_ns(switch, dt),)
    kill(restarted)


def test_a_bad_progress_file_stops_the_node_naming_the_file(graph, paper_scenario, tmp_path):
    context, _ = graph
    progress_file = tmp_path / "progress.yaml"
    progress_file.write_text("waypoints: []\nfirst_pose_ned: [0, 0, 0, 0, 0, 0]\nreached_at_ns: []\n")
    parameters = {**ros_parameters(paper_scenario), "guidance.progress_file": str(progress_file)}
    with pytest.raises(ConfigError, match=f"{progress_file}: waypoints: need at least one waypoint"):
        GuidanceNode(context=context, parameter_overrides=[Parameter(n, value=v) for n, v in parameters.items()])
