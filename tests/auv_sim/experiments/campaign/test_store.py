"""auv_sim.experiments.campaign.store: one campaign writes a directory at a time, and a killed one
leaves no lock behind."""

import os
import signal
import subprocess
import sys
import time

import pytest

from auv_sim.cli import main
from auv_sim.experiments.campaign.store import LOCK, ResultStore, StoreBusy

HOLD = """
import sys, time
from auv_sim.experiments.campaign.store import ResultStore
store = ResultStore(sys.argv[1])
store.open()
print("held", flush=True)
time.sleep(120)
"""


def hold(directory):
    """A process holding the store's lock, once it says so."""
    process = subprocess.Popen([sys.executable, "-c", HOLD, str(directory)], stdout=subprocess.PIPE, text=True)
    assert process.stdout.readline().strip() == "held"
    return process


def test_a_second_store_on_one_directory_is_refused_naming_the_first(tmp_path):
    first = ResultStore(tmp_path)
    first.open()
    with pytest.raises(StoreBusy, match=rf"--out {tmp_path}: another campaign \(pid {os.getpid()}\) is writing it"):
        ResultStore(tmp_path).open()
    first.close()
    with ResultStore(tmp_path):                  # free again
        assert (tmp_path / LOCK).read_text() == f"pid {os.getpid()}\n"


def test_a_killed_campaign_leaves_no_lock(tmp_path):
    holder = hold(tmp_path)
    try:
        with pytest.raises(StoreBusy, match=f"pid {holder.pid}"):
            ResultStore(tmp_path).open()
    finally:
        holder.send_signal(signal.SIGKILL)
        holder.wait(timeout=30)
    deadline = time.monotonic() + 10
    with ResultStore(tmp_path):                  # the system dropped the lock with its holder
        assert time.monotonic() < deadline


def test_a_campaign_on_a_directory_another_writes_exits_2_before_any_run(tmp_path, capsys):
    spec = tmp_path / "campaign.yaml"
    spec.write_text("preset: paper\nruns: 1\nseed: 1\nt_max_s: 1.0\nvariants: {minimax: {}}\n"
                    "vary: {waves.seed: {integers: [1, 100]}}\n")
    out = tmp_path / "out"
    holder = hold(out)
    try:
        assert main(["campaign", str(spec), "--out", str(out), "--workers", "1"]) == 2
    finally:
        holder.send_signal(signal.SIGKILL)
        holder.wait(timeout=30)
    err = capsys.readouterr().err
    assert f"--out {out}: another campaign (pid {holder.pid}) is writing it" in err and "Traceback" not in err
    assert not list((out / "rows").glob("*.parquet"))
