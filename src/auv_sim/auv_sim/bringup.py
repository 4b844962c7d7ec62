"""Bring up the SIL graph for one scenario, run it to mission complete or t_max, shut it down.

In-process (default): the plant, guidance and MPC nodes and a monitor on one executor
in a context of their own. `processes=True`: the three installed node executables as
separate OS processes talking over DDS (shared memory only), the monitor in this process.
Either way the nodes get the scenario's parameters (overrides included) and the
result is a RunLog made from what the monitor heard on the topics.
"""

import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import rclpy
import yaml
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter

from auv_guidance.guidance_node import GuidanceNode
from auv_mpc.mpc_node import MpcNode
from auv_msgs_py.conversions import sample_ns
from auv_msgs_py.ros_params import default_parameters, flatten
from auv_sim.monitor import Monitor
from auv_sim.plant_node import PlantNode
from auv_sim.scenario import Scenario

NODE_EXECUTABLES = ("plant_node", "guidance_node", "mpc_node")
STALL_TIMEOUT_S = 30.0      # wall time without a new sample before a run is given up
SETTLE_TIMEOUT_S = 5.0      # wall time to collect the last samples after the stop


class GraphFailure(RuntimeError):
    """The graph could not be run to its end (a node died or the loop stalled)."""


def ros_parameters(scenario: Scenario):
    """The scenario's parameters, typed like the declared defaults (2000 -> 2000.0)."""
    declared = flatten(default_parameters())
    typed = {}
    for name, value in flatten(scenario.parameters).items():
        default = declared.get(name)
        if isinstance(default, float) and isinstance(value, int) and not isinstance(value, bool):
            value = float(value)
        elif isinstance(default, list) and default and isinstance(default[0], float):
            value = [float(v) for v in value]
        typed[name] = value
    return typed


def write_parameter_file(scenario: Scenario, path):
    """The scenario as a ROS 2 parameter file for `--params-file` (every node reads it)."""
    nested = {}
    for name, value in ros_parameters(scenario).items():
        node = nested
        *parents, leaf = name.split(".")
        for parent in parents:
            node = node.setdefault(parent, {})
        node[leaf] = value
    Path(path).write_text(yaml.safe_dump({"/**": {"ros__parameters": nested}}, sort_keys=False))


class Progress:
    """One live line on the terminal: sim time, active waypoint, distance to go, speed."""

    def __init__(self, stream=sys.stderr):
        self._stream = stream
        self._tty = stream.isatty()
        self._started = self._last = time.monotonic()

    def update(self, monitor, force=False):
        now = time.monotonic()
        if not force and now - self._last < (0.25 if self._tty else 5.0):
            return
        self._last = now
        if monitor.latest_stamp is None or not monitor.progress:
            return
        sim_time = monitor.latest_stamp * 1e-9
        mission = monitor.progress[-1]
        position = monitor.states[monitor.latest_stamp][0][:3]
        remaining = mission.waypoints_enu[min(mission.active, len(mission.waypoints_enu) - 1):]
        to_go = 0.0 if mission.complete else (
            np.linalg.norm(remaining[0] - _enu(position)) + np.sum(np.linalg.norm(np.diff(remaining, axis=0), axis=1)))
        target = "complete" if mission.complete else (
            f"waypoint {mission.names[mission.active]} ({mission.active + 1}/{len(mission.names)})")
        line = (f"t = {sim_time:7.1f} s | {target:22s} | to go {to_go:6.1f} m | "
                f"{sim_time / max(now - self._started, 1e-9):5.1f}x real time")
        self._stream.write(("\r" + line) if self._tty else (line + "\n"))
        self._stream.flush()

    def close(self):
        if self._tty:
            self._stream.write("\n")


def _enu(position_ned):
    return np.array([position_ned[1], position_ned[0], -position_ned[2]])


def _spawn_nodes(scenario, domain_id, workdir):
    params_file = Path(workdir) / "parameters.yaml"
    write_parameter_file(scenario, params_file)
    env = dict(os.environ, FASTDDS_BUILTIN_TRANSPORTS="SHM")
    if domain_id is not None:
        env["ROS_DOMAIN_ID"] = str(domain_id)
    processes = {}
    for executable in NODE_EXECUTABLES:
        path = Path(sys.executable).parent / executable
        command = str(path) if path.exists() else shutil.which(executable)
        if command is None:
            raise GraphFailure(f"{executable} is not installed (pip install -e . puts it next to python)")
        sim_time = "false" if executable == "plant_node" else "true"
        log = open(Path(workdir) / f"{executable}.log", "w")
        processes[executable] = (subprocess.Popen(
            [command, "--ros-args", "--params-file", str(params_file), "-p", f"use_sim_time:={sim_time}"],
            env=env, stdout=log, stderr=subprocess.STDOUT), log)
    return processes


def _stop_processes(processes):
    for process, _ in processes.values():
        if process.poll() is None:
            process.send_signal(signal.SIGINT)
    for process, log in processes.values():
        try:
            process.wait(timeout=10.0)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait()
        log.close()


def run_graph(scenario: Scenario, processes=False, domain_id=None, progress=None, extra_nodes=()):
    """Run the scenario through the ROS graph; returns (RunLog, monitor).

    `extra_nodes` are callables (context) -> Node added to the executor (tests use this to
    inject publishers); they are spun with the graph.
    """
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=domain_id)
    nodes, spawned = [], {}
    workdir = tempfile.TemporaryDirectory(prefix="auv-sil-")
    executor = SingleThreadedExecutor(context=context)
    try:
        monitor = Monitor(context=context, parameter_overrides=[Parameter("use_sim_time", value=True)])
        nodes.append(monitor)
        if processes:
            spawned = _spawn_nodes(scenario, domain_id, workdir.name)
        else:
            overrides = [Parameter(name, value=value) for name, value in ros_parameters(scenario).items()]
            nodes += [PlantNode(context=context, parameter_overrides=overrides)]
            nodes += [node_class(context=context, parameter_overrides=overrides +
                                 [Parameter("use_sim_time", value=True)])
                      for node_class in (GuidanceNode, MpcNode)]
        nodes += [make(context) for make in extra_nodes]
        for node in nodes:
            executor.add_node(node)
        log = _spin_to_the_end(executor, monitor, scenario, spawned, workdir.name, progress)
        return log, monitor
    finally:
        if progress:
            progress.close()
        _stop_processes(spawned)
        for node in nodes:
            executor.remove_node(node)
            node.destroy_node()
        executor.shutdown()
        rclpy.shutdown(context=context)
        workdir.cleanup()


def _spin_to_the_end(executor, monitor, scenario, spawned, workdir, progress):
    end = sample_ns(int(round(scenario.t_max / scenario.sample_time)), scenario.sample_time)
    started = last_change = time.monotonic()
    last_stamp = None
    stop = None
    while stop is None:
        executor.spin_once(timeout_sec=0.05)
        if progress:
            progress.update(monitor)
        stop = monitor.complete_stamp()
        if stop is None and monitor.latest_stamp is not None and monitor.latest_stamp >= end:
            stop = end
        if monitor.latest_stamp != last_stamp:
            last_stamp, last_change = monitor.latest_stamp, time.monotonic()
        dead = [name for name, (process, _) in spawned.items() if process.poll() is not None]
        if dead:
            raise GraphFailure(f"{', '.join(dead)} exited: " + _log_tail(workdir, dead[0]))
        if time.monotonic() - last_change > STALL_TIMEOUT_S:
            raise GraphFailure(f"no new sample for {STALL_TIMEOUT_S} s (last at "
                               f"{(last_stamp or 0) * 1e-9:.1f} s sim time)")
    wall_time = time.monotonic() - started
    settle_until = time.monotonic() + SETTLE_TIMEOUT_S
    while not monitor.has_everything_up_to(stop) and time.monotonic() < settle_until:
        executor.spin_once(timeout_sec=0.05)
    if progress:
        progress.update(monitor, force=True)
    return monitor.run_log(stop, scenario.sample_time, scenario.input_bound, wall_time)


def _log_tail(workdir, executable, lines=15):
    path = Path(workdir) / f"{executable}.log"
    text = path.read_text() if path.exists() else ""
    return "\n".join(text.splitlines()[-lines:])
