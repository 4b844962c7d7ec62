"""The node processes of a `--processes` graph: started, watched, respawned when one dies, and
stopped in order, each in a process group of its own (auv_sim.graph.bringup.Graph runs one)."""

import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

from auv_msgs_py.ros.dds import dds_environment
from auv_msgs_py.ros.lifecycle import UNCONFIGURED_ARGUMENT
from auv_msgs_py.ros.topics import VEHICLE_NAMESPACE
from auv_sim.graph.failure import GraphFailure
from auv_sim.graph.node_parameters import graph_nodes, write_parameter_file

GUIDANCE_PROGRESS_FILE = "guidance-progress.yaml"     # in the nodes' working directory
NAVIGATION_CHECKPOINT_FILE = "navigation-checkpoint.pickle"     # likewise (auv_guidance.core.navigation_checkpoint)
TUNING_FILE_SUFFIX = "-tuning.json"                     # likewise: mpc_node-tuning.json, guidance_node-tuning.json


def _command(executable):
    """The node executable's path: the one next to this Python (the venv's bin/), else the one on PATH."""
    path = Path(sys.executable).parent / executable
    command = str(path) if path.exists() else shutil.which(executable)
    if command is None:
        raise GraphFailure(f"{executable} is not installed (pip install -e . puts it next to python)")
    return command


def exit_description(returncode):
    """{'status': n} for an exit, {'signal': 'SIGKILL'} for a death by signal."""
    if returncode is not None and returncode < 0:
        try:
            return {"signal": signal.Signals(-returncode).name}
        except ValueError:
            return {"signal": str(-returncode)}
    return {"status": returncode}


class Supervisor:
    """The node processes of a `--processes` graph, each in a process group of its own.

    A terminal's Ctrl-C reaches the launcher only; the launcher stops the nodes in order
    (SIGINT to each group, a bounded wait, then SIGTERM, then SIGKILL). It keeps the nodes'
    parameter file and logs (in `workdir`) until every node is gone. A node that dies is
    respawned with the same command (as `ros2 launch` does with `respawn`), up to
    MAX_RESPAWNS times per node; guidance's command names a progress file in `workdir`, which
    the node keeps and a respawned one carries on from. Each node process brings its node up itself
    (auv_msgs_py.ros.node_support.run_node: configure, activate), a respawned one too; with `unconfigured`
    every node is started with UNCONFIGURED_ARGUMENT, and waits for a lifecycle manager (a respawned one
    again). Every node is started in `namespace` (`-r __ns:=`), its vehicle's topics relative to it.
    """

    MAX_RESPAWNS = 100
    STOP_WAIT_S = 5.0           # after SIGINT, then again after SIGTERM, before SIGKILL

    def __init__(self, parameters, domain_id, workdir, unconfigured=False, namespace=VEHICLE_NAMESPACE):
        nodes = graph_nodes(parameters.get("navigation.enabled", False))
        self._workdir = Path(workdir)
        params_file = self._workdir / "parameters.yaml"
        write_parameter_file(parameters, params_file)
        self._env = dds_environment()
        if domain_id is not None:
            self._env["ROS_DOMAIN_ID"] = str(domain_id)
        self._commands = {}
        for executable, remaps in nodes.items():
            sim_time = "false" if executable == "plant_node" else "true"
            self._commands[executable] = [_command(executable), *([UNCONFIGURED_ARGUMENT] if unconfigured else []),
                                          "--ros-args", "--params-file", str(params_file),
                                          "-p", f"use_sim_time:={sim_time}", "-r", f"__ns:={namespace}",
                                          *(arg for old, new in remaps for arg in ("-r", f"{old}:={new}"))]
        # Guidance keeps its mission's progress here, so that a respawned one carries on (auv_guidance.core.progress).
        self._commands["guidance_node"] += ["-p", f"guidance.progress_file:={self._workdir / GUIDANCE_PROGRESS_FILE}"]
        # So does a lockstep navigation node its filter, for a respawn past what the plant's history holds.
        if "navigation_node" in self._commands:
            self._commands["navigation_node"] += [
                "-p", f"navigation.checkpoint_file:={self._workdir / NAVIGATION_CHECKPOINT_FILE}"]
        # The tuned nodes keep the values they were tuned to, so that a respawned one flies on with them.
        for executable in ("guidance_node", "mpc_node"):
            tuning_file = self._workdir / (executable + TUNING_FILE_SUFFIX)
            self._commands[executable] += ["-p", f"sil.tuning_file:={tuning_file}"]
        self.processes, self.respawns = {}, dict.fromkeys(nodes, 0)
        self._exited = []           # processes reported dead (reaped, kept for their group)
        self._logs = []
        try:
            for executable in nodes:
                self._start(executable)
        except BaseException:
            self.stop()             # a failure while spawning stops what was started
            raise

    def _start(self, executable):
        log = open(self._workdir / f"{executable}.log", "a")
        self._logs.append(log)
        try:
            self.processes[executable] = subprocess.Popen(
                self._commands[executable], env=self._env, stdout=log, stderr=subprocess.STDOUT,
                start_new_session=True)
        except OSError as exc:
            raise GraphFailure(f"cannot start {executable}: {exc}") from exc

    def dead(self):
        """[(executable, returncode)] of the nodes that have exited since the last look (each
        reported once: it leaves the supervised set until it is respawned)."""
        dead = [(name, process.returncode) for name, process in self.processes.items()
                if process.poll() is not None]
        for name, _ in dead:
            self._exited.append(self.processes.pop(name))
        return dead

    def respawn(self, executable):
        """Start a dead node again, with the same command; GraphFailure once it has been
        respawned MAX_RESPAWNS times."""
        if self.respawns[executable] >= self.MAX_RESPAWNS:
            raise GraphFailure(f"{executable} died {self.respawns[executable] + 1} times; its last words:\n"
                               + self.log_tail(executable))
        self.respawns[executable] += 1
        self._start(executable)

    def stop(self, spin=None):
        """Stop every node in order; `spin()` keeps the launcher's own nodes listening meanwhile."""
        for sig, wait in ((signal.SIGINT, self.STOP_WAIT_S), (signal.SIGTERM, self.STOP_WAIT_S),
                          (signal.SIGKILL, None)):
            alive = [p for p in self.processes.values() if p.poll() is None]
            if not alive:
                break
            for process in alive:
                try:
                    os.killpg(process.pid, sig)
                except ProcessLookupError:
                    pass
            deadline = time.monotonic() + (wait if wait is not None else 10.0)
            while any(p.poll() is None for p in alive) and time.monotonic() < deadline:
                if spin:
                    spin()
                else:
                    time.sleep(0.02)
        for process in [*self.processes.values(), *self._exited]:
            if process.poll() is None:
                process.wait()
            # Whatever the node left in its group (nothing, normally) goes with it.
            try:
                os.killpg(process.pid, signal.SIGKILL)
            except (ProcessLookupError, PermissionError):
                pass
        for log in self._logs:
            log.close()
        self.processes = {}

    def log_tail(self, executable, lines=15):
        path = self._workdir / f"{executable}.log"
        text = path.read_text() if path.exists() else ""
        return "\n".join(text.splitlines()[-lines:])
