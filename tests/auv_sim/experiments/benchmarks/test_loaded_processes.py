"""The loaded-runs benchmark (issue 30's goal) counts what it says: a `--processes` run beside a busy
loop has its missing samples counted from its outcome and again from its bag, the two agree, the bag's
count sees a sample the bag lacks, and no busy loop outlives the series; a bad option is refused."""

from pathlib import Path

import pytest

from auv_msgs_py.ros.topics import ODOM, WRENCH_APPLIED
from auv_msgs_py.ros.wire import read_stamp
from auv_sim.experiments.benchmarks import loaded_processes as benchmark


@pytest.mark.processes
def test_a_loaded_run_counts_its_missing_samples_twice_alike_and_leaves_no_busy_loop(tmp_path, domain_id,
                                                                                     monkeypatch):
    series = benchmark.loaded_processes(runs=1, busy_loops=1, first_domain_id=domain_id, out_dir=tmp_path,
                                        run_options=("--t-max", "5"), settle_s=0.5)
    (run,) = series["runs"]
    # t_max before the mission's end: incomplete (exit status 1), stopped at 5 s, and counted both ways.
    assert (run["exit_status"], run["complete"], run["simulated_time_s"], run["timed_out"]) == (1, False, 5.0, False)
    assert isinstance(run["missing_samples"], int)
    assert run["bag_missing_samples"] == run["missing_samples"]
    assert run["faults_total"] >= run["missing_samples"] and run["real_time_factor"] > 0
    assert len(series["busy_loop_pids"]) == 1
    assert not any(Path(f"/proc/{pid}").exists() for pid in series["busy_loop_pids"])    # killed and reaped

    # The bag's count, on the same bag with the odometry of t = 1 s and the applied wrench of t = 2 s gone.
    messages, complete = benchmark.read_messages(benchmark.bag_file(run["bag"]))
    gone = {(ODOM, 1_000_000_000), (WRENCH_APPLIED, 2_000_000_000)}
    kept = [m for m in messages if m.topic not in (ODOM, WRENCH_APPLIED) or (m.topic, read_stamp(m.data)) not in gone]
    assert len(kept) == len(messages) - 2
    monkeypatch.setattr(benchmark, "read_messages", lambda path: (kept, complete))
    counted = benchmark.bag_missing_samples(run["bag"])
    assert counted["missing_samples"] == run["bag_missing_samples"] + 2
    assert counted["missing_by_stream"][ODOM] == run["bag_missing_by_stream"][ODOM] + 1
    assert counted["missing_by_stream"][WRENCH_APPLIED] == run["bag_missing_by_stream"][WRENCH_APPLIED] + 1


@pytest.mark.parametrize("argv, named", [
    (["--runs", "0"], "--runs"),
    (["--busy-loops", "x"], "--busy-loops"),
    (["--runs", "3", "--first-domain-id", "231"], "--first-domain-id"),
    (["--", "--bag", "elsewhere"], "--bag"),
])
def test_a_refused_option_exits_2_naming_it_before_any_run(argv, named, capsys):
    with pytest.raises(SystemExit) as stopped:
        benchmark.main(argv)
    assert stopped.value.code == benchmark.EXIT_BAD_INPUT
    error = capsys.readouterr().err
    assert named in error and "Traceback" not in error
