"""`auv-sil study`: the paper's claims across wave seeds, presets and circles of acceptance.

A campaign (auv_sim/config/campaigns/study.yaml): presets {paper, tuned} x rho_c {L/6, L/4},
and each preset with d_bar = 0 (the nominal MPC) at L/6, every one on wave seeds 1..N, flown
by the campaign engine (Dask, one worker per core) into `<out>/rows/`, so a study that is
run again does only what is missing and an interrupted one, restarted, completes with the
same rows. Then `study.csv` (one row per run, the metrics as `auv-sil simulate` reports
them), `summary.md` (the claims table of docs/replication.md), `summary.json` and the figures are made
from those rows, next to the campaign's own report.md and summary of pass rates.
"""

import csv
import json
import os
import sys

import numpy as np

from auv_msgs_py.core.params import ConfigError, package_config, read_yaml
from auv_sim.experiments.campaign.engine import run_campaign
from auv_sim.experiments.campaign.report import write_report
from auv_sim.experiments.campaign.runs import IDENTITY_COLUMNS, JSON_METRICS, OUTCOME_COLUMNS, plan_runs
from auv_sim.experiments.campaign.sampling import draw_samples
from auv_sim.experiments.campaign.spec import parse_spec
from auv_sim.experiments.campaign.store import ResultStore
from auv_sim.sil.overrides import yaml_value
from auv_sim.sil.scenario import load_scenario

# Columns that depend on the machine's speed, not on the run.
WALL_CLOCK_KEYS = ("solve_time_ms", "wall_time_s", "real_time_factor")
# Campaign columns a study row leaves out (the study reports missions, not its criteria; its
# faults, solver fallbacks and restarts of the plain loop, and the environment each row was made
# in, are in the campaign rows beside it; parameter changes are in neither: a study has no schedule).
NOT_IN_STUDY = ("failure", "faults", "fault_count", "environment", "environment_id", "parameter_changes")


def study_spec(seeds=20, t_max=None, overrides=None):
    """The shipped study campaign, on wave seeds 1..seeds (and t_max, s, when given), with
    `overrides` ({dotted name: value}, `--set`) in every configuration: the same study on
    another backend (mpc.solver=daqp), say. What the study itself varies cannot be overridden."""
    path = package_config("auv_sim") / "campaigns" / "study.yaml"
    data = read_yaml(path)
    data["vary"]["waves.seed"] = {"integers": [1, seeds]}
    if t_max is not None:
        data["t_max_s"] = t_max
    for key, value in (overrides or {}).items():
        if key in data["vary"] or any(key in variant for variant in data["variants"].values()):
            raise ConfigError(f"--set {key}: the study varies {key} itself (config/campaigns/study.yaml)")
        for variant in data["variants"].values():
            variant[key] = value
    return parse_spec(data, base_directory=path.parent)


def study_row(row, run, d_bar):
    """A campaign row as the study reports it: configuration, preset, seed, rho_c_m, d_bar, then
    the metrics of `auv-sil simulate` in its order (nested ones nested again)."""
    study = {"configuration": run.variant, "preset": run.preset, "seed": row["waves.seed"],
             "rho_c_m": float(run.overrides["guidance.circle_of_acceptance_m"]), "d_bar": d_bar}
    for key, value in row.items():
        if key in IDENTITY_COLUMNS or key in OUTCOME_COLUMNS or key in run.varied or key in NOT_IN_STUDY:
            continue
        if key in JSON_METRICS:
            study[key] = json.loads(value)
        elif "." in key:
            group, sub = key.split(".", 1)
            study.setdefault(group, {})[sub] = value
        else:
            study[key] = value
    return study


def run_study(out, seeds=20, jobs=None, t_max=None, progress=True, overrides=None):
    """Run what is missing, then write study.csv, summary.md and the figures; returns runs done."""
    spec = study_spec(seeds, t_max, overrides)
    outcome = run_campaign(spec, out, workers=jobs,
                           progress_stream=sys.stderr if progress else open(os.devnull, "w"),
                           report=print if progress else (lambda line: None))
    store = ResultStore(out)
    write_report(store, spec)
    planned = {(run.variant, run.sample): run for run in plan_runs(spec, draw_samples(spec))}
    presets = {run.preset for run in planned.values()}
    preset_d_bar = {preset: float(load_scenario(preset).mpc.d_bar[0]) for preset in presets}

    def d_bar(run):
        value = run.overrides.get("mpc.d_bar")
        return float(value[0]) if value is not None else preset_d_bar[run.preset]

    order = {name: i for i, name in enumerate(spec.variants)}
    rows = []
    for row in sorted(store.rows(), key=lambda r: (order[r["variant"]], r["sample"])):
        run = planned[(row["variant"], row["sample"])]
        rows.append(study_row(row, run, d_bar(run)))
    write_csv(rows, out / "study.csv")
    configurations = list(spec.variants)
    summary = summarize(rows, configurations)
    (out / "summary.md").write_text(summary_markdown(summary, seeds, overrides))
    (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    make_figures(rows, configurations, out)
    return outcome.done_now


def write_csv(rows, path):
    columns = list(rows[0])
    with open(path, "w", newline="") as stream:
        writer = csv.DictWriter(stream, fieldnames=columns)
        writer.writeheader()
        for row in rows:
            writer.writerow({k: json.dumps(v) if isinstance(v, (list, dict)) else v for k, v in row.items()})


def _spread(values):
    values = [v for v in values if v is not None]
    if not values:
        return {"median": None, "min": None, "max": None}
    return {"median": float(np.median(values)), "min": float(np.min(values)), "max": float(np.max(values))}


def summarize(rows, configurations):
    """Per configuration: success rate and the spread over seeds of the metrics the paper reports."""
    summary = {}
    for configuration in configurations:
        mine = [r for r in rows if r["configuration"] == configuration]
        bound_held = [max(r["tau_max_abs"]) <= 2000.0 + 1e-6 for r in mine]
        summary[configuration] = {
            "runs": len(mine),
            "success_rate": float(np.mean([r["waypoints_reached"] == r["waypoints_total"] for r in mine])),
            "input_bound_held_rate": float(np.mean(bound_held)),
            **{key: _spread([r[key] for r in mine]) for key in (
                "surge_mean_on_legs_mps", "surge_mean_mps", "roll_mean_deg", "roll_max_abs_deg",
                "cross_track_rms_m", "cross_track_max_m", "time_to_destination_s", "control_effort",
                "energy_wh", "tau_at_bound_samples", "tau_rms_on_legs", "tau_rms_at_turns")},
        }
    return summary


def summary_markdown(summary, seeds, overrides=None):
    def cell(spread, digits=2):
        if spread["median"] is None:
            return "n/a"
        return f"{spread['median']:.{digits}f} [{spread['min']:.{digits}f}, {spread['max']:.{digits}f}]"
    overrides = dict(overrides or {})
    waves = "waves on" if overrides.pop("waves.enabled", True) else "waves off"
    changed = "".join(f"; {key} = {yaml_value(value)}" for key, value in overrides.items())
    lines = ["# Study: the paper's claims over wave seeds", "",
             f"Median [min, max] over {seeds} wave seeds; plain loop, {waves}{changed}.", "",
             "| configuration | all waypoints | surge on legs [m/s] | max abs roll [deg] | mean roll [deg] | "
             "cross-track RMS [m] | control effort [kN] | energy [Wh] | time to destination [s] | "
             "RMS abs tau on legs / at turns |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for name, s in summary.items():
        effort = {k: (v / 1e3 if v is not None else None) for k, v in s["control_effort"].items()}
        lines.append(f"| {name} | {100 * s['success_rate']:.0f} % | {cell(s['surge_mean_on_legs_mps'])} | "
                     f"{cell(s['roll_max_abs_deg'], 1)} | {cell(s['roll_mean_deg'], 3)} | "
                     f"{cell(s['cross_track_rms_m'])} | {cell(effort, 0)} | {cell(s['energy_wh'], 1)} | "
                     f"{cell(s['time_to_destination_s'], 1)} | "
                     f"{s['tau_rms_on_legs']['median']:.0f} / {s['tau_rms_at_turns']['median']:.0f} |")
    return "\n".join(lines) + "\n"


def make_figures(rows, names, out):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    def values(key, name):
        return [r[key] for r in rows if r["configuration"] == name and r[key] is not None]

    fig, ax = plt.subplots(figsize=(9, 6))
    for preset, colour in (("paper", "tab:red"), ("tuned", "tab:blue")):
        for k, x in ((6, 1 / 6), (4, 1 / 4)):
            surge = values("surge_mean_on_legs_mps", f"{preset}-L/{k}")
            ax.scatter(np.full(len(surge), x) + (0.004 if preset == "tuned" else -0.004), surge, color=colour,
                       alpha=0.6, label=preset if k == 6 else None)
    ax.scatter([1 / 6, 1 / 4], [0.8, 1.0], marker="*", s=250, color="black", label="the paper")
    ax.set_xticks([1 / 6, 1 / 4], ["L/6 (0.5 m)", "L/4 (0.75 m)"])
    ax.set_xlabel("circle of acceptance rho_c")
    ax.set_ylabel("mean surge on the legs [m/s]")
    ax.legend()
    ax.grid(True)
    fig.suptitle("Surge speed against the circle of acceptance, one point per wave seed")
    fig.tight_layout()
    fig.savefig(out / "surge_vs_rho_c.png", dpi=100)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(9, 6))
    ax.boxplot([values("roll_max_abs_deg", n) for n in names], tick_labels=names)
    ax.axhline(12.5, color="black", linestyle="--", label="the paper: 12.5 deg")
    ax.set_yscale("log")
    ax.set_ylabel("max abs roll over the mission [deg]")
    ax.legend()
    ax.grid(True, which="both", alpha=0.3)
    plt.setp(ax.get_xticklabels(), rotation=20)
    fig.suptitle("Roll: distribution over wave seeds")
    fig.tight_layout()
    fig.savefig(out / "roll.png", dpi=100)
    plt.close(fig)

    fig, (top, bottom) = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    top.boxplot([values("cross_track_rms_m", n) for n in names])
    top.set_ylabel("cross-track RMS [m]")
    bottom.boxplot([np.array(values("control_effort", n)) / 1e3 for n in names], tick_labels=names)
    bottom.set_ylabel("control effort sum |d tau| [k]")
    for ax in (top, bottom):
        ax.grid(True, alpha=0.3)
    plt.setp(bottom.get_xticklabels(), rotation=20)
    fig.suptitle("Tracking and control effort per configuration")
    fig.tight_layout()
    fig.savefig(out / "tracking_effort.png", dpi=100)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(9, 4))
    rates = [100 * np.mean([r["waypoints_reached"] == r["waypoints_total"] for r in rows
                            if r["configuration"] == n]) for n in names]
    ax.bar(names, rates, color="tab:green")
    ax.set_ylim(0, 105)
    ax.set_ylabel("runs reaching every waypoint [%]")
    plt.setp(ax.get_xticklabels(), rotation=20)
    fig.suptitle("Success rate over wave seeds")
    fig.tight_layout()
    fig.savefig(out / "success.png", dpi=100)
    plt.close(fig)
