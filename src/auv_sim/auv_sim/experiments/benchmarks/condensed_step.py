"""The MPC step in the condensed formulation (`mpc.formulation: condensed`, auv_mpc/core/condensed.py:
the minimax QP in the plan alone, on the cells of the errors' signs) against the epigraph QP's, both on
DAQP, over the states of a run on DAQP: the paper's minimax, the paper's nominal MPC (d_bar = 0: no
sign rows) and the BlueROV2 Heavy's (thruster space, 8 thrusts a step).

Both steps are timed whole (`MinimaxMpc.solve`, data update and solve, as the node takes it), state by
state in turn and over several rounds (fresh MPCs each), so that the load the machine carries at any
moment falls on both alike: the figures to read are the ratios of their percentiles.
"""

import time
from dataclasses import replace

import numpy as np

from auv_mpc.core.minimax import FORMULATIONS, MinimaxMpc
from auv_msgs_py.core.params import nest
from auv_msgs_py.core.vehicle import Vehicle
from auv_sim.experiments.benchmarks.timing import percentiles
from auv_sim.sil.scenario import load_scenario
from auv_sim.sil.simulation import simulate

CASES = {"paper": ("paper", {}), "paper_nominal": ("paper", {"mpc.d_bar": [0.0] * 6}),
         "bluerov2": ("bluerov2", {})}           # name -> (preset, overrides)


def condensed_step_cost(samples=None, rounds=3):
    """Each case's step in both formulations over the states of its run on DAQP, alternated.

    Parameters
    ----------
    samples : int, optional
        The run's length in samples (its first ones); None: the whole mission.
    rounds : int
        Passes over the states, each with fresh MPCs.

    Returns
    -------
    dict
        Per case: "epigraph" and "condensed", each its step's percentiles (ms); "p50_ratio" and
        "p99_ratio", condensed over epigraph; "max_plan_difference", the largest |dnu| difference of
        the two plans [m/s, rad/s]; "states".
    """
    results = {}
    for name, (preset, overrides) in CASES.items():
        settings = {"mpc.solver": "daqp", **overrides}
        if samples is not None:
            settings["simulation.t_max_s"] = samples * load_scenario(preset).sample_time
        scenario = load_scenario(preset, nest(settings))
        log = simulate(scenario)
        states = [tuple(np.asarray(v) for v in state) for state in zip(log.eta, log.nu, log.reference)][:-1]
        vehicle = Vehicle(scenario.vehicle)
        times = {formulation: [] for formulation in FORMULATIONS}
        difference = 0.0
        for _ in range(rounds):
            mpcs = {formulation: MinimaxMpc(vehicle, replace(scenario.mpc, formulation=formulation))
                    for formulation in FORMULATIONS}
            for eta, nu, y_ref in states:
                plans = []
                for formulation, mpc in mpcs.items():
                    started = time.perf_counter()
                    plans.append(mpc.solve(eta, nu, y_ref).dnu)
                    times[formulation].append(time.perf_counter() - started)
                difference = max(difference, float(np.max(np.abs(plans[0] - plans[1]))))
        rows = {formulation: percentiles(times[formulation]) for formulation in FORMULATIONS}
        results[name] = {**rows, "states": len(states), "max_plan_difference": difference,
                         **{f"{p}_ratio": rows["condensed"][f"{p}_ms"] / rows["epigraph"][f"{p}_ms"]
                            for p in ("p50", "p99")}}
    return results
