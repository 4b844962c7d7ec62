"""The study (a campaign): end to end on two seeds, resumable, and the tuned preset's criteria."""

import csv
import json

import pytest

from auv_sim.experiments.campaign.store import ResultStore
from auv_sim.experiments.study import NOT_IN_STUDY, WALL_CLOCK_KEYS, run_study, study_spec
from auv_sim.sil.metrics import metrics_from_log
from auv_sim.sil.scenario import load_scenario
from auv_sim.sil.simulation import simulate

CONFIGURATIONS = tuple(study_spec().variants)
METRIC_KEYS = ("waypoints_reached", "waypoints_total", "closest_approach_m", "time_to_destination_s",
               "cross_track_rms_m", "cross_track_max_m", "surge_mean_mps", "surge_std_mps", "roll_mean_deg",
               "roll_max_abs_deg", "tau_max_abs", "tau_at_bound_samples", "solve_time_ms",
               "solver_status_counts", "energy_wh", "control_effort")


def read_csv(path, drop_wall_clock=True):
    with open(path) as stream:
        rows = list(csv.DictReader(stream))
    if drop_wall_clock:
        rows = [{k: v for k, v in row.items() if k not in WALL_CLOCK_KEYS} for row in rows]
    return rows


@pytest.fixture(scope="module")
def two_seed_study(tmp_path_factory):
    out = tmp_path_factory.mktemp("study")
    done = run_study(out, seeds=2, jobs=2, t_max=15.0, progress=False)
    return out, done


def test_two_seed_study_runs_end_to_end(two_seed_study):
    out, done = two_seed_study
    assert done == 2 * len(CONFIGURATIONS)
    rows = read_csv(out / "study.csv", drop_wall_clock=False)
    assert len(rows) == 2 * len(CONFIGURATIONS)
    assert {(r["configuration"], r["seed"]) for r in rows} == {(c, str(s)) for c in CONFIGURATIONS for s in (1, 2)}
    assert set(METRIC_KEYS) <= set(rows[0])
    for name in ("summary.md", "summary.json", "surge_vs_rho_c.png", "roll.png", "tracking_effort.png",
                 "success.png"):
        assert (out / name).stat().st_size > 0


def test_study_run_again_does_no_work(two_seed_study):
    out, _ = two_seed_study
    before = {p.name: p.stat().st_mtime_ns for p in ResultStore(out).part_files()}
    assert run_study(out, seeds=2, jobs=2, t_max=15.0, progress=False) == 0
    assert {p.name: p.stat().st_mtime_ns for p in ResultStore(out).part_files()} == before


def test_interrupted_study_restarts_to_the_same_csv(two_seed_study, tmp_path):
    out, _ = two_seed_study
    # What an interruption leaves: some batches written, one half-written, the rest missing.
    rows = sorted(ResultStore(out).rows(), key=lambda r: (r["variant"], r["sample"]))
    with ResultStore(tmp_path / "interrupted") as interrupted:
        interrupted.append(rows[:5])
        (interrupted.parts / "part-killed.parquet.tmp").write_bytes(b"PAR1 half")
    assert run_study(interrupted.directory, seeds=2, jobs=2, t_max=15.0, progress=False) == 2 * len(CONFIGURATIONS) - 5
    assert read_csv(interrupted.directory / "study.csv") == read_csv(out / "study.csv")


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_tuned_preset_meets_its_criteria(seed):
    metrics = metrics_from_log(simulate(load_scenario("tuned", {"waves": {"seed": seed}})))
    assert metrics["waypoints_reached"] == metrics["waypoints_total"] == 4
    assert metrics["roll_max_abs_deg"] <= 12.5
    assert metrics["surge_mean_on_legs_mps"] == pytest.approx(0.8, abs=0.1)
    assert max(metrics["tau_max_abs"]) <= 2000.0


def test_study_rows_are_the_simulate_metrics(two_seed_study):
    # A study row is exactly what `auv-sil simulate` reports for that configuration and seed.
    out, _ = two_seed_study
    scenario = load_scenario("tuned", {"waves": {"seed": 2}, "guidance": {"circle_of_acceptance_m": 0.75},
                                       "simulation": {"t_max_s": 15.0}})
    expected = metrics_from_log(simulate(scenario))
    with open(out / "study.csv") as stream:
        row = next(r for r in csv.DictReader(stream) if r["configuration"] == "tuned-L/4" and r["seed"] == "2")
    for key in set(expected) - set(WALL_CLOCK_KEYS) - set(NOT_IN_STUDY):
        value = expected[key]
        # As csv writes it: lists and mappings as JSON, None empty, the rest as str() (exact for floats).
        text = json.dumps(value) if isinstance(value, (list, dict)) else "" if value is None else str(value)
        assert row[key] == text, key


def test_set_reaches_every_configuration_and_its_row(tmp_path, capsys):
    """`study --set mpc.solver=daqp`: every configuration flies DAQP (its runs equal `simulate`
    with the same --set), the summary names it, and what the study varies is refused."""
    from auv_sim.cli import main
    spec = study_spec(seeds=1, overrides={"mpc.solver": "daqp"})
    assert all(variant["mpc.solver"] == "daqp" for variant in spec.variants.values())
    out = tmp_path / "daqp"
    assert main(["study", "--seeds", "1", "--t-max", "20", "--set", "mpc.solver=daqp", "--out", str(out)]) == 0
    assert "mpc.solver = daqp" in (out / "summary.md").read_text().splitlines()[2]
    row = next(r for r in csv.DictReader(open(out / "study.csv")) if r["configuration"] == "tuned-L/6")
    scenario = load_scenario("tuned", {"guidance": {"circle_of_acceptance_m": 0.5}, "mpc": {"solver": "daqp"},
                                       "waves": {"seed": 1}, "simulation": {"t_max_s": 20.0}})
    assert float(row["cross_track_rms_m"]) == metrics_from_log(simulate(scenario))["cross_track_rms_m"]
    capsys.readouterr()
    assert main(["study", "--seeds", "1", "--set", "guidance.circle_of_acceptance_m=1", "--out", str(out)]) == 2
    assert "--set guidance.circle_of_acceptance_m: the study varies" in capsys.readouterr().err
