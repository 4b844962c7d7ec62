"""What the plain loop spends per sample outside the MPC step's QP solver: each piece of it timed per call, and
the loop itself with the MPC step's share.

The pieces (`loop_pieces`) are what auv_sim.sil.simulation does at every sample besides the QP solver's update
and solve: the true state's trip through odometry's frames (as_measured) and the reference's through a pose
(reference_as_published), the guidance's update, the MPC step's chi (Vehicle.chi) and its QP data
(MinimaxMpc.qp_data: A's values and the bounds), the wave filter's step, the plant's sample (Plant.step: the
saturation, the RK4, the finiteness check, the wrapped angles) and the RK4 alone, and the divergence check
(state_out_of_bounds). Each is given the samples of a run in order, the pieces alternated sample by
sample so that the machine's load falls on all of them alike: the figures to read are ratios measured in
one run (against other code: the same benchmark, alternated). Alone, a piece finds the caches as the
pieces before it left them; in the loop, as the MPC step did.

`loop_share` runs the whole loop (simulate) on DAQP and splits its time per sample into the MPC step
(MpcResult.solve_time, the controller's solve from its first line to its last) and the rest: what the
pieces above and the loop's own bookkeeping (the run log's appends) cost in the loop.
"""

import copy
import time

import numpy as np

from auv_guidance.core.assembly import build_guidance
from auv_mpc.core.minimax import MinimaxMpc
from auv_msgs_py.core.bounds import state_out_of_bounds
from auv_msgs_py.core.frames import as_measured, reference_as_published
from auv_msgs_py.core.params import deep_merge
from auv_msgs_py.core.vehicle import Vehicle, integrate_sample
from auv_sim.experiments.benchmarks.timing import percentiles
from auv_sim.sil.scenario import load_scenario
from auv_sim.sil.simulation import simulate
from auv_sim.simulator.assembly import SimulatedPlant


def loop_pieces(scenario, log):
    """Each piece of the plain loop but the MPC step's QP solver, timed per call over the samples of `log` (a run
    of `scenario`): the frames of its states and references, its guidance from its states, the MPC's chi and QP
    data of its states and references (the minimax MPC of the scenario's parameters), the wave filter, the plant
    replaying its applied inputs and wave forces, the RK4 of those samples alone, and the divergence check of its
    states.

    Returns
    -------
    dict
        Per piece ("as_measured", "reference_as_published", "guidance", "chi", "qp_data", "waves",
        "plant_sample", "rk4", "bounds") its percentiles [ms]; "plant_outside_rk4_p50_ms", the plant's sample
        less its RK4 at p50; "samples", how many were timed.
    """
    world = SimulatedPlant(scenario.plant)
    plant, waves = world.plant, world.waves
    guidance = build_guidance(scenario.guidance_setup)
    step = plant.sample_time / plant.substeps
    samples = len(log.tau)
    forces = [np.asarray(tau) + np.asarray(disturbance) for tau, disturbance in zip(log.tau, log.disturbance)]
    states = [np.concatenate([eta, nu]) for eta, nu in zip(log.eta, log.nu)]
    mpc = MinimaxMpc(Vehicle(scenario.control.vehicle), scenario.control.mpc)
    chis = [mpc.vehicle.chi(eta, nu) for eta, nu in zip(log.eta, log.nu)]
    calls = {
        "as_measured": lambda k: as_measured(log.eta[k], log.nu[k]),
        "reference_as_published": lambda k: reference_as_published(log.reference[k]),
        "guidance": lambda k: guidance.update(log.eta[k]),
        "chi": lambda k: mpc.vehicle.chi(log.eta[k], log.nu[k]),
        "qp_data": lambda k: mpc.qp_data(log.eta[k], log.nu[k], log.reference[k], chis[k]),
        "waves": lambda k: waves.step(),
        "plant_sample": lambda k: plant.step(log.tau[k], log.disturbance[k]),
        "rk4": lambda k: integrate_sample(plant.vehicle, states[k], forces[k], step, plant.substeps),
        "bounds": lambda k: state_out_of_bounds(log.eta[k], log.nu[k]),
    }
    times = {name: [] for name in calls}
    for k in range(samples):
        for name, call in calls.items():
            started = time.perf_counter()
            call(k)
            times[name].append(time.perf_counter() - started)
    rows = {name: percentiles(seconds) for name, seconds in times.items()}
    return {**rows, "plant_outside_rk4_p50_ms": rows["plant_sample"]["p50_ms"] - rows["rk4"]["p50_ms"],
            "samples": samples}


def loop_share(preset="paper", runs=3, overrides=None):
    """The plain loop of `preset` (with `overrides`, nested parameters) on DAQP per sample [us], of the run
    of median length among `runs` runs: the whole loop, its MPC steps and the rest."""
    scenario = load_scenario(preset, deep_merge(copy.deepcopy(overrides or {}), {"mpc": {"solver": "daqp"}}))
    splits = []
    for _ in range(runs):
        log = simulate(scenario)
        splits.append((log.wall_time / len(log.time) * 1e6, sum(log.solve_time) / len(log.time) * 1e6))
    loop_us, mpc_step_us = sorted(splits)[(runs - 1) // 2]
    return {"loop_us": loop_us, "mpc_step_us": mpc_step_us, "outside_mpc_us": loop_us - mpc_step_us, "runs": runs}
