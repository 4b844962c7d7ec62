"""Bad input over the command line, parameter files and the node executables: exit status 2,
a message naming the field or the path, never a traceback."""

import os
import subprocess
import sys
from pathlib import Path

import pytest

from auv_sim.cli import main

PAPER = Path(__file__).parents[2] / "src/auv_sim/auv_sim/config/paper.yaml"
BIN = Path(sys.executable).parent


def preset(tmp_path, old, new, name="bad"):
    """The paper preset with one line changed."""
    text = PAPER.read_text()
    assert old in text, old
    path = tmp_path / f"{name}.yaml"
    path.write_text(text.replace(old, new))
    return str(path)


def written(path, text, *argv):
    """`argv`, after writing `text` to `path` (its directory made)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)
    return list(argv)


def mission(tmp_path, body):
    path = tmp_path / "mission.yaml"
    path.write_text(body)
    return preset(tmp_path, "mission_file: missions/paper.yaml", f"mission_file: {path}", "with-mission")


# (arguments, or a function of tmp_path giving them; what the message must name)
CLI_CASES = {
    # 3000000000 (beyond int32) is a seed like any other now, for simulate and run alike (the schema's
    # range is that of a ROS integer parameter); beyond int64 it is refused by both.
    "seed beyond int64": (["run", "--seed", str(2**63), "--no-record"], "waves.seed"),
    "t_max below one sample": (["run", "--t-max", "1e-9", "--no-record"], "t_max"),
    "negative domain id": (["run", "--domain-id", "-1", "--no-record"], "--domain-id"),
    "domain id beyond 232": (["run", "--domain-id", "300", "--no-record"], "--domain-id"),
    # The graph's MPC knows only its model (Scenario.plain_loop_only, as the audit uses it).
    "a run given the oracle": (["run", "--no-record", "--set", "controller.oracle=true"], "controller.oracle: true"),
    "echo on a domain beyond 232": (["echo", "/auv/odom", "--domain-id", "233"], "--domain-id"),
    "record on a negative domain": (["record", "--bag", "x", "--domain-id", "-1"], "--domain-id"),
    "play on a domain that is no number": (["bag", "play", "x", "--domain-id", "one"], "--domain-id"),
    "negative seed": (["simulate", "--seed", "-1"], "waves.seed"),
    # The launcher keeps a respawned guidance's progress in a file of its own; a run's file would be resumed.
    "a run given a guidance progress file": (["run", "--no-record", "--set", "guidance.progress_file=/tmp/p.yaml"],
                                              "guidance.progress_file: '/tmp/p.yaml'"),
    "a run given a tuning file": (["simulate", "--set", "sil.tuning_file=/tmp/t.json"],
                                  "sil.tuning_file: '/tmp/t.json': a run starts with its own parameters"),
    "a schedule of a read-only parameter": (
        ["simulate", "--set", "simulation.parameter_schedule=[{t_s: 1, set: {waves.seed: 3}}]"],
        "simulation.parameter_schedule[0].set: waves.seed: read-only while the run flies"),
    "a schedule that is no list": (["run", "--no-record", "--set", "simulation.parameter_schedule=5"],
                                   "simulation.parameter_schedule: expected a list"),
    "seed not a number": (["simulate", "--seed", "abc"], "--seed"),
    "t_max nan": (["simulate", "--t-max", "nan"], "--t-max"),
    "t_max negative": (["simulate", "--t-max", "-5"], "t_max_s"),
    "rho_c not a length": (["simulate", "--rho-c", "abc"], "--rho-c"),
    "rho_c over zero": (["simulate", "--rho-c", "L/0"], "--rho-c"),
    "unknown preset": (["simulate", "--preset", "nosuch"], "nosuch"),
    "missing preset file": (["simulate", "--preset", "/nonexistent/preset.yaml"], "/nonexistent/preset.yaml"),
    "unknown option": (["run", "--frobnicate"], "--frobnicate"),
    "unknown command": (["fly"], "fly"),
    "study without seeds": (["study", "--seeds", "0", "--out", "x"], "--seeds"),
    "report of nothing": (lambda t: ["report", str(t / "nobag")], "nobag"),
    "report of a directory without metadata": (lambda t: (t / "empty").mkdir() or ["report", str(t / "empty")],
                                               "empty"),
    "json not writable": (["simulate", "--json", "/proc/metrics.json"], "--json"),
    "bag target occupied": (lambda t: written(t / "full" / "x", "x", "run", "--bag", str(t / "full")), "--bag"),
    "preset not YAML": (lambda t: written(t / "p.yaml", "a: [b", "simulate", "--preset", str(t / "p.yaml")),
                        "not valid YAML"),
    "preset a list": (lambda t: written(t / "p.yaml", "- 1\n", "simulate", "--preset", str(t / "p.yaml")),
                      "p.yaml"),
    "misspelt parameter": (lambda t: ["simulate", "--preset", preset(t, "horizon: 10", "horizn: 10")],
                           "mpc.horizon: missing"),
    "zero horizon": (lambda t: ["simulate", "--preset", preset(t, "horizon: 10", "horizon: 0")], "horizon"),
    "wave gain 1e12 in run": (lambda t: ["run", "--no-record", "--preset", preset(t, "gain: 1.5", "gain: 1.0e+12")],
                              "waves.gain"),
    "sample time a word": (lambda t: ["simulate", "--preset", preset(t, "sample_time_s: 0.1", "sample_time_s: fast")],
                           "sample_time_s"),
    "integration step not dividing Ts": (lambda t: ["simulate", "--preset", preset(
        t, "integration_step_s: 0.0125", "integration_step_s: 0.03")], "integration_step_s"),
    "five input bounds": (lambda t: ["simulate", "--preset", preset(
        t, "input_bound: [2000.0, 2000.0, 2000.0, 2000.0, 2000.0, 2000.0]", "input_bound: [1.0, 2.0, 3.0, 4.0, 5.0]")],
                          "input_bound"),
    "negative weight": (lambda t: ["simulate", "--preset", preset(t, "q: [5.0,", "q: [-5.0,")], "mpc.q"),
    # A preset's vehicle_file names a vehicle auv_msgs_py ships or a file (auv_sim.sil.scenario).
    "unknown vehicle": (lambda t: ["simulate", "--preset", preset(
        t, "    sample_time_s: 0.1", "    vehicle_file: nosuch_rov\n    sample_time_s: 0.1")],
                        "vehicle_file: unknown vehicle 'nosuch_rov' (known: bluerov2_heavy"),
    "missing vehicle file": (lambda t: ["simulate", "--preset", preset(
        t, "    sample_time_s: 0.1", "    vehicle_file: rovs/none.yaml\n    sample_time_s: 0.1")],
                             "vehicle_file: no such file"),
    "vehicle file a number": (lambda t: ["simulate", "--preset", preset(
        t, "    sample_time_s: 0.1", "    vehicle_file: 3\n    sample_time_s: 0.1")], "vehicle_file: expected"),
    "missing mission file": (lambda t: ["simulate", "--preset", preset(
        t, "mission_file: missions/paper.yaml", "mission_file: /nonexistent/mission.yaml")],
                             "/nonexistent/mission.yaml"),
    "mission with a NaN waypoint": (lambda t: ["simulate", "--preset", mission(
        t, "frame_id: map\nwaypoints:\n  - {name: A, x: .nan, y: 0.0, z: 0.0}\n")], "mission.yaml"),
    "mission without waypoints": (lambda t: ["simulate", "--preset", mission(t, "frame_id: map\nwaypoints: []\n")],
                                  "mission.yaml"),
    # A sensor reads the plant's state at its integration steps: 100 Hz is no whole number of 0.0125 s.
    "a sensor period not whole integration steps": (
        ["simulate", "--set", "sensors.imu.enabled=true", "--set", "sensors.imu.rate_hz=100"],
        "sensors.imu.rate_hz: 100 Hz is a period of 0.01 s, not a whole number of plant.integration_step_s"),
    "a negative sensor noise": (["run", "--no-record", "--set", "sensors.dvl.noise_std_mps=[-0.01, 0.01, 0.01]"],
                                "sensors.dvl.noise_std_mps"),
    "a sensor delay beyond the buffer": (["simulate", "--set", "sensors.depth.delay_s=12"],
                                         "sensors.depth.delay_s: expected a number in [0, 10] s, got 12"),
    "latency-aware control through the graph": (["run", "--no-record", "--set", "controller.latency.enabled=true"],
                                                "controller.latency.enabled: true"),
    "the navigation filter without an IMU": (["simulate", "--set", "navigation.enabled=true"],
                                             "navigation.enabled: true needs sensors.imu.enabled: true"),
    "the navigation filter beside a late odometry": (
        ["simulate", "--set", "navigation.enabled=true", "--set", "sensors.imu.enabled=true",
         "--set", "sensors.odometry.delay_samples=2"], "sensors.odometry, whose delay_samples: 2"),
    "an IMU output of neither kind": (["simulate", "--set", "sensors.imu.output=average"], "sensors.imu.output"),
    "a negative navigation noise": (["simulate", "--set", "navigation.gyro_noise_density_degps_per_sqrt_hz=-1"],
                                    "navigation.gyro_noise_density_degps_per_sqrt_hz"),
    "a fix that could arrive beyond the buffer": (
        ["simulate", "--set", "sensors.usbl.enabled=true", "--set", "sensors.usbl.max_range_m=20000"],
        "sensors.usbl.max_range_m: 20000 m"),
    "the condensed MPC on OSQP": (["simulate", "--set", "mpc.formulation=condensed"],
                                  "mpc.formulation: condensed needs mpc.solver: daqp"),
    "the condensed MPC with the authors' joint minimum": (
        ["simulate", "--set", "mpc.formulation=condensed", "--set", "mpc.solver=daqp",
         "--set", "mpc.disturbance=joint_min"], "got mpc.disturbance: joint_min"),
}


@pytest.mark.parametrize("case", CLI_CASES)
def test_bad_command_line_input_exits_2_naming_the_field(case, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    argv, named = CLI_CASES[case]
    argv = argv(tmp_path) if callable(argv) else argv
    try:
        status = main(argv)
    except SystemExit as exc:           # argparse's own usage errors
        status = exc.code
    err = capsys.readouterr().err
    assert status == 2, err
    assert named in err and "Traceback" not in err, err


def vehicle(tmp_path, old, new):
    """A --params-file of the BlueROV2 Heavy's vehicle file with one text changed."""
    text = (Path(__file__).parents[2] / "src/auv_msgs_py/auv_msgs_py/config/vehicles/bluerov2_heavy.yaml").read_text()
    assert old in text, old
    path = tmp_path / "vehicle.yaml"
    path.write_text(text.replace(old, new))
    return ["--params-file", str(path)]


def _node(tmp_path, domain_id, executable, *ros_args):
    env = dict(os.environ, FASTDDS_BUILTIN_TRANSPORTS="SHM", ROS_DOMAIN_ID=str(domain_id))
    return subprocess.run([str(BIN / executable), "--ros-args", *ros_args], capture_output=True, text=True,
                          env=env, timeout=60, cwd=tmp_path)


NODE_CASES = {
    "missing parameter file": ("mpc_node", ["--params-file", "missing.yaml"], "missing.yaml"),
    "parameter file not YAML": ("plant_node", ["--params-file", "GARBAGE"], "GARBAGE"),
    "seed out of its range": ("plant_node", ["-p", "waves.seed:=-3"], "waves.seed"),
    "zero horizon": ("mpc_node", ["-p", "mpc.horizon:=0"], "mpc.horizon"),
    "missing mission": ("guidance_node", ["-p", "guidance.mission_file:=/nonexistent.yaml"], "/nonexistent.yaml"),
    "a sensor period not whole integration steps": ("plant_node", ["-p", "sensors.dvl.enabled:=true", "-p",
                                                                   "sensors.dvl.rate_hz:=3.0"], "sensors.dvl.rate_hz"),
    # What only the plain loop flies: refused by the MPC node, naming the switch (not a ValueError mid-run).
    "latency-aware control on a node": ("mpc_node", ["-p", "controller.latency.enabled:=true"],
                                        "controller.latency.enabled"),
    "the oracle on a node": ("mpc_node", ["-p", "controller.oracle:=true"], "controller.oracle"),
    # A vehicle file is a --params-file for every node that builds the vehicle: its lists checked as the plain
    # loop checks them (one reverse limit short of the eight thrusters), its keys as the plain loop's readers do.
    "a thruster list one short": ("plant_node", lambda tmp_path: vehicle(
        tmp_path, "thruster_max_reverse_n: [-40.21, ", "thruster_max_reverse_n: ["),
        "vehicle.actuators.thruster_max_reverse_n: expected 8 numbers (1 for each of the 8 thrusters"),
    "a thruster list one short, to the MPC": ("mpc_node", lambda tmp_path: vehicle(
        tmp_path, "thruster_time_constants_s: [0.0, ", "thruster_time_constants_s: ["),
        "vehicle.actuators.thruster_time_constants_s: expected 8 numbers"),
    "a misspelt vehicle key": ("plant_node", lambda tmp_path: vehicle(
        tmp_path, "thruster_positions_m:", "thruster_position_m:"),
        "unknown parameter(s) vehicle.actuators.thruster_position_m"),
}


@pytest.mark.parametrize("case", NODE_CASES)
def test_bad_node_input_exits_2_naming_the_field(case, tmp_path, domain_id):
    executable, args, named = NODE_CASES[case]
    args = args(tmp_path) if callable(args) else args
    if "GARBAGE" in args:
        (tmp_path / "GARBAGE").write_text("/**: [\n")
    done = _node(tmp_path, domain_id, executable, *args)
    output = done.stdout + done.stderr
    assert done.returncode == 2, output
    assert named in output and "Traceback" not in output, output
