"""The shipped robustness campaigns (robustness.yaml, and robustness-harsh.yaml's larger box): their
samples are the same wherever they are flown, a small version of each runs end to end (every variant,
every kind of uncertainty drawn), and no draw of a box is a plant that cannot exist or that the
integration step cannot fly."""

import copy
import itertools
import os

import numpy as np
import pytest
import yaml

from auv_msgs_py.core.params import Section, deep_merge, package_config
from auv_msgs_py.core.vehicle import CENTER_OF_GRAVITY, Vehicle
from auv_sim.experiments.campaign.engine import run_campaign
from auv_sim.experiments.campaign.report import write_report
from auv_sim.experiments.campaign.runs import plan_runs
from auv_sim.experiments.campaign.sampling import draw_samples
from auv_sim.experiments.campaign.spec import load_spec
from auv_sim.experiments.campaign.store import ResultStore
from auv_sim.sil.overrides import nest
from auv_sim.sil.scenario import load_scenario
from auv_sim.sil.simulation import simulate
from auv_sim.simulator.model_error import ModelError

SPEC = package_config("auv_sim") / "campaigns" / "robustness.yaml"
HARSH_SPEC = package_config("auv_sim") / "campaigns" / "robustness-harsh.yaml"
# The smallest eigenvalue of M a draw may have [kg m^2]. The variants fly the inertias about the
# CG, so M_RB > 0 and M_A >= 0 for every draw (auv_sim.simulator.model_error); the lightest mode is
# then roll, decoupled with the CG on the x axis: s_I Ixx - s_A K_pdot >= 0.9 * 5.8 + 0.7 * 1.31
# = 6.137 at the box's corner (7.11 nominal). Read about the origin, 45 of these 512 draws give an
# indefinite M and 27 more a sway-yaw mode below 6 (40.8 nominal), 21 of which diverge within 10 s.
SMALLEST_MASS_EIGENVALUE = 6.0
# The harsher box's added mass goes down to 0.5 of the model's: 0.9 * 5.8 + 0.5 * 1.31 = 5.875.
SMALLEST_MASS_EIGENVALUE_HARSH = 5.8
MODEL_ERROR = "plant.model_error."


def small_version(tmp_path, runs, t_max_s, spec=SPEC):
    data = yaml.safe_load(spec.read_text())
    data.update(runs=runs, t_max_s=t_max_s)
    path = tmp_path / "robustness-small.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))     # the order of `vary` is the order of dimensions
    return load_spec(path)


def test_a_sample_draws_the_same_mismatched_plant_whatever_the_campaign_size(tmp_path):
    full = draw_samples(load_spec(SPEC))
    again = draw_samples(load_spec(SPEC))
    assert full == again                                 # drawn in the driver from the master seed alone
    smaller = draw_samples(small_version(tmp_path, 32, 600))
    assert smaller == full[:32]                          # sobol keeps its first samples as runs grows
    spec = load_spec(SPEC)
    planned = plan_runs(spec, full)
    for variant in spec.variants:                        # common random numbers: every variant, the same plant
        first = [r.varied for r in planned if r.variant == "minimax"]
        assert [r.varied for r in planned if r.variant == variant] == first


@pytest.mark.parametrize("shipped", [SPEC, HARSH_SPEC], ids=["robustness", "harsh"])
def test_a_small_robustness_campaign_runs_every_variant(tmp_path, shipped):
    spec = small_version(tmp_path, runs=2, t_max_s=15.0, spec=shipped)
    out = tmp_path / "out"
    run_campaign(spec, out, workers=2, progress_stream=open(os.devnull, "w"), report=lambda line: None)
    store = ResultStore(out)
    summary = write_report(store, spec)
    rows = store.rows()
    assert sorted({r["variant"] for r in rows}) == sorted(spec.variants) and len(rows) == 2 * len(spec.variants)
    assert (out / "report.md").is_file() and (out / "pass_rate.png").is_file()
    for row in rows:
        assert row["refused"] or row["simulated_time_s"] == 15.0
    assert set(summary["variants"]) == set(spec.variants)


def plant_vehicles(spec):
    """(variant, sample, the plant's Vehicle) of every planned run, the sample's model error read
    by the scenario's own reader over the variant's scenario."""
    planned = plan_runs(spec, draw_samples(spec))
    scenarios = {}
    for run in planned:
        if run.variant not in scenarios:
            scenarios[run.variant] = load_scenario(run.preset, nest(run.overrides))
        scenario = scenarios[run.variant]
        section = deep_merge(copy.deepcopy(scenario.parameters["plant"]["model_error"]),
                             nest(run.varied)["plant"]["model_error"])
        error = ModelError.from_section(Section(section, "plant.model_error"))
        yield run.variant, run.sample, Vehicle(error.apply(scenario.vehicle))


@pytest.mark.parametrize("shipped, floor", [(SPEC, SMALLEST_MASS_EIGENVALUE),
                                            (HARSH_SPEC, SMALLEST_MASS_EIGENVALUE_HARSH)], ids=["robustness", "harsh"])
def test_no_draw_of_the_box_gives_an_indefinite_or_nearly_singular_m(tmp_path, shipped, floor):
    spec = small_version(tmp_path, runs=512, t_max_s=600, spec=shipped)
    smallest = {}
    for variant, sample, plant in plant_vehicles(spec):
        assert plant.params.inertia_about == CENTER_OF_GRAVITY, variant
        assert np.linalg.eigvalsh(plant.mass_rigid_body)[0] > 0.0, (variant, sample)
        smallest[variant, sample] = plant.smallest_mass_eigenvalue
    assert len(smallest) == len(spec.variants) * 512
    assert min(smallest.values()) >= floor


@pytest.mark.parametrize("shipped", [SPEC, HARSH_SPEC], ids=["robustness", "harsh"])
def test_every_corner_of_the_plants_box_flies_its_first_second(shipped):
    """The RK4 step (0.0125 s) holds at the box's extremes: mass, inertia, added mass and damping at
    their bounds, with the strongest current across the path and the weakest thrusters."""
    spec = load_spec(shipped)
    bounds = {key: spec.vary[key].arguments for key in spec.vary if key.startswith(MODEL_ERROR)}
    assert len(bounds) == 4
    harshest = {"plant.current.speed_mps": spec.vary["plant.current.speed_mps"].arguments[1],
                "plant.current.direction_deg": 90.0,
                "plant.actuators.bound_scale": spec.vary["plant.actuators.bound_scale"].arguments[0],
                "simulation.t_max_s": 1.0}
    for corner in itertools.product(*bounds.values()):
        overrides = {**spec.variants["minimax"], **dict(zip(bounds, corner)), **harshest}
        log = simulate(load_scenario(spec.preset, nest(overrides)))
        assert log.fault is None and log.time[-1] == 1.0 and np.all(np.isfinite(log.nu)), corner
