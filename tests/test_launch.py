"""`ros2 launch auv_sim sil.launch.py` with Jazzy's own launch, after a colcon build: each argument
reaches the nodes (the launched graph flies the plain loop's trajectory of its preset, seed and
mission), record:=true writes a bag the report reads, and the launched graph ends by itself.

Where launch_ros is not importable (the pip-only install: PyPI carries no ROS launch) the module is
skipped, saying so; `make ros2-tools` (.ci/install-ros2-tools) installs it, with the ros2 command
line, into the venv, and a ROS 2 Jazzy install has it.
"""

import os
import shutil
import signal
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest
import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.executors import SingleThreadedExecutor
from rclpy.signals import SignalHandlerOptions

from auv_msgs_py.ros.conversions import mission_progress_from_values, stamp_ns
from auv_msgs_py.ros.qos import LATCHED_QOS
from auv_msgs_py.ros.topics import MISSION_STATUS
from auv_sim.recording.report import load_run, make_report
from auv_sim.sil.scenario import load_scenario
from auv_sim.sil.simulation import simulate

ROOT = Path(__file__).resolve().parents[1]
ROS2 = shutil.which("ros2", path=f"{Path(sys.executable).parent}{os.pathsep}{os.environ.get('PATH', '')}")


def why_no_ros2_launch():
    """Why `ros2 launch` cannot run here, or None: launch_ros must import in this interpreter (in a
    process of its own: launch sets the logging module's logger class) and the ros2 command be there."""
    imported = subprocess.run([sys.executable, "-c", "import launch_ros.actions"], capture_output=True, text=True,
                              timeout=60)
    if imported.returncode != 0:
        error = (imported.stderr.strip().splitlines() or ["no error printed"])[-1]
        return (f"launch_ros is not importable ({error}): PyPI carries no ROS 2 launch; a ROS 2 Jazzy "
                "install has it, or `make ros2-tools` installs it into the venv")
    if ROS2 is None:
        return "launch_ros is importable but no `ros2` command is on PATH"
    return None


WHY_NO_ROS2_LAUNCH = why_no_ros2_launch()
MISSION_TIMEOUT_S = 240.0       # wall time for the short mission, start-up included, on a loaded machine
ENDS_WITHIN_S = 15.0            # wall time from guidance's "mission complete" to the launch's own end
STOP_TIMEOUT_S = 30.0           # for the launch to stop its processes on SIGINT (it escalates after 5 s)

pytestmark = pytest.mark.skipif(WHY_NO_ROS2_LAUNCH is not None, reason=str(WHY_NO_ROS2_LAUNCH))

QUIET_S = 3.0                   # wall time an unconfigured launch is watched for flying nothing
LIFECYCLE_TIMEOUT_S = 60.0      # for one `ros2 lifecycle` command, discovery included
# (preset, seed, bag:= or None for the launch file's default, bags/<preset>-<seed>-launch, unconfigured:=true)
CASES = {"paper-seed-1-default-bag": ("paper", 1, None, False), "tuned-seed-2-bag-dir": ("tuned", 2, "flown", False),
         # its vehicle file to the plant and the MPC, the preset without vehicle_file to every node
         "bluerov2-seed-3": ("bluerov2", 3, "rov", False),
         # every node left unconfigured until `ros2 lifecycle set` brings it up
         "paper-unconfigured": ("paper", 4, "managed", True)}
NODES = ("plant", "guidance", "mpc")


@pytest.fixture(scope="module")
def workspace(tmp_path_factory):
    """A colcon build of src/ into a directory of its own (build, install and log bases in it)."""
    base = tmp_path_factory.mktemp("colcon")
    colcon = Path(sys.executable).parent / "colcon"
    done = subprocess.run([str(colcon if colcon.exists() else shutil.which("colcon")), "--log-base", str(base / "log"),
                           "build", "--base-paths", str(ROOT / "src"), "--build-base", str(base / "build"),
                           "--install-base", str(base / "install")],
                          cwd=base, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stdout + done.stderr
    return base


@dataclass
class LaunchedRun:
    preset: str
    seed: int
    mission: Path
    bag: Path
    output: str
    returncode: int
    ended_by_itself: bool       # by ENDS_WITHIN_S after the mission's end, with no signal sent
    # unconfigured:=true: what `ros2 lifecycle` saw and did, and the mission statuses heard before activation
    lifecycle: dict = None


class MissionStatus:
    """Guidance's newest /auv/mission_status, heard in a context of the test's own."""

    def __init__(self, domain_id):
        self.complete = False
        self.heard = 0
        self.context = rclpy.Context()
        rclpy.init(args=[], context=self.context, domain_id=domain_id, signal_handler_options=SignalHandlerOptions.NO)
        self.node = rclpy.create_node("launch_test_mission_status", context=self.context)
        self.node.create_subscription(DiagnosticArray, MISSION_STATUS, self._on_status, LATCHED_QOS)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)

    def _on_status(self, msg):
        self.heard += 1
        self.complete = mission_progress_from_values({kv.key: kv.value for kv in msg.status[0].values},
                                                     stamp_ns(msg.header.stamp)).complete

    def spin_until_complete(self, launch, timeout):
        """True once the mission is complete; False if the launch ended first or `timeout` passed."""
        deadline = time.monotonic() + timeout
        while not self.complete and launch.poll() is None and time.monotonic() < deadline:
            self.executor.spin_once(timeout_sec=0.1)
        return self.complete

    def spin(self, seconds):
        deadline = time.monotonic() + seconds
        while time.monotonic() < deadline:
            self.executor.spin_once(timeout_sec=0.1)

    def close(self):
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)


def start_launch(workspace, arguments, cwd, domain_id, log):
    """`ros2 launch auv_sim sil.launch.py ARGUMENTS` in the workspace's environment, in a process
    group of its own (so that whatever it started can be killed with it), its output into `log`."""
    command = ["bash", "-c", f'. "{workspace}/install/setup.sh" && exec "$0" "$@"', ROS2,
               "launch", "auv_sim", "sil.launch.py", *arguments]
    env = dict(os.environ, FASTDDS_BUILTIN_TRANSPORTS="SHM", ROS_DOMAIN_ID=str(domain_id),
               ROS_LOG_DIR=str(cwd / "ros-log"))
    return subprocess.Popen(command, cwd=cwd, env=env, stdin=subprocess.DEVNULL, stdout=log,
                            stderr=subprocess.STDOUT, start_new_session=True)


def ros2_lifecycle(workspace, domain_id, *arguments):
    """`ros2 lifecycle ARGUMENTS` as a user runs it (without a daemon, which would outlive the test), until the
    node is found (a node not yet discovered is "Node not found"); its output."""
    command = ["bash", "-c", f'. "{workspace}/install/setup.sh" && exec "$0" "$@"', ROS2, "lifecycle",
               arguments[0], "--no-daemon", "--spin-time", "2", *arguments[1:]]
    env = dict(os.environ, FASTDDS_BUILTIN_TRANSPORTS="SHM", ROS_DOMAIN_ID=str(domain_id))
    deadline = time.monotonic() + LIFECYCLE_TIMEOUT_S
    while True:
        done = subprocess.run(command, env=env, capture_output=True, text=True, timeout=LIFECYCLE_TIMEOUT_S)
        output = (done.stdout + done.stderr).strip()
        if "Node not found" not in output or time.monotonic() > deadline:
            return output


def bring_up(workspace, domain_id, status):
    """What a user does with an unconfigured graph: looks at its nodes' states, sees nothing fly, configures
    and activates each with `ros2 lifecycle set`; what they saw (the transitions' outputs, in order)."""
    seen = {"states": {name: ros2_lifecycle(workspace, domain_id, "get", f"/auv/{name}") for name in NODES}}
    status.spin(QUIET_S)
    seen["statuses heard"] = status.heard
    seen["configure"] = [ros2_lifecycle(workspace, domain_id, "set", f"/auv/{name}", "configure") for name in NODES]
    seen["after configure"] = {name: ros2_lifecycle(workspace, domain_id, "get", f"/auv/{name}") for name in NODES}
    status.spin(QUIET_S)
    seen["statuses heard inactive"] = status.heard
    seen["activate"] = [ros2_lifecycle(workspace, domain_id, "set", f"/auv/{name}", "activate") for name in NODES]
    return seen


def wait(process, timeout):
    """True if the process ended within `timeout` seconds."""
    try:
        process.wait(timeout=timeout)
    except subprocess.TimeoutExpired:
        return False
    return True


def group_alive(pgid):
    try:
        os.killpg(pgid, 0)
    except ProcessLookupError:
        return False
    return True


FLOWN = {}      # CASES' id -> its LaunchedRun: each case is launched once, whichever fixture asks for it first


@pytest.fixture(scope="module", params=list(CASES), ids=list(CASES))
def launched(request, workspace, tmp_path_factory, domain_ids):
    """Each case of CASES, launched (launch_case)."""
    return launch_case(request.param, workspace, tmp_path_factory, domain_ids)


@pytest.fixture(scope="module")
def unconfigured_launch(workspace, tmp_path_factory, domain_ids):
    """The case started with unconfigured:=true, launched (launch_case)."""
    return launch_case("paper-unconfigured", workspace, tmp_path_factory, domain_ids)


def launch_case(case, workspace, tmp_path_factory, domain_ids):
    """The launch file flown with record:=true on the short mission: it runs until guidance says the
    mission is complete, is given ENDS_WITHIN_S to end by itself, and is stopped with SIGINT if it
    has not; whatever of its process group is left after STOP_TIMEOUT_S is killed (and fails). With
    unconfigured:=true, `ros2 lifecycle` brings the nodes up first (bring_up)."""
    if case not in FLOWN:
        FLOWN[case] = _launch(*CASES[case], workspace, tmp_path_factory, domain_ids)
    return FLOWN[case]


def _launch(preset, seed, bag_argument, unconfigured, workspace, tmp_path_factory, domain_ids):
    cwd = tmp_path_factory.mktemp(f"launch-{preset}")
    mission = cwd / "short.yaml"        # as tests/conftest.py's short_mission: two waypoints, about 20 m
    mission.write_text("frame_id: map\nwaypoints:\n  - {name: P, x: 10.0, y: 4.0, z: -3.0}\n"
                       "  - {name: Q, x: 16.0, y: 12.0, z: -3.0}\n")
    arguments = [f"preset:={preset}", f"seed:={seed}", f"mission:={mission}", "record:=true"]
    if bag_argument is None:
        bag = cwd / "bags" / f"{preset}-{seed}-launch"
    else:
        bag = cwd / bag_argument
        arguments.append(f"bag:={bag}")
    if unconfigured:
        arguments.append("unconfigured:=true")
    domain_id = next(domain_ids)
    log_path = cwd / "launch.log"
    status = MissionStatus(domain_id)
    ended_by_itself, left_over, lifecycle = False, False, None
    with open(log_path, "w") as log:
        launch = start_launch(workspace, arguments, cwd, domain_id, log)
        try:
            if unconfigured:
                lifecycle = bring_up(workspace, domain_id, status)
            heard = status.spin_until_complete(launch, MISSION_TIMEOUT_S)
            # Ended (a graph that ends at the mission's end may do so before its last status is
            # heard here; one that ended early fails on its bag), or ends once the mission is over.
            ended_by_itself = launch.poll() is not None or heard and wait(launch, ENDS_WITHIN_S)
        finally:
            status.close()
            if launch.poll() is None:
                launch.send_signal(signal.SIGINT)       # as Ctrl-C: launch stops its processes, the bag is finalized
                wait(launch, STOP_TIMEOUT_S)
            deadline = time.monotonic() + STOP_TIMEOUT_S
            while group_alive(launch.pid) and time.monotonic() < deadline:
                time.sleep(0.1)
            if group_alive(launch.pid):
                left_over = True
                os.killpg(launch.pid, signal.SIGKILL)
                launch.wait(timeout=STOP_TIMEOUT_S)
    output = log_path.read_text()
    assert not left_over, "processes of the launch were left running (killed)\n" + output
    return LaunchedRun(preset, seed, mission, bag, output, launch.returncode, ended_by_itself, lifecycle)


def test_launch_flies_the_mission_of_its_arguments_into_a_bag_the_report_reads(launched):
    output = launched.output
    assert launched.returncode == 0, output
    assert "Traceback" not in output and "[ERROR]" not in output, output
    assert f"waves on, seed {launched.seed}" in output, output
    assert f"mission {launched.mission.name}: 2 waypoints" in output, output
    metrics = make_report(launched.bag)          # what `auv-sil report BAG` writes and prints
    assert (launched.bag / "report.md").is_file()
    assert metrics["mission_complete"], output
    assert metrics["waypoints_reached"] == 2
    assert not any(entry["count"] for entry in metrics["faults"].values()), metrics["faults"]
    # The preset, the seed and the mission reached the nodes: the plain loop of that scenario flies
    # the same trajectory, sample for sample, to the mission's end.
    flown, _ = load_run(launched.bag)
    plain = simulate(load_scenario(launched.preset, {"waves": {"seed": launched.seed},
                                                     "guidance": {"mission_file": str(launched.mission)}}))
    assert plain.complete and len(flown.eta) == len(plain.eta)
    np.testing.assert_allclose(np.array(flown.eta), np.array(plain.eta), rtol=0, atol=1e-9)
    np.testing.assert_allclose(np.array(flown.tau), np.array(plain.tau), rtol=0, atol=1e-9)


def test_launched_graph_ends_by_itself_at_mission_complete(launched):
    """The plant stops at the mission's end and, launched with sil.exit_at_end, ends its process; the launch
    then shuts the rest down (OnProcessExit -> Shutdown) and exits 0, with nobody's Ctrl-C."""
    assert launched.ended_by_itself, launched.output
    assert launched.returncode == 0, launched.output


def test_an_unconfigured_launch_flies_nothing_until_ros2_lifecycle_brings_its_nodes_up(unconfigured_launch):
    """unconfigured:=true starts every node unconfigured: `ros2 lifecycle get` says so, nothing is heard of the
    mission until the nodes are active, and once `ros2 lifecycle set` has configured and activated each, the graph
    flies the mission (the plain loop's trajectory: the tests above, on the same launch) and ends by itself."""
    seen = unconfigured_launch.lifecycle
    assert seen["states"] == dict.fromkeys(NODES, "unconfigured [1]"), seen
    assert seen["statuses heard"] == 0 and seen["statuses heard inactive"] == 0, seen
    assert seen["configure"] == ["Transitioning successful"] * len(NODES), seen
    assert seen["after configure"] == dict.fromkeys(NODES, "inactive [2]"), seen
    assert seen["activate"] == ["Transitioning successful"] * len(NODES), seen
