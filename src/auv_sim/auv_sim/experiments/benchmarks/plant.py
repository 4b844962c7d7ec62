"""The plant's step: one sample of Ts (its RK4 substeps) under a constant wrench, timed in a row, with
the RK4 in machine code (compiled_rk4, where numba is installed) and in Python, in alternated blocks so
that the machine's load falls on both alike: the figure to read is their ratio."""

import time

import numpy as np

from auv_msgs_py.core.compiled_integration import COMPILED
from auv_msgs_py.core.vehicle import Vehicle
from auv_sim.simulator.plant import Plant

# The wrench held over every sample, FRD [N, N m]: every axis loaded but roll.
WRENCH = np.array([50.0, 10.0, 60.0, 0.0, 80.0, 5.0])
BLOCK = 100         # samples timed in a row before the other integration takes its turn


def plant_step(scenario, samples=2000):
    """Wall and CPU time per sample [us] of the scenario's plant over `samples` samples, its RK4 as
    shipped (machine code where numba is installed) and in Python (`python_*`), their ratio, and
    the substeps; `compiled` says whether the machine code was there."""
    vehicle = Vehicle(scenario.vehicle)
    plants = {integration: Plant(vehicle, scenario.sample_time, scenario.integration_step, scenario.input_bound,
                                 eta0=scenario.initial_eta) for integration in ("shipped", "python")}
    wall, cpu = dict.fromkeys(plants, 0.0), dict.fromkeys(plants, 0.0)
    for _ in range(samples // BLOCK):
        for integration, plant in plants.items():
            started, cpu_started = time.perf_counter(), time.thread_time()
            if integration == "python":
                with COMPILED.in_python():
                    for _ in range(BLOCK):
                        plant.step(WRENCH)
            else:
                for _ in range(BLOCK):
                    plant.step(WRENCH)
            wall[integration] += time.perf_counter() - started
            cpu[integration] += time.thread_time() - cpu_started
    count = samples // BLOCK * BLOCK
    return {"per_sample_us": wall["shipped"] / count * 1e6, "cpu_per_sample_us": cpu["shipped"] / count * 1e6,
            "python_per_sample_us": wall["python"] / count * 1e6,
            "python_cpu_per_sample_us": cpu["python"] / count * 1e6,
            "python_over_shipped": wall["python"] / wall["shipped"], "compiled": COMPILED.code is not None,
            "substeps": plants["shipped"].substeps}
