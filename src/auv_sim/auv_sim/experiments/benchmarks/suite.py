"""`auv-sil bench`: every benchmark of this package in turn over the paper run, and the tables it prints.

The run's states (seed 1, in order) drive the MPC, observer, latency, guidance, loop pieces and retune benchmarks; the
step's scaling with N and Nu takes every fourth. The mission runs and the floor each take their own
ROS domain, counting up from the one given. cvxpy, the MPC's baseline, is optional (the `bench`
extra): without it the baseline is left out and the bench says so.
"""

import importlib.util
import os
import platform
import time
from dataclasses import replace

import numpy as np

from auv_msgs_py.core.vehicle import Vehicle
from auv_sim.experiments.benchmarks.condensed_step import condensed_step_cost
from auv_sim.experiments.benchmarks.graph_floor import pubsub_floor, pubsub_floor_processes
from auv_sim.experiments.benchmarks.latency_cost import latency_cost
from auv_sim.experiments.benchmarks.loop_pieces import loop_pieces, loop_share
from auv_sim.experiments.benchmarks.mpc_step import cvxpy_baseline, horizon_scaling, mpc_steps, qp_assembly
from auv_sim.experiments.benchmarks.observer_and_guidance import guidance_cost, observer_cost
from auv_sim.experiments.benchmarks.plant import plant_step
from auv_sim.experiments.benchmarks.real_time import MISSION_MODES, integration_speed, mission_speed
from auv_sim.experiments.benchmarks.retune import retune_cost
from auv_sim.experiments.benchmarks.vehicle_mpc import vehicle_step_cost
from auv_sim.sil.provenance import environment
from auv_sim.sil.scenario import load_scenario
from auv_sim.sil.simulation import simulate


def run_benchmarks(domain_id=90, report=print):
    """The figures of every benchmark, as `auv-sil bench --json` writes them; `report` is given a line per stage."""
    scenario = load_scenario("paper")
    vehicle = Vehicle(scenario.vehicle)
    log = simulate(scenario)
    states = list(zip(log.eta, log.nu, log.reference))[:-1]
    results = {"date": time.strftime("%Y-%m-%d"), "machine": f"{platform.machine()}, {os.cpu_count()} cores, "
               f"Python {platform.python_version()}", "states": len(states), "environment": environment()}
    report(f"MPC step over {len(states)} states of the paper run (seed 1)")
    results["mpc_minimax"], osqp_plans = mpc_steps(vehicle, scenario.mpc, states)
    results["mpc_minimax_daqp"], daqp_plans = mpc_steps(vehicle, replace(scenario.mpc, solver="daqp"), states)
    results["osqp_vs_daqp_max_plan_difference"] = float(np.max(np.abs(osqp_plans - daqp_plans)))
    results["qp_assembly"] = qp_assembly(vehicle, scenario.mpc, states)
    results["mpc_nominal"], _ = mpc_steps(vehicle, replace(scenario.mpc, d_bar=np.zeros(6)), states)
    report("the MPC step on DAQP condensed to the plan alone against the epigraph QP, alternated")
    results["condensed_step"] = condensed_step_cost()
    results["observer_cost"] = observer_cost(scenario, states)
    report("latency-aware control at 0-3 samples of age, its prediction in machine code and in Python")
    results["latency_cost"] = latency_cost(scenario, states)
    results["guidance_cost"] = guidance_cost(scenario, states)
    report("the plain loop's pieces outside the MPC step's solver, alternated, and its time outside the step on DAQP")
    results["loop_pieces"] = loop_pieces(scenario, log)
    results["loop_share"] = loop_share()
    results["retune_cost"] = retune_cost(scenario, states)
    report("the MPC step on the BlueROV2 Heavy (8 thrusters) against the Naminow-D's, DAQP, alternated")
    results["vehicle_step_cost"] = vehicle_step_cost()
    if importlib.util.find_spec("cvxpy") is None:
        report("cvxpy is not installed (pip install -e '.[bench]', as `make bench` does): no cvxpy baseline")
        results["cvxpy_minimax"] = None
    else:
        report("cvxpy (DPP) baseline")
        results["cvxpy_minimax"], results["cvxpy_max_plan_difference"] = cvxpy_baseline(vehicle, scenario.mpc,
                                                                                        states)
        results["cvxpy_speed_ratio_p50"] = results["cvxpy_minimax"]["p50_ms"] / results["mpc_minimax"]["p50_ms"]
    report("scaling with N and Nu")
    results["scaling_horizon"], results["scaling_control_horizon"] = horizon_scaling(vehicle, scenario.mpc,
                                                                                      states[::4])
    results["plant_step"] = plant_step(scenario)
    report("the paper mission: plain loop and graph on one executor (OSQP, DAQP), graph as processes")
    results["mission"] = {f"{mode}, {solver}": mission_speed(mode, solver, domain_id + i)
                          for i, (mode, solver) in enumerate(MISSION_MODES)}
    report("the plain loop on DAQP, its RK4 as shipped and in Python, alternated")
    results["plain_loop_integration"] = integration_speed(domain_id)
    report("the floor: an empty 3-hop round trip on the events executor, in one process and across three")
    results["pubsub_floor"] = pubsub_floor(domain_id + len(MISSION_MODES))
    results["pubsub_floor_processes"] = pubsub_floor_processes(domain_id + len(MISSION_MODES) + 1)
    return results


LOOP_PIECES = (("as_measured", "odometry's frames (as_measured)"),
               ("reference_as_published", "the reference's (reference_as_published)"), ("guidance", "guidance"),
               ("chi", "the MPC's chi"), ("qp_data", "its QP data (qp_data)"), ("waves", "waves"),
               ("plant_sample", "the plant's sample"), ("rk4", "of which its RK4"), ("bounds", "the divergence check"))


def _cpu(row):
    return f"{row['cpu_p50_ms']:.3f} / {row['cpu_p99_ms']:.3f} / {row['cpu_max_ms']:.2f}"


def format_results(results):
    """The figures of run_benchmarks as the tables and lines `auv-sil bench` prints."""
    mm, nom, cv = results["mpc_minimax"], results["mpc_nominal"], results["cvxpy_minimax"]
    lines = [f"Benchmarks, {results['date']}, {results['machine']}", "",
             "| MPC step (update + solve) | p50 [ms] | p99 [ms] | max [ms] | CPU p50 / p99 / max [ms] "
             "| iterations p50 / p99 |",
             "|---|---|---|---|---|---|"]
    daqp = results["mpc_minimax_daqp"]
    for name, row in (("minimax, N = 10, Nu = 2, OSQP", mm), ("minimax, N = 10, Nu = 2, DAQP", daqp),
                      ("nominal (d_bar = 0), OSQP", nom)):
        lines.append(f"| {name} | {row['p50_ms']:.3f} | {row['p99_ms']:.3f} | {row['max_ms']:.2f} | {_cpu(row)} | "
                     f"{row['iterations_p50']:.0f} / {row['iterations_p99']:.0f} |")
    if cv is not None:
        lines.append(f"| cvxpy + DPP baseline, minimax | {cv['p50_ms']:.3f} | {cv['p99_ms']:.3f} | "
                     f"{cv['max_ms']:.2f} | | |")
    cost = results["observer_cost"]
    for name, label in (("plain", "minimax, DAQP, timed whole"), ("observer", "minimax + observer, DAQP, timed whole")):
        row = cost[name]
        lines.append(f"| {label} | {row['p50_ms']:.3f} | {row['p99_ms']:.3f} | {row['max_ms']:.2f} | | |")
    qa = results["qp_assembly"]
    lines.append(f"| of which the QP's assembly (chi, A, l, u) | {qa['p50_ms']:.3f} | {qa['p99_ms']:.3f} | "
                 f"{qa['max_ms']:.2f} | {_cpu(qa)} | |")
    lines += ["", f"Largest |U_OSQP - U_DAQP| over the run: {results['osqp_vs_daqp_max_plan_difference']:.1e}"]
    lines += ["", f"The observer adds {100 * (cost['p50_ratio'] - 1):.1f} % to the DAQP step (p50, alternated)"]
    condensed = results["condensed_step"]
    lines += ["", "The MPC step on DAQP, condensed (mpc.formulation: condensed) against the epigraph QP, alternated, "
              "p50 / p99 [ms]: " + "; ".join(
                  f"{name} ({row['states']} states) {row['condensed']['p50_ms']:.3f} / "
                  f"{row['condensed']['p99_ms']:.3f} against {row['epigraph']['p50_ms']:.3f} / "
                  f"{row['epigraph']['p99_ms']:.3f}, "
                  f"{row['p50_ratio']:.2f} / {row['p99_ratio']:.2f} times, plans within "
                  f"{row['max_plan_difference']:.0e}" for name, row in condensed.items())]
    vehicles = results["vehicle_step_cost"]
    lines += ["", f"The MPC step on DAQP over {vehicles['states']} states of each preset's mission, alternated: the "
              f"Naminow-D ({vehicles['naminow_d']['inputs']} inputs) {vehicles['naminow_d']['p50_ms']:.3f} ms, the "
              f"BlueROV2 Heavy ({vehicles['bluerov2']['inputs']} thrusters) {vehicles['bluerov2']['p50_ms']:.3f} ms at "
              f"p50: {vehicles['p50_ratio']:.2f} times"]
    for solver, row in results["retune_cost"].items():
        lines += ["", f"A live change of mpc.q ({solver}): rebuild {row['rebuild']['p50_ms']:.3f} ms (p99 "
                  f"{row['rebuild']['p99_ms']:.3f}), first solve after it {row['first_solve']['p50_ms']:.3f} ms, "
                  f"together {row['p50_ratio']:.1f} warm steps ({row['warm_step']['p50_ms']:.3f} ms; p50)"]
    guidance = results["guidance_cost"]
    lines += ["", "Guidance update, p50 [ms]: " + ", ".join(
        f"{law} {row['p50_ms']:.4f} ({guidance['p50_ratio_to_los'][law]:.2f} of los)"
        for law, row in guidance.items() if law != "p50_ratio_to_los")]
    pieces, share = results["loop_pieces"], results["loop_share"]
    lines += ["", "The plain loop's pieces outside the MPC step's solver, per call over the "
              f"{pieces['samples']} samples of the paper run, alternated, p50 [us]: " + ", ".join(
                  f"{label} {1e3 * pieces[name]['p50_ms']:.1f}" for name, label in LOOP_PIECES) +
              f"; the plant's sample less its RK4 {1e3 * pieces['plant_outside_rk4_p50_ms']:.1f}",
              f"In the plain loop on DAQP (the median of {share['runs']} runs): {share['loop_us']:.0f} us per sample, "
              f"of which the MPC step {share['mpc_step_us']:.0f} us and the rest {share['outside_mpc_us']:.0f} us"]
    if cv is not None:
        lines += ["", f"cvxpy / this (p50): {results['cvxpy_speed_ratio_p50']:.1f}x; largest plan difference at "
                  f"tolerance 1e-8: {results['cvxpy_max_plan_difference']:.1e}"]
    lines += ["", "| N (Nu = 2) | p50 [ms] | p99 [ms] |   | Nu (N = 20) | p50 [ms] | p99 [ms] |",
              "|---|---|---|---|---|---|---|"]
    for (n, a), (nu, b) in zip(results["scaling_horizon"].items(), results["scaling_control_horizon"].items()):
        lines.append(f"| {n} | {a['p50_ms']:.3f} | {a['p99_ms']:.3f} | "
                     f"| {nu} | {b['p50_ms']:.3f} | {b['p99_ms']:.3f} |")
    latency = results["latency_cost"]
    loaded = "loaded" if latency["compiled"] else "absent"
    lines += ["", f"Latency-aware control (DAQP minimax, timed whole, alternated; the plain step "
              f"{latency['plain']['p50_ms']:.3f} ms at p50; machine code {loaded}):", "",
              "| RK4 | age [samples] | step p50 [ms] | step / plain | prediction p50 [ms] "
              "| prediction / plain step | step / plain on the same states |", "|---|---|---|---|---|---|---|"]
    for name, row in latency.items():
        if name not in ("plain", "compiled"):
            integration, age = name.split(", age ")
            same = f"{row['p50_ratio_same_states']:.3f}" if "p50_ratio_same_states" in row else ""
            lines.append(f"| {integration} | {age} | {row['p50_ms']:.3f} | {row['p50_ratio']:.3f} | "
                         f"{row['predict_p50_ms']:.4f} | {row['predict_share']:.3f} | {same} |")
    plant = results["plant_step"]
    lines += ["", f"Plant step: {plant['per_sample_us']:.0f} us per 0.1 s sample, {plant['cpu_per_sample_us']:.0f} us "
              f"CPU ({plant['substeps']} RK4 substeps; machine code {'loaded' if plant['compiled'] else 'absent'}); in "
              f"Python {plant['python_per_sample_us']:.0f} us, {plant['python_cpu_per_sample_us']:.0f} us CPU: "
              f"Python / shipped {plant['python_over_shipped']:.2f} (alternated blocks)", "",
              "| paper mission | real-time factor (wall) | of which start-up [s] | the loop from its first step "
              "| sim s per CPU s | peak RSS of the run's process [MiB] |", "|---|---|---|---|---|---|"]
    for mode, row in results["mission"].items():
        per_cpu = "" if row["sim_s_per_cpu_s"] is None else f"{row['sim_s_per_cpu_s']:.1f}"
        loop = "" if row["loop_real_time_factor"] is None else f"{row['loop_real_time_factor']:.1f}x"
        lines.append(f"| {mode} | {row['real_time_factor']:.1f}x | {row['start_up_s']:.2f} | {loop} | {per_cpu} | "
                     f"{row['peak_rss_mib']:.0f} |")
    shipped, python = results["plain_loop_integration"]["shipped"], results["plain_loop_integration"]["python"]
    lines += ["", "Plain loop on DAQP, real-time factor, median (range) of alternated runs: RK4 as shipped "
              f"{shipped['median']:.1f}x ({shipped['low']:.1f}-{shipped['high']:.1f}), in Python "
              f"{python['median']:.1f}x ({python['low']:.1f}-{python['high']:.1f}): shipped / Python "
              f"{results['plain_loop_integration']['shipped_over_python']:.2f}"]
    for key, where in (("pubsub_floor", "on one EventsExecutor"), ("pubsub_floor_processes",
                                                                   "in three processes (one hop each)")):
        floor = results[key]
        lines += ["", f"Floor: an empty round trip over 3 pub/sub hops {where} takes "
                  f"{floor['mean_ms']:.3f} ms (p50 {floor['p50_ms']:.3f}, p99 {floor['p99_ms']:.3f}): at most "
                  f"{floor['real_time_factor_bound']:.0f}x real time for any lockstep graph so run at Ts = 0.1 s"]
    return "\n".join(lines)
