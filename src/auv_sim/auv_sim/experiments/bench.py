"""`auv-sil bench`: where the project stands on speed, against a straightforward baseline.

* MPC step (data update and solve, as the node does it) over the states of a recorded
  paper run, minimax on each QP backend (OSQP, DAQP) and nominal, and the QP's assembly
  (chi, c, A's values and the bounds) alone; the same minimax problem written the way a typical
  user would, in cvxpy with Parameters (DPP) on the same solver, as the baseline
  (solutions checked equal within 1e-4 at a tight tolerance, then timed at the preset's);
* scaling of the step with the horizon N and the control horizon Nu;
* the plant's step; the real-time factor and peak memory of the paper mission in the
  plain loop (on each backend), in the ROS graph on one executor, and with the nodes as
  processes (the whole run's, and the loop's from its first step: a graph's start-up, the
  node processes' imports and DDS discovery, is given apart); and the floor under the graph:
  an empty message round trip over three publisher/subscriber hops (as plant -> guidance ->
  MPC -> plant) on the graph's executor, in one process and with one hop per process.
Times are wall-clock on this machine, and beside them the CPU time of the timed thread
(or process), which a machine shared with other work disturbs far less (a preempted step
shows in its wall time, p99 and max above all, not in its CPU time): compare ratios
measured in one run.
"""

import importlib.util
import json
import os
import platform
import subprocess
import sys
import time
from dataclasses import replace

import numpy as np

from auv_guidance.core.los import LAWS, LosGuidance
from auv_mpc.core.controller import controller_tuning, retuned
from auv_mpc.core.minimax import MinimaxMpc
from auv_msgs_py.core.params import flatten
from auv_msgs_py.core.vehicle import Vehicle
from auv_msgs_py.ros.dds import dds_environment
from auv_sim.sil.provenance import environment
from auv_sim.sil.scenario import load_scenario
from auv_sim.sil.simulation import simulate
from auv_sim.simulator.plant import Plant

TIGHT = {"eps_abs": 1e-8, "eps_rel": 1e-8, "max_iter": 400000}


def percentiles(seconds, prefix=""):
    ms = 1e3 * np.asarray(seconds)
    return {f"{prefix}p50_ms": float(np.percentile(ms, 50)), f"{prefix}p99_ms": float(np.percentile(ms, 99)),
            f"{prefix}max_ms": float(np.max(ms))}


def mpc_steps(vehicle, params, states):
    """Step times and iterations of a fresh MPC driven through `states` in order."""
    mpc = MinimaxMpc(vehicle, params)
    times, cpu, iterations, plans = [], [], [], []
    for eta, nu, y_ref in states:
        cpu_started = time.thread_time()
        result = mpc.solve(eta, nu, y_ref)
        cpu.append(time.thread_time() - cpu_started)
        times.append(result.solve_time)
        iterations.append(result.iterations)
        plans.append(result.dnu.ravel())
    return {**percentiles(times), **percentiles(cpu, "cpu_"), "iterations_p50": float(np.percentile(iterations, 50)),
            "iterations_p99": float(np.percentile(iterations, 99))}, np.array(plans)


def observer_cost(scenario, states):
    """The disturbance observer's share of the MPC step (DAQP): the plain MPC and the same MPC
    with the observer (controller.observer), each call timed whole (the observer's chi and update
    are outside MpcResult.solve_time), the two alternated state by state so that the machine's
    load falls on both alike. Returns each one's percentiles and the ratio of their p50."""
    vehicle = Vehicle(scenario.vehicle)
    mpc = replace(scenario.mpc, solver="daqp")
    observed = replace(scenario.controller, observer=replace(scenario.controller.observer, enabled=True))
    controllers = {"plain": scenario.controller.build(vehicle, mpc), "observer": observed.build(vehicle, mpc)}
    times = {name: [] for name in controllers}
    for eta, nu, y_ref in states:
        for name, controller in controllers.items():
            started = time.perf_counter()
            controller.solve(eta, nu, y_ref)
            times[name].append(time.perf_counter() - started)
    rows = {name: percentiles(seconds) for name, seconds in times.items()}
    return {**rows, "p50_ratio": rows["observer"]["p50_ms"] / rows["plain"]["p50_ms"]}


def retune_cost(scenario, states, changes=60):
    """What a live change of the MPC's weights costs, per backend: the rebuild (auv_mpc.core.controller
    .retuned: the QP's constant data assembled, the backend set up again) and the first solve after it,
    which starts cold, against a warm step at the same state. `changes` states of the run, each with a
    change of mpc.q (two values in turn, so that each is one)."""
    vehicle = Vehicle(scenario.vehicle)
    rows = {}
    for solver in ("osqp", "daqp"):
        tuning = controller_tuning({**flatten(scenario.parameters), "mpc.solver": solver}, scenario.sample_time,
                                   scenario.input_bound, scenario.odometry.delay_samples)
        controller = scenario.controller.build(vehicle, replace(scenario.mpc, solver=solver))
        times = {"rebuild": [], "first_solve": [], "warm_step": []}
        for index, (eta, nu, y_ref) in enumerate(states[::max(1, len(states) // changes)]):
            controller.solve(eta, nu, y_ref)
            started = time.perf_counter()
            controller.solve(eta, nu, y_ref)
            times["warm_step"].append(time.perf_counter() - started)
            tuning.stage({"mpc.q": [6.0 - index % 2] * 3 + [0.1] * 3})
            started = time.perf_counter()
            controller = retuned(controller, *tuning.take(0))
            times["rebuild"].append(time.perf_counter() - started)
            started = time.perf_counter()
            controller.solve(eta, nu, y_ref)
            times["first_solve"].append(time.perf_counter() - started)
        rows[solver] = {name: percentiles(seconds) for name, seconds in times.items()}
        rows[solver]["p50_ratio"] = ((rows[solver]["rebuild"]["p50_ms"] + rows[solver]["first_solve"]["p50_ms"])
                                     / rows[solver]["warm_step"]["p50_ms"])
    return rows


def guidance_cost(scenario, states):
    """One guidance update per law (LOS, ILOS, ALOS) over the run's poses, alternated pose by pose:
    each law's percentiles and its p50 against the paper's LOS."""
    guides = {law: LosGuidance(replace(scenario.guidance, law=law), scenario.mission.positions_ned())
              for law in LAWS}
    times = {law: [] for law in guides}
    for eta, _, _ in states:
        for law, guide in guides.items():
            started = time.perf_counter()
            guide.update(eta)
            times[law].append(time.perf_counter() - started)
    rows = {law: percentiles(seconds) for law, seconds in times.items()}
    return {**rows, "p50_ratio_to_los": {law: rows[law]["p50_ms"] / rows["los"]["p50_ms"] for law in rows}}


class CvxpyMinimax:
    """The minimax QP as a typical cvxpy user writes it: Parameters for the data (DPP)."""

    def __init__(self, mpc, **solver_options):
        import cvxpy as cp
        params = mpc.params
        n_u, n_t = 6 * params.control_horizon, 6 * params.horizon
        self._mpc, self._options = mpc, solver_options
        self.u, self.t = cp.Variable(n_u), cp.Variable(n_t)
        self.c, self.g = cp.Parameter(n_t), cp.Parameter((n_t, n_u))
        self.low, self.high = cp.Parameter(n_u), cp.Parameter(n_u)
        q, d_bar = np.tile(params.q, params.horizon), np.tile(params.d_bar, params.horizon)
        r = np.kron(np.eye(params.control_horizon), params.r)
        m = np.kron(np.eye(params.control_horizon), mpc.vehicle.mass / params.sample_time)
        error = self.c + self.g @ self.u
        objective = cp.quad_form(self.u, r) + cp.sum(cp.multiply(q, cp.square(self.t))
                                                     + 2 * cp.multiply(q * d_bar, self.t))
        self.problem = cp.Problem(cp.Minimize(objective),
                                  [error <= self.t, -self.t <= error, self.low <= m @ self.u, m @ self.u <= self.high])
        assert self.problem.is_dpp()

    def solve(self, eta, nu, y_ref):
        started = time.perf_counter()
        params = self._mpc.params
        self.c.value, self.g.value = self._mpc.prediction(eta, nu, y_ref)
        chi = self._mpc.vehicle.chi(np.asarray(eta), np.asarray(nu))
        self.low.value = np.tile(-params.input_bound - chi, params.control_horizon)
        self.high.value = np.tile(params.input_bound - chi, params.control_horizon)
        self.problem.solve(solver="OSQP", warm_start=True, **self._options)
        return self.u.value, time.perf_counter() - started


def qp_assembly(vehicle, params, states):
    """Time of the QP's data alone (chi, then A's values and the bounds), per sample."""
    mpc = MinimaxMpc(vehicle, params)
    times, cpu = [], []
    for eta, nu, y_ref in states:
        started, cpu_started = time.perf_counter(), time.thread_time()
        mpc.qp_data(eta, nu, y_ref, vehicle.chi(eta, nu))
        cpu.append(time.thread_time() - cpu_started)
        times.append(time.perf_counter() - started)
    return {**percentiles(times), **percentiles(cpu, "cpu_")}


def pubsub_floor(domain_id, round_trips=2000, hops=(0, 1, 2)):
    """Round trips of an empty message over three hops (hop i reads hop i-1's topic and writes
    its own), the `hops` given running here as nodes on one EventsExecutor.

    The graph's sample is the same shape (odometry -> guidance -> reference -> MPC ->
    wrench -> plant) with the same QoS and executor; 0.1 s over the round trip is the
    real-time factor no lockstep graph on this machine can exceed. With every hop here it
    is the in-process graph's floor; with one hop per process (pubsub_floor_processes), the
    node processes'. Hop 0 times the trips and returns them; a process without hop 0
    forwards until it is stopped or its parent is gone (it returns None then).
    """
    import rclpy
    from rclpy.experimental import EventsExecutor
    from rclpy.signals import SignalHandlerOptions
    from std_msgs.msg import Empty

    from auv_msgs_py.ros.qos import INPUT_QOS, STREAM_QOS
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=domain_id, signal_handler_options=SignalHandlerOptions.NO)
    executor = EventsExecutor(context=context)
    try:
        nodes = {i: rclpy.create_node(f"floor_{i}", context=context) for i in hops}
        publishers = {i: node.create_publisher(Empty, f"/floor/hop_{i}", STREAM_QOS) for i, node in nodes.items()}
        stamps = []

        def forward(i):
            def on_message(msg):
                if i == 0:
                    stamps.append(time.perf_counter())
                    if len(stamps) > round_trips:
                        return
                publishers[i].publish(msg)
            return on_message

        for i, node in nodes.items():
            # Volatile readers: a hop that matches late gets no replayed history (one message in the ring).
            node.create_subscription(Empty, f"/floor/hop_{(i - 1) % 3}", forward(i), INPUT_QOS)
            executor.add_node(node)
        if 0 not in hops:
            parent = os.getppid()
            while os.getppid() == parent:     # until the caller stops this process, or is gone itself
                executor.spin_once(timeout_sec=1.0)
            return None
        # Every hop's writer and reader discovered (seen from here), then a moment for their matching.
        deadline, look = time.monotonic() + 30.0, nodes[0]
        while any(look.count_publishers(f"/floor/hop_{i}") < 1 or look.count_subscribers(f"/floor/hop_{i}") < 1
                  for i in range(3)):
            if time.monotonic() > deadline:
                raise RuntimeError("floor benchmark: the three hops did not discover each other in 30 s")
            executor.spin_once(timeout_sec=0.05)
        settle = time.monotonic() + (0.0 if len(hops) == 3 else 1.0)
        while time.monotonic() < settle:
            executor.spin_once(timeout_sec=0.05)
        publishers[0].publish(Empty())
        heard, since = 0, time.monotonic()
        while len(stamps) <= round_trips:
            executor.spin_once(timeout_sec=1.0)
            if len(stamps) != heard:
                heard, since = len(stamps), time.monotonic()
            elif time.monotonic() - since > 10.0:       # a hop is gone (a hop process died): no trip comes back
                raise RuntimeError(f"floor benchmark: no round trip for 10 s after {len(stamps)} of them")
        trips = np.diff(stamps)
        return {**percentiles(trips), "mean_ms": float(1e3 * np.mean(trips)),
                "real_time_factor_bound": float(0.1 / np.mean(trips))}
    finally:
        executor.shutdown()
        rclpy.shutdown(context=context)


_HOP = """
import sys
from auv_sim.experiments.bench import pubsub_floor
pubsub_floor(int(sys.argv[1]), hops=(int(sys.argv[2]),))
"""


def pubsub_floor_processes(domain_id, round_trips=2000):
    """pubsub_floor with each hop in a process of its own: the floor under `--processes`."""
    env = dds_environment()
    hops = [subprocess.Popen([sys.executable, "-c", _HOP, str(domain_id), str(i)], env=env) for i in (1, 2)]
    try:
        return pubsub_floor(domain_id, round_trips, hops=(0,))
    finally:
        for hop in hops:
            hop.terminate()
            try:
                hop.wait(timeout=10)
            except subprocess.TimeoutExpired:
                hop.kill()
                hop.wait()


def cvxpy_baseline(vehicle, params, states, check_states=60):
    """(timing of the cvxpy formulation, largest |U_cvxpy - U_ours| at a tight tolerance)."""
    tight = replace(params, **TIGHT)
    ours, theirs = MinimaxMpc(vehicle, tight), CvxpyMinimax(MinimaxMpc(vehicle, tight), eps_abs=1e-8,
                                                            eps_rel=1e-8, max_iter=400000, polish=True)
    difference = 0.0
    for eta, nu, y_ref in states[:check_states]:
        plan = ours.solve(eta, nu, y_ref).dnu.ravel()
        difference = max(difference, float(np.max(np.abs(theirs.solve(eta, nu, y_ref)[0] - plan))))
    baseline = CvxpyMinimax(MinimaxMpc(vehicle, params), eps_abs=params.eps_abs, eps_rel=params.eps_rel,
                            max_iter=params.max_iter, polish=params.polishing, alpha=1.8, check_termination=10)
    times = [baseline.solve(*state)[1] for state in states]
    return percentiles(times), difference


def plant_step(scenario, samples=2000):
    vehicle = Vehicle(scenario.vehicle)
    plant = Plant(vehicle, scenario.sample_time, scenario.integration_step, scenario.input_bound,
                  eta0=scenario.initial_eta)
    tau = np.array([50.0, 10.0, 60.0, 0.0, 80.0, 5.0])
    started, cpu_started = time.perf_counter(), time.thread_time()
    for _ in range(samples):
        plant.step(tau)
    return {"per_sample_us": (time.perf_counter() - started) / samples * 1e6,
            "cpu_per_sample_us": (time.thread_time() - cpu_started) / samples * 1e6, "substeps": plant.substeps}


_CHILD = """
import json, sys, time
from auv_sim.experiments.memory import peak_rss_mib
from auv_sim.sil.scenario import load_scenario
mode, domain_id, solver = sys.argv[1], int(sys.argv[2]), sys.argv[3]
scenario = load_scenario("paper", {"mpc": {"solver": solver}})
cpu_started = time.process_time()
if mode == "plain":
    from auv_sim.sil.simulation import simulate
    log = simulate(scenario)
else:
    from auv_sim.graph.bringup import run_graph
    log, _ = run_graph(scenario, processes=(mode == "processes"), domain_id=domain_id)
cpu = time.process_time() - cpu_started   # this process's threads (DDS included); not the node processes
loop_wall = log.wall_time - log.start_up_s     # from the loop's first step on
print(json.dumps({"real_time_factor": log.time[-1] / log.wall_time, "complete": log.complete,
                  "start_up_s": log.start_up_s,
                  "loop_real_time_factor": (log.time[-1] - log.time[1]) / loop_wall if loop_wall > 0 else None,
                  "sim_s_per_cpu_s": None if mode == "processes" else log.time[-1] / cpu,
                  "peak_rss_mib": peak_rss_mib()}))   # this process's: as processes, the launcher's
"""
MISSION_MODES = (("plain", "osqp"), ("plain", "daqp"), ("graph", "osqp"), ("graph", "daqp"), ("processes", "osqp"),
                 ("processes", "daqp"))


def mission_speed(mode, solver, domain_id):
    """Real-time factor and peak resident memory of the paper mission, in a fresh process."""
    env = dds_environment()
    done = subprocess.run([sys.executable, "-c", _CHILD, mode, str(domain_id), solver], capture_output=True,
                          text=True, env=env, timeout=900)
    if done.returncode != 0:
        raise RuntimeError(f"{mode} run ({solver}) failed:\n{done.stderr[-2000:]}")
    return json.loads(done.stdout.strip().splitlines()[-1])


def run_benchmarks(domain_id=90, report=print):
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
    results["observer_cost"] = observer_cost(scenario, states)
    results["guidance_cost"] = guidance_cost(scenario, states)
    results["retune_cost"] = retune_cost(scenario, states)
    if importlib.util.find_spec("cvxpy") is None:
        report("cvxpy is not installed (pip install -e '.[bench]', as `make bench` does): no cvxpy baseline")
        results["cvxpy_minimax"] = None
    else:
        report("cvxpy (DPP) baseline")
        results["cvxpy_minimax"], results["cvxpy_max_plan_difference"] = cvxpy_baseline(vehicle, scenario.mpc,
                                                                                        states)
        results["cvxpy_speed_ratio_p50"] = results["cvxpy_minimax"]["p50_ms"] / results["mpc_minimax"]["p50_ms"]
    report("scaling with N and Nu")
    subset = states[::4]
    results["scaling_horizon"] = {n: mpc_steps(vehicle, replace(scenario.mpc, horizon=n, control_horizon=2), subset)[0]
                                  for n in (10, 20, 40, 80)}
    results["scaling_control_horizon"] = {
        nu: mpc_steps(vehicle, replace(scenario.mpc, horizon=20, control_horizon=nu), subset)[0] for nu in (1, 2, 4, 8)}
    results["plant_step"] = plant_step(scenario)
    report("the paper mission: plain loop and graph on one executor (OSQP, DAQP), graph as processes")
    results["mission"] = {f"{mode}, {solver}": mission_speed(mode, solver, domain_id + i)
                          for i, (mode, solver) in enumerate(MISSION_MODES)}
    report("the floor: an empty 3-hop round trip on the events executor, in one process and across three")
    results["pubsub_floor"] = pubsub_floor(domain_id + len(MISSION_MODES))
    results["pubsub_floor_processes"] = pubsub_floor_processes(domain_id + len(MISSION_MODES) + 1)
    return results


def _cpu(row):
    return f"{row['cpu_p50_ms']:.3f} / {row['cpu_p99_ms']:.3f} / {row['cpu_max_ms']:.2f}"


def format_results(results):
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
    for solver, row in results["retune_cost"].items():
        lines += ["", f"A live change of mpc.q ({solver}): rebuild {row['rebuild']['p50_ms']:.3f} ms (p99 "
                  f"{row['rebuild']['p99_ms']:.3f}), first solve after it {row['first_solve']['p50_ms']:.3f} ms, "
                  f"together {row['p50_ratio']:.1f} warm steps ({row['warm_step']['p50_ms']:.3f} ms; p50)"]
    guidance = results["guidance_cost"]
    lines += ["", "Guidance update, p50 [ms]: " + ", ".join(
        f"{law} {row['p50_ms']:.4f} ({guidance['p50_ratio_to_los'][law]:.2f} of los)"
        for law, row in guidance.items() if law != "p50_ratio_to_los")]
    if cv is not None:
        lines += ["", f"cvxpy / this (p50): {results['cvxpy_speed_ratio_p50']:.1f}x; largest plan difference at "
                  f"tolerance 1e-8: {results['cvxpy_max_plan_difference']:.1e}"]
    lines += ["", "| N (Nu = 2) | p50 [ms] | p99 [ms] |   | Nu (N = 20) | p50 [ms] | p99 [ms] |",
              "|---|---|---|---|---|---|---|"]
    for (n, a), (nu, b) in zip(results["scaling_horizon"].items(), results["scaling_control_horizon"].items()):
        lines.append(f"| {n} | {a['p50_ms']:.3f} | {a['p99_ms']:.3f} | "
                     f"| {nu} | {b['p50_ms']:.3f} | {b['p99_ms']:.3f} |")
    plant = results["plant_step"]
    lines += ["", f"Plant step: {plant['per_sample_us']:.0f} us per 0.1 s sample, {plant['cpu_per_sample_us']:.0f} us "
              f"CPU ({plant['substeps']} RK4 substeps)", "",
              "| paper mission | real-time factor (wall) | of which start-up [s] | the loop from its first step "
              "| sim s per CPU s | peak RSS of the run's process [MiB] |", "|---|---|---|---|---|---|"]
    for mode, row in results["mission"].items():
        per_cpu = "" if row["sim_s_per_cpu_s"] is None else f"{row['sim_s_per_cpu_s']:.1f}"
        loop = "" if row["loop_real_time_factor"] is None else f"{row['loop_real_time_factor']:.1f}x"
        lines.append(f"| {mode} | {row['real_time_factor']:.1f}x | {row['start_up_s']:.2f} | {loop} | {per_cpu} | "
                     f"{row['peak_rss_mib']:.0f} |")
    for key, where in (("pubsub_floor", "on one EventsExecutor"), ("pubsub_floor_processes",
                                                                   "in three processes (one hop each)")):
        floor = results[key]
        lines += ["", f"Floor: an empty round trip over 3 pub/sub hops {where} takes "
                  f"{floor['mean_ms']:.3f} ms (p50 {floor['p50_ms']:.3f}, p99 {floor['p99_ms']:.3f}): at most "
                  f"{floor['real_time_factor_bound']:.0f}x real time for any lockstep graph so run at Ts = 0.1 s"]
    return "\n".join(lines)
