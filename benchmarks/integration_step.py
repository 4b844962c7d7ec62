"""Convergence check for the plant's RK4 step on the paper mission.

For each candidate step h, runs the paper preset (seed 1, with waves) with h and h/2
and prints the largest position difference over the whole run, and the run time.
The preset's step is the largest h whose halving moves the trajectory by < 1 mm.

    .venv/bin/python benchmarks/integration_step.py
"""

import argparse
import time

import numpy as np

from auv_sim.scenario import load_scenario
from auv_sim.simulation import simulate


def trajectory(step, preset):
    scenario = load_scenario(preset, {"plant": {"integration_step_s": step}})
    started = time.perf_counter()
    log = simulate(scenario)
    return np.array(log.eta)[:, :3], time.perf_counter() - started, log.fault


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--preset", default="paper")
    parser.add_argument("--steps", type=float, nargs="+", default=[0.05, 0.025, 0.02, 0.01])
    args = parser.parse_args()
    print(f"{'h [s]':>8} {'max |p(h) - p(h/2)| [m]':>26} {'run time h [s]':>15}")
    for step in args.steps:
        coarse, seconds, fault = trajectory(step, args.preset)
        if fault:
            print(f"{step:8.4f} {'diverged':>26} {seconds:15.2f}")
            continue
        fine, _, _ = trajectory(step / 2, args.preset)
        samples = min(len(coarse), len(fine))
        difference = np.max(np.linalg.norm(coarse[:samples] - fine[:samples], axis=1))
        print(f"{step:8.4f} {difference:26.2e} {seconds:15.2f}")


if __name__ == "__main__":
    main()
