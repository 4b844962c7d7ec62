"""Where the paper's figures come from: the ablation of the authors' simulation, summarised.

Reads the rows of the campaign `config/campaigns/authors-ablation.yaml` (docs/authors-loop.md, "Where the
paper's figures come from") and writes, for each configuration, the median [min, max] over
the wave seeds of every figure the paper claims (Sec. 4: surge about 0.8 m/s at rho_c = L/6
and 1 m/s at L/4 on the legs, roll mean 0.015 deg and max abs 12.5 deg, every waypoint,
|tau_i| <= 2000), counting the runs that blew up apart (their metrics are left out of the
spreads): the plant's state stopped being finite, or grew without bound while finite (a mean
surge above 10 m/s; with the velocity overwrite the state is reset each sample, so a run can
fly to t_max at 1e16 m/s). Outputs: ablation.csv (one row per run, with its replay command), summary.md,
summary.json, surge.png and roll.png.

    python -m auv_sim.experiments.ablation CAMPAIGN_DIR --out docs/ablation
"""

import argparse
import csv
import json
from pathlib import Path

import numpy as np

from auv_sim.experiments.campaign.store import ResultStore

PAPER = {"surge_L/6": 0.8, "surge_L/4": 1.0, "roll_mean_deg": 0.015, "roll_max_abs_deg": 12.5, "tau": 2000.0}
COLUMNS = ("variant", "waves.seed", "mission_complete", "blew_up", "waypoints_reached", "waypoints_total",
           "surge_mean_on_legs_mps", "roll_mean_deg", "roll_max_abs_deg", "tau_max_abs_max",
           "time_to_destination_s", "cross_track_rms_m", "failure", "command")


SURGE_BLOWN_UP_MPS = 10.0    # no run of this vehicle that stays a vehicle comes near it


def blew_up(row):
    """PlantDiverged ended the run, or the state ran away while finite."""
    if row["failure"] is not None and "not finite" in row["failure"]:
        return True
    return row["surge_mean_mps"] is not None and abs(row["surge_mean_mps"]) > SURGE_BLOWN_UP_MPS


def run_rows(rows, order):
    """One flat row per run, in the spec's variant order then by seed."""
    flat = []
    for row in sorted(rows, key=lambda r: (order[r["variant"]], r["waves.seed"])):
        flat.append({**{key: row.get(key) for key in COLUMNS if key in row},
                     "blew_up": blew_up(row), "tau_max_abs_max": float(np.max(row["tau_max_abs"]))})
    return [{key: r.get(key) for key in COLUMNS} for r in flat]


def _spread(values):
    values = [float(v) for v in values if v is not None]
    if not values:
        return None
    return {"median": float(np.median(values)), "min": float(np.min(values)), "max": float(np.max(values))}


def summarize(flat, variants):
    summary = {}
    for name in variants:
        mine = [r for r in flat if r["variant"] == name]
        flying = [r for r in mine if not r["blew_up"]]
        summary[name] = {
            "runs": len(mine),
            "blew_up": len(mine) - len(flying),
            "all_waypoints": sum(r["waypoints_reached"] == r["waypoints_total"] for r in mine),
            "tau_within_2000": sum(r["tau_max_abs_max"] <= PAPER["tau"] + 1e-6 for r in flying),
            "roll_max_within_12_5": sum(r["roll_max_abs_deg"] <= PAPER["roll_max_abs_deg"] for r in flying),
            **{key: _spread([r[key] for r in flying]) for key in (
                "surge_mean_on_legs_mps", "roll_mean_deg", "roll_max_abs_deg", "tau_max_abs_max",
                "time_to_destination_s", "cross_track_rms_m")},
        }
    return summary


def _cell(spread, digits):
    if spread is None:
        return "n/a"
    return f"{spread['median']:.{digits}f} [{spread['min']:.{digits}f}, {spread['max']:.{digits}f}]"


def summary_markdown(summary):
    lines = ["# Ablation: the authors' loop, switch by switch", "",
             "Median [min, max] over the runs that did not blow up (state not finite, or mean surge above "
             f"{SURGE_BLOWN_UP_MPS:g} m/s); counts out of the runs (20 wave seeds).",
             "The paper (Sec. 4): surge about 0.8 m/s at L/6 and 1 m/s at L/4, roll mean 0.015 deg and max abs "
             "12.5 deg, every waypoint, |tau| <= 2000.", "",
             "| configuration | blew up | all waypoints | surge on legs [m/s] | roll mean [deg] | max abs roll [deg] "
             "| roll <= 12.5 deg | max abs tau | tau <= 2000 | time to destination [s] |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for name, s in summary.items():
        flying = s["runs"] - s["blew_up"]
        lines.append(f"| {name} | {s['blew_up']} / {s['runs']} | {s['all_waypoints']} / {s['runs']} | "
                     f"{_cell(s['surge_mean_on_legs_mps'], 2)} | {_cell(s['roll_mean_deg'], 3)} | "
                     f"{_cell(s['roll_max_abs_deg'], 1)} | {s['roll_max_within_12_5']} / {flying} | "
                     f"{_cell(s['tau_max_abs_max'], 0)} | {s['tau_within_2000']} / {flying} | "
                     f"{_cell(s['time_to_destination_s'], 1)} |")
    return "\n".join(lines) + "\n"


def make_figures(flat, variants, out):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    def values(key, name):
        return [r[key] for r in flat if r["variant"] == name and not r["blew_up"] and r[key] is not None]

    for key, label, lines, log_scale, filename in (
            ("surge_mean_on_legs_mps", "mean surge on the legs [m/s]", ((0.8, "L/6: 0.8"), (1.0, "L/4: 1.0")),
             False, "surge.png"),
            ("roll_max_abs_deg", "max abs roll [deg]", ((12.5, "12.5 deg"),), True, "roll.png")):
        fig, ax = plt.subplots(figsize=(11, 5.5))
        data = [values(key, name) for name in variants]
        positions = [i + 1 for i, d in enumerate(data) if d]
        ax.boxplot([d for d in data if d], positions=positions)
        for x, d in zip(positions, [d for d in data if d]):
            ax.scatter(np.full(len(d), x), d, s=8, alpha=0.5, color="tab:blue")
        for y, text in lines:
            ax.axhline(y, color="black", linestyle="--", linewidth=0.8)
            ax.text(0.6, y, f"the paper, {text}", va="bottom", fontsize=8)
        ax.set_xticks(range(1, len(variants) + 1), variants, rotation=35, ha="right", fontsize=8)
        if log_scale:
            ax.set_yscale("log")
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.3)
        fig.suptitle(f"{label}: one point per wave seed (runs that blew up left out)")
        fig.tight_layout()
        fig.savefig(out / filename, dpi=90)
        plt.close(fig)


def write(campaign_dir, out):
    store = ResultStore(Path(campaign_dir))
    spec = store.recorded_spec()
    # the ingredients in their order, each at L/6 then L/4 (campaign.json keeps the names sorted)
    variants = sorted(spec["variants"], key=lambda name: (name.rsplit("-L/", 1)[0], name.endswith("L/4")))
    order = {name: i for i, name in enumerate(variants)}
    flat = run_rows([r for r in store.rows() if r["variant"] in order], order)
    out.mkdir(parents=True, exist_ok=True)
    with open(out / "ablation.csv", "w", newline="") as stream:
        writer = csv.DictWriter(stream, fieldnames=COLUMNS)
        writer.writeheader()
        writer.writerows(flat)
    summary = summarize(flat, variants)
    (out / "summary.md").write_text(summary_markdown(summary))
    (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    make_figures(flat, variants, out)
    return summary


def main(argv=None):
    parser = argparse.ArgumentParser(prog="python -m auv_sim.experiments.ablation", description=__doc__.split("\n")[0])
    parser.add_argument("campaign_dir", help="the --out directory of the authors-ablation campaign")
    parser.add_argument("--out", type=Path, required=True, help="where summary.md etc. go")
    args = parser.parse_args(argv)
    print(summary_markdown(write(args.campaign_dir, args.out)), end="")


if __name__ == "__main__":
    main()
