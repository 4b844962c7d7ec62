"""The report's figures of a run that has barely begun: stopped before its first step, it has one state and no
sample of what acted, and its report is still drawn (a Ctrl-C at start-up once made it fail)."""

from auv_sim.recording.report import _figures
from auv_sim.sil.scenario import load_scenario
from auv_sim.sil.simulation import simulate


def test_a_run_stopped_before_its_first_step_still_has_every_figure(tmp_path):
    log = simulate(load_scenario("paper", {"simulation": {"t_max_s": 0.2}}))
    for name in ("time", "eta", "nu", "reference", "active", "leg_start", "leg_end"):
        setattr(log, name, getattr(log, name)[:1])
    for name in ("tau", "disturbance", "solve_time", "iterations", "status"):
        setattr(log, name, [])
    figures = _figures(log, 3.0, tmp_path)
    assert {"path_3d.png", "path_xy.png", "velocities.png", "inputs.png"} <= set(figures)
    assert all((tmp_path / name).stat().st_size > 0 for name in figures)
