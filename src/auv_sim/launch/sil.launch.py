"""The SIL graph for a ROS 2 Jazzy install: `ros2 launch auv_sim sil.launch.py [preset:=paper] [seed:=1]
[mission:=FILE] [record:=true] [bag:=DIR] [unconfigured:=true] [namespace:=auv]`.

The three nodes on the parameter files their packages install, as `auv-sil run --processes` starts them:
the plant owns time (it publishes /clock, so use_sim_time is false for it) and guidance and the MPC run on
that sim time. A preset's vehicle is the file its `vehicle_file` names (auv_msgs_py's config/vehicle.yaml,
the Naminow-D's, where it names none; the `bluerov2` preset's config/vehicles/bluerov2_heavy.yaml), resolved
when the launch runs as `auv-sil` resolves it (auv_sim.sil.scenario) and given to the plant and the MPC as a
params file of its own. `vehicle_file` itself is `auv-sil`'s choice of file and no node's parameter (every
node refuses it), so a preset that names one reaches the nodes as a copy without it, written into the
launch's log directory; the paper and tuned presets reach them as their installed files. mission:= names
guidance's mission file (`guidance.mission_file`: a mission auv_guidance ships, such as missions/paper.yaml,
or an absolute path; by default the preset's own). With record:=true, `auv-sil record` writes every topic of
the graph to a rosbag2 MCAP bag (log time = sim time) that `auv-sil report DIR` reads, and the plant holds
t_0 until the recorder listens too, and no node answers before the readers of its streams listen, the other
nodes' and the recorder's (`sil.expected_readers`, from the preset's vehicle and controller: the streams are
volatile, auv_msgs_py.ros.qos). With unconfigured:=true every node is started with `--unconfigured`
(auv_msgs_py.ros.lifecycle) and waits, unconfigured, for a lifecycle manager (`ros2 lifecycle set /auv/plant
configure`, ...: docs/graph.md, "Managed nodes"); nothing flies until all three are active. namespace:= is the
vehicle's (its nodes /NAMESPACE/plant, ..., its topics /NAMESPACE/odom, ...; /clock, /diagnostics and /tf stay
global), the recorder's too. The launch ends
when the plant's process does (and when the recorder's does: without it the plant would hold t_0 for ever);
the others are then stopped with SIGINT, which finalizes the bag. Fast DDS (2, as in Jazzy) gets the graph's
participant profile (auv_msgs_py's config/fastdds.xml: each participant announces itself every 0.1 s for its
first 5 s, see auv_msgs_py.ros.dds) unless FASTRTPS_DEFAULT_PROFILES_FILE names another. The transports are
the user's: a launched graph talks over the network unless FASTDDS_BUILTIN_TRANSPORTS=SHM is set. Stop with
Ctrl-C.
tests/test_launch.py runs it with Jazzy's `ros2 launch` where launch_ros is importable
(.ci/install-ros2-tools installs it into the venv); tests/test_packaging.py checks, everywhere, that
it names only files the colcon install holds.
"""

from pathlib import Path

import yaml
from launch import LaunchDescription, Substitution
from launch.actions import (
    DeclareLaunchArgument,
    EmitEvent,
    ExecuteProcess,
    RegisterEventHandler,
    SetEnvironmentVariable,
)
from launch.conditions import IfCondition
from launch.event_handlers import OnProcessExit
from launch.events import Shutdown
from launch.logging import launch_config
from launch.substitutions import (
    EnvironmentVariable,
    IfElseSubstitution,
    LaunchConfiguration,
    PathJoinSubstitution,
    PythonExpression,
)
from launch.utilities import normalize_to_list_of_substitutions, perform_substitutions
from launch_ros.actions import Node
from launch_ros.parameter_descriptions import ParameterValue
from launch_ros.substitutions import FindPackagePrefix, FindPackageShare

from auv_msgs_py.core.params import load_parameter_file
from auv_msgs_py.ros.lifecycle import UNCONFIGURED_ARGUMENT
from auv_sim.graph.node_parameters import expected_readers
from auv_sim.sil.scenario import VEHICLE_FILE, preset_path, preset_vehicle_path


class FromPreset(Substitution):
    """What the launch takes from a preset (the module docstring), read from its installed file when the
    launch runs: `vehicle_file`, the path of its vehicle file; `node_parameters`, the path of the preset as
    the nodes read it (without `vehicle_file`); `mission`, its guidance.mission_file; `expected_readers`, the
    nodes' `sil.expected_readers` (node_parameters.expected_readers: its vehicle's command, its controller's
    thruster report, the recorder when record:=true; no monitor, no navigation)."""

    def __init__(self, preset, what):
        super().__init__()
        self._preset = normalize_to_list_of_substitutions(preset)
        self._what = what

    def describe(self):
        return f"FromPreset({' + '.join(part.describe() for part in self._preset)}, {self._what!r})"

    def perform(self, context):
        name = perform_substitutions(context, self._preset)
        path = preset_path(name)
        data = load_parameter_file(path)
        choice = data.pop(VEHICLE_FILE, None)
        if self._what == "vehicle_file":
            return str(preset_vehicle_path(path, choice))
        if self._what == "mission":
            return str(data["guidance"]["mission_file"])
        if self._what == "expected_readers":
            vehicle = load_parameter_file(preset_vehicle_path(path, choice))["vehicle"]
            recorded = perform_substitutions(context, [LaunchConfiguration("record")]).lower() == "true"
            return expected_readers(False, recorded, vehicle.get("actuators", {}).get("kind") == "thrusters",
                                    monitored=False,
                                    telemetry=bool(data["controller"].get("thruster_telemetry", False)))
        if choice is None:
            return str(path)
        copy = Path(launch_config.log_dir) / f"{path.stem}-node-parameters.yaml"
        copy.write_text(yaml.safe_dump({"/**": {"ros__parameters": data}}, sort_keys=False))
        return str(copy)


def generate_launch_description():
    preset = LaunchConfiguration("preset")
    seed = LaunchConfiguration("seed")
    record = LaunchConfiguration("record")
    vehicle_file = FromPreset(preset, "vehicle_file")
    preset_file = FromPreset(preset, "node_parameters")
    dds_profile = PathJoinSubstitution([FindPackageShare("auv_msgs_py"), "config", "fastdds.xml"])
    # Guidance and the MPC subscribe to the odometry; so does the recorder when there is one.
    listeners = ParameterValue(PythonExpression(["3 if '", record, "'.lower() == 'true' else 2"]), value_type=int)
    # Every node's first argument: --unconfigured, or an empty one, which the nodes ignore.
    lifecycle = IfElseSubstitution(LaunchConfiguration("unconfigured"), UNCONFIGURED_ARGUMENT, "")
    # The streams are volatile (auv_msgs_py.ros.qos): no node answers its first sample before their readers, the
    # other nodes' and the recorder's, listen.
    readers = ParameterValue(FromPreset(preset, "expected_readers"), value_type=str)
    namespace = LaunchConfiguration("namespace")
    plant = Node(package="auv_sim", executable="plant_node", name="plant", namespace=namespace, output="screen",
                 arguments=[lifecycle],
                 parameters=[vehicle_file, preset_file, {"waves.seed": ParameterValue(seed, value_type=int),
                                                         "sil.min_subscribers": listeners,
                                                         "sil.expected_readers": readers,
                                                         # its process ends at the run's end, and the launch with it
                                                         "sil.exit_at_end": True,
                                                         "use_sim_time": False}])
    recorder = ExecuteProcess(cmd=[PathJoinSubstitution([FindPackagePrefix("auv_sim"), "lib", "auv_sim", "auv-sil"]),
                                   "record", "--bag", LaunchConfiguration("bag"), "--namespace", namespace],
                              output="screen", condition=IfCondition(record))
    return LaunchDescription([
        # The installed presets the graph flies (authors-code's velocity overwrite is the plain loop's only).
        DeclareLaunchArgument("preset", default_value="paper", choices=["paper", "tuned", "bluerov2"],
                              description="parameter preset auv_sim installs in share/auv_sim/config/"),
        DeclareLaunchArgument("seed", default_value="1", description="wave seed"),
        DeclareLaunchArgument("mission", default_value=FromPreset(preset, "mission"),
                              description="guidance.mission_file: a mission auv_guidance ships (the paper and "
                                          "tuned presets' missions/paper.yaml) or an absolute path; by default "
                                          "the preset's"),
        DeclareLaunchArgument("record", default_value="false", choices=["true", "false"],
                              description="record every topic with auv-sil record"),
        DeclareLaunchArgument("bag", default_value=["bags/", preset, "-", seed, "-launch"],
                              description="bag directory to create when record:=true"),
        DeclareLaunchArgument("namespace", default_value="auv",
                              description="the vehicle's namespace: its nodes and topics (/auv/odom, /auv/mpc)"),
        DeclareLaunchArgument("unconfigured", default_value="false", choices=["true", "false"],
                              description="start every node unconfigured, for a lifecycle manager (ros2 lifecycle "
                                          "set NODE configure, then activate) to bring up"),
        # The user's own Fast DDS profile, if they have one; else the graph's.
        SetEnvironmentVariable("FASTRTPS_DEFAULT_PROFILES_FILE",
                               EnvironmentVariable("FASTRTPS_DEFAULT_PROFILES_FILE", default_value=dds_profile)),
        plant,
        Node(package="auv_guidance", executable="guidance_node", name="guidance", namespace=namespace,
             output="screen", arguments=[lifecycle],
             parameters=[preset_file, {"guidance.mission_file": LaunchConfiguration("mission"),
                                       "sil.expected_readers": readers, "use_sim_time": True}]),
        Node(package="auv_mpc", executable="mpc_node", name="mpc", namespace=namespace, output="screen",
             arguments=[lifecycle],
             parameters=[vehicle_file, preset_file, {"sil.expected_readers": readers, "use_sim_time": True}]),
        recorder,
        # The run is over when the plant is (mission complete, t_max, a fault) or nothing records it.
        RegisterEventHandler(OnProcessExit(target_action=plant, on_exit=[
            EmitEvent(event=Shutdown(reason="the plant's process ended"))])),
        RegisterEventHandler(OnProcessExit(target_action=recorder, on_exit=[
            EmitEvent(event=Shutdown(reason="the recorder's process ended"))])),
    ])
