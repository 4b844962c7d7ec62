"""`auv-sil echo` prints a topic of the running graph as YAML; a topic name (or count) that is
none is refused by `echo` and `record` before ROS starts, and a relative one is the root's."""

import os
import subprocess
import sys

import pytest
import rclpy
from rclpy.node import Node

from auv_sim.cli import main
from auv_sim.graph.bringup import Graph
from auv_sim.ros2_tools.topic import ECHO_NODE, topic_name
from auv_sim.sil.scenario import load_scenario


def short_run(mission, **simulation):
    return load_scenario("paper", {"guidance": {"mission_file": str(mission)}, "simulation": simulation})


def test_echo_prints_a_topic_as_yaml(short_mission, domain_id):
    env = dict(os.environ, FASTDDS_BUILTIN_TRANSPORTS="SHM")
    echo = subprocess.Popen([os.path.join(os.path.dirname(sys.executable), "auv-sil"), "echo",
                             "/auv/mission_status", "--count", "1", "--domain-id", str(domain_id)],
                            env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    with Graph(short_run(short_mission, t_max_s=120.0), domain_id=domain_id) as graph:
        graph.spin_until(lambda: echo.poll() is not None, 60.0)
    output, errors = echo.communicate(timeout=30)
    assert echo.returncode == 0, errors
    assert "name: /auv/guidance" in output and "key: active" in output and output.rstrip().endswith("---")


@pytest.fixture
def no_ros(monkeypatch):
    """rclpy.init and Node made to fail the test: a refusal must come before ROS starts (no
    discovery wait, no node)."""
    def started(*args, **kwargs):
        raise AssertionError("ROS was started before the input was refused")
    monkeypatch.setattr(rclpy, "init", started)
    monkeypatch.setattr(Node, "__init__", started)


BAD_TOPIC_OR_COUNT = {
    "not a name": (["echo", "not a topic!"], "TOPIC: expected a ROS 2 topic name, got 'not a topic!' (topic name "
                                             "must not contain characters other than alphanumerics"),
    "negative count": (["echo", "--count", "-1", "/auv/odometry"], "--count: expected at least 1, got -1"),
    "zero count": (["echo", "/auv/odometry", "--count", "0"], "--count: expected at least 1, got 0"),
    "repeated slash": (["echo", "/auv//odom"], "TOPIC: expected a ROS 2 topic name, got '/auv//odom' (topic name "
                                               "must not contain repeated '/')"),
    "trailing slash": (["echo", "/auv/odom/"], "got '/auv/odom/' (topic name must not end with a forward slash)"),
    "token from a digit": (["echo", "/auv/2odom"], "got '/auv/2odom' (topic name token must not start with a number)"),
    "unbalanced brace": (["echo", "/auv/{node"], "got '/auv/{node' (topic name must not have unmatched"),
    "empty": (["echo", ""], "got '' (topic name must not be empty string)"),
    "record: not a name": (["record", "/auv/odom", "bad topic", "--bag", "refused"],
                           "TOPIC: expected a ROS 2 topic name, got 'bad topic'"),
}


@pytest.mark.parametrize("case", BAD_TOPIC_OR_COUNT)
def test_echo_and_record_refuse_a_bad_topic_or_count_before_ros_starts(case, no_ros, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    argv, named = BAD_TOPIC_OR_COUNT[case]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith("auv-sil: error: ") and named in err and err.count("\n") == 1, err
    assert not (tmp_path / "bags").exists()         # record made no bag either


def test_a_relative_topic_name_is_the_root_namespaces():
    assert topic_name("auv/odom", "TOPIC", ECHO_NODE) == "/auv/odom"
    assert topic_name("/auv/odom", "TOPIC", ECHO_NODE) == "/auv/odom"
    assert topic_name("~/odom", "TOPIC", ECHO_NODE) == f"/{ECHO_NODE}/odom"
