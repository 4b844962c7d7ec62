"""One campaign row: what it runs (preset + overrides), its id, its replay command, its outcome.

A row's metrics are those of `auv-sil simulate --json` flattened into columns: a nested
mapping with fixed keys becomes one column per key (`solve_time_ms.p50`, ...);
`solver_status_counts`, whose keys are whatever statuses the solver returned, and `faults`
(counts and first times per kind, drops per topic and reason) are kept as JSON strings, with
`fault_count` the faults of every kind added up; lists (`closest_approach_m`, `tau_max_abs`)
stay Parquet list columns. `failure` (why a mission did not complete) is a string or null.
The metrics' `environment` (sil.provenance: where the row was made) becomes two columns, the
block as one line of JSON and its `environment_id`; rows made before rows carried it have neither.
"""

import hashlib
import json
import os
import shlex
import socket
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

from auv_guidance.core.mission import mission_file_path
from auv_msgs_py.core.params import ConfigError, ImplausibleParameters, deep_merge
from auv_sim.sil.metrics import failure_reason, metrics_from_log
from auv_sim.sil.overrides import nest, set_options
from auv_sim.sil.provenance import compact, environment, environment_id
from auv_sim.sil.scenario import load_scenario, preset_parameters
from auv_sim.sil.simulation import simulate
from auv_sim.simulator.navigation_sensors import NAVIGATION_SENSORS

# Metrics that depend on the machine's speed, not on the run: never compared, never a criterion.
WALL_CLOCK_KEYS = ("solve_time_ms", "wall_time_s", "real_time_factor")
# Metric mappings whose keys vary from run to run: one JSON string column each. The faults
# object also gives `fault_count`, the number of faults of every kind, which decides a row.
JSON_METRICS = ("solver_status_counts", "faults")
# Where and with what a row was made, not what the run did: never compared as a metric, never a criterion.
ENVIRONMENT_COLUMNS = ("environment", "environment_id")
# Columns a row has besides its varied parameters and its metrics.
IDENTITY_COLUMNS = ("run_id", "variant", "sample")
OUTCOME_COLUMNS = ("passed", "failed_criteria", "worker", "command", "refused")


@dataclass(frozen=True)
class PlannedRun:
    """One run to do: the preset and the dotted overrides (variant's, then the sample's, then t_max)."""

    run_id: str
    variant: str
    sample: int
    preset: str
    overrides: dict          # dotted key -> value
    varied: dict             # dotted key -> value: the sample's part of the overrides

    def command(self):
        """The `auv-sil simulate` command line that reproduces this row's metrics (add `--json FILE`)."""
        return shlex.join(["auv-sil", "simulate", "--preset", self.preset, *set_options(self.overrides)])


def is_wall_clock(column):
    return column.split(".")[0] in WALL_CLOCK_KEYS


def environment_columns(block):
    """The ENVIRONMENT_COLUMNS of a row made in the environment `block`."""
    return {"environment": compact(block), "environment_id": environment_id(block)}


def flatten_metrics(metrics):
    """The columns of a metrics dict (see the module docstring)."""
    columns = {}
    for key, value in metrics.items():
        if key == "environment":
            columns.update(environment_columns(value))
        elif key == "parameter_changes":
            continue                # a variant's schedule is in the spec, and the row's run_id hashes it
        elif key in JSON_METRICS:
            columns[key] = json.dumps(value)     # in the order the run met them, as --json writes it
            if key == "faults":
                columns["fault_count"] = sum(entry["count"] for entry in value.values())
        elif isinstance(value, dict):
            columns.update({f"{key}.{sub}": item for sub, item in value.items()})
        else:
            columns[key] = value
    return columns


def run_metrics(log, scenario):
    """The metrics `auv-sil simulate --json` writes for a finished run."""
    metrics = metrics_from_log(log)
    reason = failure_reason(log, scenario.mission)
    metrics["failure"] = reason
    return metrics


@lru_cache(maxsize=64)
def _file_digest(path):
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


@lru_cache(maxsize=16)
def _preset_parameters(preset):
    """preset_parameters(preset) as JSON text: read once per campaign, copied per run by json.loads."""
    return json.dumps(preset_parameters(preset))


def run_id(preset, overrides):
    """A hash of the resolved run: vehicle and preset files merged, the overrides over them, and the
    mission file's content; equal ids mean the same parameters (whatever the preset was called)."""
    parameters = json.loads(_preset_parameters(preset))
    deep_merge(parameters, nest(overrides))
    # A restarted guidance node's state, never a run's parameter (load_scenario refuses one): left
    # out, so that a campaign made before it was declared (as resume_file, then progress_file) keeps its ids.
    parameters.get("guidance", {}).pop("progress_file", None)
    parameters.get("sil", {}).pop("tuning_file", None)         # likewise a respawned tuned node's
    parameters.get("sil", {}).pop("exit_at_end", None)         # and what the plant's process does at the end
    parameters.get("sil", {}).pop("shared_clock", None)        # and whose clock a graph's time is
    parameters.get("sil", {}).pop("expected_readers", None)    # and whom a graph's writers wait for at its start
    parameters.get("navigation", {}).pop("checkpoint_file", None)  # and a respawned navigation node's state
    if parameters.get("guidance", {}).get("pitch_reference") == "leg":      # the paper's, as before it was declared
        parameters["guidance"].pop("pitch_reference")
    if parameters.get("controller", {}).get("thruster_telemetry") is False:    # the runs made before it was declared
        parameters["controller"].pop("thruster_telemetry")
    for key in ("width_m", "height_m"):         # and how the vehicle is drawn, which is no part of its dynamics
        parameters.get("vehicle", {}).pop(key, None)
    # A navigation sensor that is off draws and publishes nothing: the run is the one made before sensors
    # were declared, and keeps its id whatever the sensor's other values (one that is on is hashed whole).
    sensors = parameters.get("sensors", {})
    for name in NAVIGATION_SENSORS:
        if not sensors.get(name, {}).get("enabled", False):
            sensors.pop(name, None)
    # Thrusters without faults per thruster: the run as it was before those were declared.
    actuators = parameters.get("plant", {}).get("actuators", {})
    if actuators.get("thruster_loss_max") == 0.0 and actuators.get("failed_thruster") == -1:
        for key in ("thruster_loss_max", "thruster_loss_seed", "failed_thruster"):
            actuators.pop(key)
    # An IMU of point samples, and a filter that takes them so, are the ones made before the mean was declared.
    if sensors.get("imu", {}).get("output") == "point":
        sensors["imu"].pop("output")
    if parameters.get("navigation", {}).get("imu_sample") == "point":
        parameters["navigation"].pop("imu_sample")
    if parameters.get("navigation", {}).get("dvl_bias_std_mps") == 0.0:      # a filter without the DVL's bias
        for key in ("dvl_bias_std_mps", "dvl_bias_time_constant_s"):
            parameters["navigation"].pop(key)
    if parameters.get("mpc", {}).get("formulation") == "epigraph":     # the MPC's QP as before it was declared
        parameters["mpc"].pop("formulation")
    # No schedule is the run as it was before schedules were declared: the same id, so that older
    # campaigns resume (a schedule, when there is one, is hashed with the rest).
    if not parameters.get("simulation", {}).get("parameter_schedule", True):
        parameters["simulation"].pop("parameter_schedule")
    # Likewise latency-aware control off, whatever its other settings: the run as it was before it was declared.
    if not parameters.get("controller", {}).get("latency", {}).get("enabled", True):
        parameters["controller"].pop("latency")
    # And the navigation filter off: the controllers fly on sensors.odometry, as before it was declared.
    if not parameters.get("navigation", {}).get("enabled", True):
        parameters.pop("navigation")
    mission = parameters.get("guidance", {}).get("mission_file")
    path = mission_file_path(mission) if isinstance(mission, str) else None
    mission_digest = _file_digest(str(path)) if path is not None and path.is_file() else None
    canonical = json.dumps({"parameters": parameters, "mission": mission_digest}, sort_keys=True)
    return hashlib.sha256(canonical.encode()).hexdigest()[:20]


def plan_runs(spec, samples):
    """Every run of the campaign, variant by variant, sample by sample (common random numbers)."""
    planned = []
    for variant, variant_overrides in spec.variants.items():
        preset = spec.variant_presets.get(variant, spec.preset)
        for index, sample in enumerate(samples):
            overrides = {**variant_overrides, **sample}
            if spec.t_max_s is not None:
                overrides["simulation.t_max_s"] = spec.t_max_s
            planned.append(PlannedRun(run_id(preset, overrides), variant, index, preset, overrides,
                                      dict(sample)))
    return planned


def evaluate(criteria, columns):
    """(passed, failed criteria): complete, no fault, and every criterion holds; a refused draw fails."""
    if columns.get("refused"):
        return False, ["refused"]
    failed = []
    if not columns.get("mission_complete"):
        failed.append("mission_complete")
    if columns.get("fault_count"):
        failed.append("faults")
    failed += [criterion.describe() for criterion in criteria if not criterion.holds(columns.get(criterion.metric))]
    return not failed, failed


def execute(run):
    """Fly one planned run in the plain loop; its row without the spec-derived outcome columns.

    A sample whose combination of values a cross-field rule refuses (a mismatched plant whose
    M = M_RB + M_A is not positive definite, say: every value within its range, the draw as a
    whole unphysical) is not flown: its row says why under `refused`, with every metric null.
    The refusal depends on the sample alone, so every variant refuses the same samples.
    """
    identity = {"run_id": run.run_id, "variant": run.variant, "sample": run.sample, **run.varied}
    worker = f"{socket.gethostname()}:{os.getpid()}"
    try:
        scenario = load_scenario(run.preset, nest(run.overrides))
    except ImplausibleParameters as exc:
        return {**identity, **dict.fromkeys(_metric_columns(run.preset)), **environment_columns(environment()),
                "worker": worker, "refused": str(exc)}
    except ConfigError as exc:
        raise ConfigError(f"{run.command()}: {exc}") from exc
    metrics = run_metrics(simulate(scenario), scenario)
    return {**identity, **flatten_metrics(metrics), "worker": worker, "refused": None}


@lru_cache(maxsize=16)
def _metric_columns(preset):
    """The metric columns of a run of `preset` (one sample of it), for the null row of a refused draw."""
    scenario = load_scenario(preset)
    scenario = load_scenario(preset, {"simulation": {"t_max_s": scenario.sample_time}})
    return tuple(flatten_metrics(run_metrics(simulate(scenario), scenario)))


def run_batch(runs):
    """A Dask task: the rows of a batch of planned runs, in order."""
    return [execute(run) for run in runs]


def complete_row(row, run, criteria):
    """Add what the spec decides (passed, failed_criteria) and the replay command to a worker's row."""
    passed, failed = evaluate(criteria, row)
    return {**row, "passed": passed, "failed_criteria": failed, "command": run.command()}
