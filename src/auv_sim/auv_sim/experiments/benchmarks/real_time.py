"""The paper mission's real-time factor and peak memory in the plain loop, the graph on one
executor and the graph as processes, each on either QP backend.

Each run is a fresh process, so that its peak memory (auv_sim.experiments.memory) is its own,
reporting the whole run's real-time factor and, for the graph, the loop's from its first
step: a graph's start-up (the node processes' imports, DDS discovery) is given apart. The plain
loop on DAQP is also flown with its RK4 in Python (`integration_speed`), alternated with the
shipped integration (machine code where numba is installed), for the ratio of the two.
"""

import json
import statistics
import subprocess
import sys

from auv_msgs_py.ros.dds import dds_environment

_CHILD = """
import contextlib, json, sys, time
from auv_msgs_py.core.compiled_integration import COMPILED
from auv_sim.experiments.memory import peak_rss_mib
from auv_sim.sil.scenario import load_scenario
mode, domain_id, solver, integration = sys.argv[1], int(sys.argv[2]), sys.argv[3], sys.argv[4]
scenario = load_scenario("paper", {"mpc": {"solver": solver}})
cpu_started = time.process_time()
if mode == "plain":
    from auv_sim.sil.simulation import simulate
    with COMPILED.in_python() if integration == "python" else contextlib.nullcontext():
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


def mission_speed(mode, solver, domain_id, integration="shipped"):
    """Real-time factor and peak resident memory of the paper mission, in a fresh process; the plain
    loop's RK4 as shipped or (integration "python") in Python."""
    env = dds_environment()
    done = subprocess.run([sys.executable, "-c", _CHILD, mode, str(domain_id), solver, integration],
                          capture_output=True, text=True, env=env, timeout=900)
    if done.returncode != 0:
        raise RuntimeError(f"{mode} run ({solver}) failed:\n{done.stderr[-2000:]}")
    return json.loads(done.stdout.strip().splitlines()[-1])


def integration_speed(domain_id, rounds=3):
    """The plain loop's real-time factor on DAQP with its RK4 as shipped and in Python, `rounds` runs
    of each alternated: each one's median and range, and the ratio of the medians (shipped / Python)."""
    factors = {"shipped": [], "python": []}
    for _ in range(rounds):
        for integration in factors:
            factors[integration].append(mission_speed("plain", "daqp", domain_id, integration)["real_time_factor"])
    rows = {name: {"median": statistics.median(values), "low": min(values), "high": max(values)}
            for name, values in factors.items()}
    return {**rows, "shipped_over_python": rows["shipped"]["median"] / rows["python"]["median"]}
