"""`auv-sil param list|describe|get|set` against the graph's nodes, over their standard parameter services.

The nodes run in this process, on the test's domain, in a context and executor of their own
(spun by a thread); the plant holds t_0 (more odometry subscribers asked for than there are), so
no loop runs and every parameter keeps the value the `paper` preset gives it. The command line
runs in-process (`auv_sim.cli.main`, a context of its own) or, where the exit status of the
process is what is checked, as a subprocess.
"""

import os
import signal
import subprocess
import sys
import threading
import time

import pytest
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.signals import SignalHandlerOptions

from auv_guidance.guidance_node import GuidanceNode
from auv_mpc.mpc_node import MpcNode
from auv_msgs_py.ros.lifecycle import bring_up
from auv_msgs_py.ros.parameters import describe
from auv_sim.cli import main
from auv_sim.cli.parser import build_parser
from auv_sim.cli.statuses import EXIT_BAD_INPUT, EXIT_COMPLETE, EXIT_INCOMPLETE, EXIT_SIGNAL_BASE
from auv_sim.graph.node_parameters import ros_parameters
from auv_sim.plant_node import PlantNode
from auv_sim.ros2_tools.param import DISCOVERY_TIMEOUT_S, node_name
from auv_sim.sil.scenario import load_scenario

AUV_SIL = os.path.join(os.path.dirname(sys.executable), "auv-sil")


@pytest.fixture
def graph_nodes(domain_id):
    """The plant, guidance and MPC nodes spinning in-process on the test's domain, the loop held at t_0."""
    context = rclpy.Context()
    rclpy.init(args=[], context=context, domain_id=domain_id, signal_handler_options=SignalHandlerOptions.NO)
    executor = SingleThreadedExecutor(context=context)
    nodes, stop = {}, threading.Event()
    thread = threading.Thread(target=lambda: [executor.spin_once(timeout_sec=0.05) for _ in iter(stop.is_set, True)])
    try:
        # More odometry subscribers than the graph will ever have: the plant holds t_0.
        nodes["plant"] = bring_up(PlantNode(context=context,
                                            parameter_overrides=[Parameter("sil.min_subscribers", value=1000)]))
        nodes["guidance"] = bring_up(GuidanceNode(context=context))
        nodes["mpc"] = bring_up(MpcNode(context=context))
        for node in nodes.values():
            executor.add_node(node)
        thread.start()
        yield nodes
    finally:
        stop.set()
        if thread.is_alive():
            thread.join(timeout=10)
        for node in nodes.values():
            node.destroy_node()
        executor.shutdown()
        rclpy.try_shutdown(context=context)


def param(capsys, domain_id, *argv):
    """`auv-sil param ...` in-process on the domain: (exit status, stdout, stderr)."""
    status = main(["param", *argv, "--domain-id", str(domain_id)])
    out, err = capsys.readouterr()
    return status, out, err


def paper_value(name):
    """The `paper` preset's value of a parameter, typed as the nodes declare it."""
    return ros_parameters(load_scenario("paper"))[name]


def test_list_prints_each_of_the_nodes_parameters_sorted_one_a_line(graph_nodes, domain_id, capsys):
    status, out, err = param(capsys, domain_id, "list", "/auv/mpc")
    assert status == EXIT_COMPLETE, err
    lines = out.splitlines()
    assert all(line.startswith("  ") for line in lines)        # as `ros2 param list /auv/mpc` prints them
    names = [line.strip() for line in lines]
    assert names == sorted(names)
    assert {"mpc.q", "mpc.r", "mpc.d_bar", "sample_time_s", "input_bound", "use_sim_time"} <= set(names)
    assert set(names) == set(graph_nodes["mpc"].list_parameters([], 0).names)
    status, out, err = param(capsys, domain_id, "list", "/auv/guidance")
    assert status == EXIT_COMPLETE, err
    assert "  guidance.circle_of_acceptance_m" in out.splitlines() and "  mpc.q" not in out.splitlines()


def test_list_describe_gives_each_parameters_type_read_only_flag_and_description(graph_nodes, domain_id, capsys):
    status, out, err = param(capsys, domain_id, "list", "/auv/mpc", "--describe")
    assert status == EXIT_COMPLETE, err
    blocks = {}             # name: the block's lines
    for line in out.splitlines():
        if line.startswith("Parameter name: "):
            lines = blocks[line.removeprefix("Parameter name: ")] = []
        lines.append(line)
    assert set(blocks) == set(graph_nodes["mpc"].list_parameters([], 0).names)
    q = blocks["mpc.q"]
    assert q[1:4] == ["  Type: double array", f"  Description: {describe('mpc.q')}", "  Constraints:"]
    assert q[4] in ("    Read only: true", "    Read only: false")
    sample_time = blocks["sample_time_s"]
    assert "  Type: double" in sample_time and "    Read only: true" in sample_time
    assert any(line.startswith("    Min value: ") for line in sample_time)
    assert "  Type: integer" in blocks["mpc.horizon"]
    assert "  Type: string" in blocks["mpc.solver"]
    assert "  Type: boolean" in blocks["controller.observer.enabled"]


def node_blocks(out):
    """{node: its indented lines} of what `ros2 param list` prints without a node, the headers in order."""
    blocks = {}
    for line in out.splitlines():
        if not line.startswith("  "):
            assert line.endswith(":"), line
            lines = blocks[line.removesuffix(":")] = []
        else:
            lines.append(line)
    return blocks


def test_list_without_a_node_lists_every_nodes_parameters_under_its_name(graph_nodes, domain_id, capsys):
    status, out, err = param(capsys, domain_id, "list")
    assert status == EXIT_COMPLETE, err
    blocks = node_blocks(out)
    # Every node with parameter services, sorted by name (this test's hidden client node is not one).
    assert list(blocks) == ["/auv/guidance", "/auv/mpc", "/auv/plant"]
    for name, node in graph_nodes.items():
        assert blocks[f"/auv/{name}"] == [f"  {n}" for n in sorted(node.list_parameters([], 0).names)]
    status, single, err = param(capsys, domain_id, "list", "/auv/mpc")
    assert status == EXIT_COMPLETE, err
    assert single.splitlines() == blocks["/auv/mpc"]        # a node's own listing: the same lines, no header


def test_list_filter_keeps_the_names_its_regular_expression_matches_from_their_start(graph_nodes, domain_id,
                                                                                  capsys):
    status, out, err = param(capsys, domain_id, "list", "--filter", r"mpc\.(q|r)$|use_sim_time")
    assert status == EXIT_COMPLETE, err
    assert node_blocks(out) == {"/auv/guidance": ["  use_sim_time"],
                                "/auv/mpc": ["  mpc.q", "  mpc.r", "  use_sim_time"], "/auv/plant": ["  use_sim_time"]}
    status, out, err = param(capsys, domain_id, "list", "--filter", r"waves\.seed")
    assert status == EXIT_COMPLETE, err
    assert out == "/auv/plant:\n  waves.seed\n"         # a node none of whose names match has no header
    status, out, err = param(capsys, domain_id, "list", "/auv/mpc", "--filter", "mpc.hori")
    assert status == EXIT_COMPLETE, err
    assert out == "  mpc.horizon\n"
    status, out, err = param(capsys, domain_id, "list", "/auv/mpc", "--filter", "q$")      # re.match: from the start
    assert status == EXIT_COMPLETE and out == "", err


def test_describe_prints_the_descriptor_the_node_declared_as_ros2_param_describe_does(graph_nodes, domain_id,
                                                                                      capsys):
    status, out, err = param(capsys, domain_id, "describe", "/auv/mpc", "sample_time_s", "mpc.q")
    assert status == EXIT_COMPLETE, err
    sample_time, q = graph_nodes["mpc"].describe_parameters(["sample_time_s", "mpc.q"])
    assert sample_time.read_only and not q.read_only        # read-only unless the schema declares it dynamic
    [time_range] = sample_time.floating_point_range
    assert out == "\n".join([
        "Parameter name: sample_time_s", "  Type: double", f"  Description: {describe('sample_time_s')}",
        "  Constraints:", "    Read only: true",
        f"    Min value: {time_range.from_value}", f"    Max value: {time_range.to_value}",
        f"    Additional constraints: {sample_time.additional_constraints}",
        # ros2 param describe says "Read only" of a read-only parameter only.
        "Parameter name: mpc.q", "  Type: double array", f"  Description: {describe('mpc.q')}",
        "  Constraints:", f"    Additional constraints: {q.additional_constraints}",
    ]) + "\n"
    # `list --describe` states the flag either way, as it did: the writable weight is "false".
    status, out, err = param(capsys, domain_id, "list", "/auv/mpc", "--describe", "--filter", r"mpc\.q$")
    assert status == EXIT_COMPLETE, err
    assert "    Read only: false" in out.splitlines() and "    Read only: true" not in out.splitlines()


@pytest.mark.parametrize("node, name, label", [
    ("/auv/mpc", "mpc.q", "Double values are:"),
    ("/auv/mpc", "sample_time_s", "Double value is:"),
    ("/auv/mpc", "mpc.horizon", "Integer value is:"),
    ("/auv/mpc", "mpc.solver", "String value is:"),
    ("/auv/mpc", "controller.observer.enabled", "Boolean value is:"),
    ("/auv/guidance", "guidance.circle_of_acceptance_m", "Double value is:"),
    ("/auv/plant", "waves.seed", "Integer value is:"),
])
def test_get_prints_the_value_the_preset_gives_as_ros2_param_get_does(graph_nodes, domain_id, capsys, node, name,
                                                                       label):
    status, out, err = param(capsys, domain_id, "get", node, name)
    assert status == EXIT_COMPLETE, err
    assert out == f"{label} {paper_value(name)}\n"


def test_a_vehicle_descriptions_key_the_file_leaves_out_is_declared_and_not_set(graph_nodes, domain_id, capsys):
    """The Naminow-D sets no linear damping: the key is listed, described as a double array, and `get` says
    "Parameter not set." as `ros2 param get` does (rclpy answers no value, as for an undeclared name)."""
    status, out, err = param(capsys, domain_id, "get", "/auv/plant", "vehicle.linear_damping")
    assert (status, out) == (EXIT_COMPLETE, "Parameter not set.\n"), err
    status, out, err = param(capsys, domain_id, "describe", "/auv/mpc", "vehicle.actuators.thruster_max_forward_n")
    assert status == EXIT_COMPLETE and "  Type: double array" in out.splitlines(), err
    status, out, err = param(capsys, domain_id, "list", "/auv/plant", "--filter", r"vehicle\.actuators\.")
    assert status == EXIT_COMPLETE and "  vehicle.actuators.kind" in out.splitlines(), err


def test_set_of_a_read_only_parameter_exits_2_with_the_nodes_reason(graph_nodes, domain_id, capsys):
    status, out, err = param(capsys, domain_id, "set", "/auv/mpc", "sample_time_s", "0.2")
    assert status == EXIT_BAD_INPUT
    assert out == ""
    assert err == "Setting parameter failed: Trying to set a read-only parameter: sample_time_s.\n"
    assert graph_nodes["mpc"].get_parameter("sample_time_s").value == paper_value("sample_time_s")


@pytest.mark.parametrize("verb", [["get"], ["set"], ["describe"]])
def test_an_unknown_parameter_exits_2_naming_it(graph_nodes, domain_id, capsys, verb):
    value = ["1.0"] if verb == ["set"] else []
    status, out, err = param(capsys, domain_id, *verb, "/auv/mpc", "mpc.no_such_weight", *value)
    assert status == EXIT_BAD_INPUT and out == ""
    assert err == ("auv-sil: error: mpc.no_such_weight: no such parameter on node /auv/mpc "
                   "(`auv-sil param list /auv/mpc` lists them)\n")


def test_a_value_not_of_the_declared_type_exits_2_before_it_is_sent(graph_nodes, domain_id, capsys):
    status, out, err = param(capsys, domain_id, "set", "/auv/mpc", "mpc.horizon", "3.5")
    assert status == EXIT_BAD_INPUT and out == ""
    assert err == "auv-sil: error: mpc.horizon: expected an integer (the parameter's declared type), got '3.5'\n"
    assert graph_nodes["mpc"].get_parameter("mpc.horizon").value == paper_value("mpc.horizon")


# The next two need the nodes' dynamic parameters (mpc.q, mpc.r, ... writable, checked by the
# node's on-set callback); until then mpc.q is read-only and the first fails.
def test_set_of_a_dynamic_parameter_takes_the_value_converted_to_its_type(graph_nodes, domain_id, capsys):
    status, out, err = param(capsys, domain_id, "set", "/auv/mpc", "mpc.q", "[5, 5, 5, 1, 1, 1]")   # integers: doubles
    assert status == EXIT_COMPLETE, err
    assert out == "Set parameter successful\n"
    status, out, err = param(capsys, domain_id, "get", "/auv/mpc", "mpc.q")
    assert status == EXIT_COMPLETE, err
    assert out == "Double values are: [5.0, 5.0, 5.0, 1.0, 1.0, 1.0]\n"


def test_set_of_a_value_the_node_refuses_exits_2_with_its_reason(graph_nodes, domain_id, capsys):
    status, out, err = param(capsys, domain_id, "set", "/auv/mpc", "mpc.r", "[0, 0, 0, 0, 0, 0]")
    assert status == EXIT_BAD_INPUT and out == ""
    assert err.startswith("Setting parameter failed: ") and "mpc.r" in err and err.count("\n") == 1, err
    assert list(graph_nodes["mpc"].get_parameter("mpc.r").value) == paper_value("mpc.r")


def test_a_node_that_is_not_there_exits_1_within_the_timeout_naming_it_and_the_domain(domain_id):
    started = time.monotonic()
    done = subprocess.run([AUV_SIL, "param", "get", "mpc", "mpc.q", "--domain-id", str(domain_id), "--timeout", "2"],
                          env=dict(os.environ, FASTDDS_BUILTIN_TRANSPORTS="SHM"), capture_output=True, text=True,
                          timeout=60)
    elapsed = time.monotonic() - started
    assert done.returncode == EXIT_INCOMPLETE, done.stderr
    assert done.stdout == ""
    assert done.stderr.startswith(f"auv-sil: error: no node /auv/mpc on ROS domain {domain_id} within 2 s"), done.stderr
    assert "Traceback" not in done.stderr and done.stderr.count("\n") == 1
    assert 2.0 <= elapsed < 2.0 + 15.0         # the wait, and the interpreter's and rclpy's start under load


def test_a_closed_output_ends_the_command_without_a_traceback(graph_nodes, domain_id):
    process = subprocess.Popen([AUV_SIL, "param", "list", "/auv/mpc", "--describe", "--domain-id", str(domain_id)],
                               env=dict(os.environ, FASTDDS_BUILTIN_TRANSPORTS="SHM"), stdout=subprocess.PIPE,
                               stderr=subprocess.PIPE, text=True)
    process.stdout.close()          # `| head` that has read all it wanted, before the first line
    try:
        err = process.stderr.read()
        assert process.wait(timeout=60) == EXIT_SIGNAL_BASE + signal.SIGPIPE     # as a tool SIGPIPE ends
    finally:
        if process.poll() is None:
            process.kill()
            process.wait()
    assert "Traceback" not in err and "Exception ignored" not in err, err


@pytest.fixture
def no_ros(monkeypatch):
    """rclpy.init and Node made to fail the test: a refusal must come before ROS starts."""
    def started(*args, **kwargs):
        raise AssertionError("ROS was started before the input was refused")
    monkeypatch.setattr(rclpy, "init", started)
    monkeypatch.setattr(Node, "__init__", started)


@pytest.mark.parametrize("argv, named", [
    (["list", "1mpc"], "NODE: expected a ROS 2 node name, got '1mpc' (node name must not start with a number)"),
    (["get", "mpc/", "mpc.q"], "NODE: expected a ROS 2 node name, got 'mpc/' (node name must not be empty)"),
    (["get", "//mpc", "mpc.q"], "NODE: expected a ROS 2 node name, got '//mpc'"),
    (["set", "mpc", "mpc.q", "1", "--timeout", "0"], "--timeout: expected a positive number of seconds, got 0"),
    (["list", "--filter", "mpc.(q"], "--filter: expected a regular expression, got 'mpc.(q' (missing ), "
                                     "unterminated subpattern at position 4)"),
    (["list", "--timeout", "-1"], "--timeout: expected a positive number of seconds, got -1"),
    (["describe", "1mpc", "mpc.q"], "NODE: expected a ROS 2 node name, got '1mpc'"),
])
def test_a_bad_node_name_or_timeout_is_refused_before_ros_starts(no_ros, capsys, argv, named):
    assert main(["param", *argv]) == EXIT_BAD_INPUT
    err = capsys.readouterr().err
    assert err.startswith("auv-sil: error: ") and named in err and err.count("\n") == 1, err


def test_the_command_lines_default_timeout_is_the_clients():
    for command in (["list", "mpc"], ["list"], ["describe", "mpc", "mpc.q"], ["get", "mpc", "mpc.q"],
                    ["set", "mpc", "mpc.q", "1"]):
        assert build_parser().parse_args(["param", *command]).timeout == DISCOVERY_TIMEOUT_S
    assert node_name("mpc") == node_name("/auv/mpc") == "/auv/mpc"     # relative: in the vehicle's default namespace
    assert node_name("/mpc") == "/mpc"
