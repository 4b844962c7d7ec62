"""The loop-pieces benchmark times what it says: each piece of the plain loop outside the MPC step's QP solver over
a run's samples, and the loop's time per sample as the MPC step's and the rest."""

import pytest

from auv_sim.experiments.benchmarks.loop_pieces import loop_pieces, loop_share
from auv_sim.sil.scenario import load_scenario
from auv_sim.sil.simulation import simulate

PIECES = ("as_measured", "reference_as_published", "guidance", "chi", "qp_data", "waves", "plant_sample", "rk4",
          "bounds")


def test_every_piece_is_timed_over_every_sample_of_the_run():
    scenario = load_scenario("paper", {"simulation": {"t_max_s": 3.0}})
    log = simulate(scenario)
    pieces = loop_pieces(scenario, log)
    assert pieces["samples"] == len(log.tau) == 30
    assert all(pieces[name]["max_ms"] >= pieces[name]["p50_ms"] > 0.0 for name in PIECES)
    assert pieces["plant_outside_rk4_p50_ms"] == pieces["plant_sample"]["p50_ms"] - pieces["rk4"]["p50_ms"]


def test_the_loop_is_its_mpc_steps_and_the_rest():
    overrides = {"simulation": {"t_max_s": 3.0}}
    share = loop_share(runs=3, overrides=overrides)
    assert share["runs"] == 3 and share["loop_us"] > share["mpc_step_us"] > 0.0
    assert share["outside_mpc_us"] == pytest.approx(share["loop_us"] - share["mpc_step_us"])
    assert overrides == {"simulation": {"t_max_s": 3.0}}        # the caller's overrides as they were
