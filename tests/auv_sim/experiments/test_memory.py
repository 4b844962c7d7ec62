"""The benchmarks' peak memory: a process's own, not what it inherited from its parent."""

import subprocess
import sys

import numpy as np

from auv_sim.experiments.memory import peak_rss_mib

MIB = 2**20
CHILD = ("import numpy as np; from auv_sim.experiments.memory import peak_rss_mib; before = peak_rss_mib(); "
         f"block = np.ones({100 * MIB // 8}); print(before, peak_rss_mib())")


def test_a_child_reports_its_own_peak_and_not_its_parents():
    ballast = np.ones(200 * MIB // 8)           # 200 MiB written, so resident, in this (the parent) process
    done = subprocess.run([sys.executable, "-c", CHILD], capture_output=True, text=True, timeout=60, check=True)
    before, after = map(float, done.stdout.split())
    assert peak_rss_mib() >= 200 and before < peak_rss_mib() - 150      # not the parent's 200+ MiB
    assert 95 <= after - before <= 110                                  # the 100 MiB the child wrote itself
    del ballast
