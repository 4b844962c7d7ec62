"""`auv-sil run --processes` on a loaded machine: runs one after another beside busy loops, and each
run's missing samples counted twice (issue 30's goal: none in 20 runs beside three busy loops).

As processes, the graph is four processes in lockstep (the launcher with its monitor and recorder,
the plant, guidance, the MPC) and the launcher's monitor must hear every sample the plant steps;
on a loaded machine the scheduler preempts any of them at any sample, which is where a launcher
that falls behind loses samples. The busy loops make that load: each one a Python process that
spins on the clock, taking a core's share as other work on a shared machine does.

Each run is `auv-sil run --processes --preset paper --seed N` (N the run's number, so that the runs
fly different wave seeds; `run_options` come after and may change either), on a ROS domain of its own,
recorded to a bag of its own, its outcome written with `--json`, with the DDS environment every
process of the project gets (auv_msgs_py.ros.dds: shared memory only). A run is bounded in wall time:
past the bound it is sent SIGINT, on which the graph stops in order and still writes its bag and
outcome, and SIGKILL if it has not ended STOP_WAIT_S later.

Its missing samples are counted twice: as its outcome counts them (faults.missing_samples, from the
launcher's monitor) and from its bag alone (bag_missing_samples: the recorder's own subscriptions,
read back here by this module's own rule). A monitor that miscounts, or a recorder that loses what the
monitor heard, shows as two counts that differ.

The busy loops are bounded in time, end by themselves once this process is gone, and are killed
when the series ends, whatever ends it (the last run, an error, Ctrl-C).

    .venv/bin/python -m auv_sim.experiments.benchmarks.loaded_processes --runs 20 --busy-loops 3 --json FILE \
        [--first-domain-id 171] [--out-dir loaded-runs] [-- MORE AUV-SIL RUN OPTIONS]
"""

import argparse
import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

from auv_msgs_py.core.clock import sample_ns
from auv_msgs_py.ros.dds import MAX_DOMAIN_ID, dds_environment, domain_id_argument
from auv_msgs_py.ros.topics import DIAGNOSTICS, DISTURBANCE, ODOM, REFERENCE, WRENCH_APPLIED, in_namespace
from auv_msgs_py.ros.wire import BadMessage, read_diagnostic_array, read_stamp
from auv_sim.recording.bag import BagError, bag_file, bag_namespace, read_messages, read_metadata
from auv_sim.sil.provenance import environment

RUN_WALL_LIMIT_S = 15 * 60      # ends a stalled run; a paper run takes well under a minute (docs/benchmarks.md)
STOP_WAIT_S = 120.0             # after SIGINT, for the graph's orderly stop (its nodes, the bag, the report)
BUSY_LOOP_SETTLE_S = 10.0       # the loops' interpreters started and spinning before the first run
BUSY_LOOP_MARGIN_S = 600.0      # a busy loop's bound beyond the series' longest possible duration
# Options the series sets for every run itself; a run option that sets one would break the run's counting.
OWN_RUN_OPTIONS = ("--processes", "--domain-id", "--bag", "--json", "--no-record")
SOLVER_RECORD_KEY = "solve_time_s"      # in the MPC's /diagnostics status of each sample it solved
EXIT_GOAL_MISSED = 1                    # a run lost samples, ended past its bound, or could not be counted
EXIT_BAD_INPUT = 2                      # an option refused (or `auv-sil run` refused the run options)

_BUSY_LOOP = """
import os, sys, time
parent, end = os.getppid(), time.monotonic() + float(sys.argv[1])
while time.monotonic() < end and os.getppid() == parent:
    pass
"""


class RunOptionsRefused(ValueError):
    """`auv-sil run` refused the options of the series' first run (exit status 2): every run would."""


def start_busy_loops(count, bound_s):
    """`count` Python processes spinning on the clock for at most `bound_s` seconds each, and no
    longer than this process lives; each in a session of its own, so that a terminal's Ctrl-C
    reaches this process, which ends them (stop_busy_loops), and not them mid-run."""
    return [subprocess.Popen([sys.executable, "-c", _BUSY_LOOP, str(bound_s)], start_new_session=True)
            for _ in range(count)]


def stop_busy_loops(loops):
    """Kill the busy loops and reap them: none outlives the series."""
    for loop in loops:
        loop.kill()
    for loop in loops:
        loop.wait()


def load_average_1min():
    """The 1-minute load average: the runnable processes, averaged over about the last minute (at
    the end of a run: mostly over the run itself)."""
    return os.getloadavg()[0]


def check_run_options(run_options):
    """ValueError naming an option of `run_options` that the series sets itself (OWN_RUN_OPTIONS)."""
    for option in run_options:
        if option.split("=", 1)[0] in OWN_RUN_OPTIONS:
            raise ValueError(f"run option {option!r}: the series sets {', '.join(OWN_RUN_OPTIONS)} itself")


def _stop_run(process, stop_wait_s):
    """The graph's orderly stop (SIGINT to the launcher, which stops its node processes), then
    SIGKILL to the launcher's session if it has not ended within `stop_wait_s`; the exit status."""
    if process.poll() is None:
        process.send_signal(signal.SIGINT)
    try:
        return process.wait(timeout=stop_wait_s)
    except subprocess.TimeoutExpired:
        os.killpg(process.pid, signal.SIGKILL)
        return process.wait()


def bag_missing_samples(bag):
    """The samples the bag `bag` lacks, counted from the bag alone, by the rule of the run's log
    (auv_sim.recording.run_assembler): each sample k of stamp t_k up to the run's stop needs its
    odometry and reference, and each before the stop its applied wrench, wave force and the MPC's
    solver record (a /diagnostics status with solve_time_s) too. The stop and the sample time are
    the bag's own (its custom_data), the topics those of the vehicle it recorded.

    Returns {'missing_samples': n, 'missing_by_stream': {stream: n}, 'stop_s': stop}; a bag
    without a stop (its writer killed before the end) raises BagError.
    """
    custom_data = read_metadata(bag).get("custom_data") or {}
    if "stop_stamp_ns" not in custom_data or "sample_time_s" not in custom_data:
        raise BagError(f"{bag}: no stop_stamp_ns or sample_time_s in its custom_data (the run did not end)")
    stop_ns, sample_time_s = int(custom_data["stop_stamp_ns"]), float(custom_data["sample_time_s"])
    namespace = bag_namespace(custom_data)
    streams = {in_namespace(topic, namespace): set() for topic in (ODOM, REFERENCE, WRENCH_APPLIED, DISTURBANCE)}
    solved = set()
    messages, _ = read_messages(bag_file(bag))      # a file that ends early is counted as far as it goes
    for message in messages:
        try:
            if message.topic in streams:
                streams[message.topic].add(read_stamp(message.data))
            elif message.topic == DIAGNOSTICS:
                stamp, statuses = read_diagnostic_array(message.data)
                if any(SOLVER_RECORD_KEY in status.values for status in statuses):
                    solved.add(stamp)
        except BadMessage:
            continue            # an unreadable message supplies no sample: its sample counts as missing
    needed_to_stop = [in_namespace(ODOM, namespace), in_namespace(REFERENCE, namespace)]
    needed_before_stop = [in_namespace(WRENCH_APPLIED, namespace), in_namespace(DISTURBANCE, namespace)]
    stamps = [sample_ns(k, sample_time_s) for k in range(round(stop_ns * 1e-9 / sample_time_s) + 1)]
    lacking = {topic: {s for s in stamps if s not in streams[topic]} for topic in needed_to_stop}
    lacking.update({topic: {s for s in stamps if s < stop_ns and s not in streams[topic]}
                    for topic in needed_before_stop})
    lacking["solver records"] = {s for s in stamps if s < stop_ns and s not in solved}
    return {"missing_samples": len(set().union(*lacking.values())),
            "missing_by_stream": {stream: len(missed) for stream, missed in lacking.items()},
            "stop_s": stop_ns * 1e-9}


def run_once(number, domain_id, out_dir, run_options=(), wall_limit_s=RUN_WALL_LIMIT_S, stop_wait_s=STOP_WAIT_S):
    """One `auv-sil run --processes` of the series (run `number`, 1-based, seed `number`), recorded to
    out_dir/run-NN, its outcome to out_dir/run-NN.json, its output to out_dir/run-NN.log; what it gave.

    Interrupted (Ctrl-C, an error here), the run is stopped as at its wall-time bound before the
    exception goes on. RunOptionsRefused when `auv-sil run` exits 2 (bad input).
    """
    name = f"run-{number:02d}"
    bag, outcome_file, log_file = out_dir / name, out_dir / f"{name}.json", out_dir / f"{name}.log"
    command = [sys.executable, "-m", "auv_sim.cli", "run", "--processes", "--preset", "paper", "--seed", str(number),
               *run_options, "--domain-id", str(domain_id), "--bag", str(bag), "--json", str(outcome_file)]
    started = time.monotonic()
    with open(log_file, "w") as log:
        # A session of its own: the launcher stops its node processes in order, on this module's SIGINT only.
        process = subprocess.Popen(command, cwd=out_dir, env=dds_environment(), stdout=log, stderr=subprocess.STDOUT,
                                   start_new_session=True)
        timed_out = False
        try:
            exit_status = process.wait(timeout=wall_limit_s)
        except subprocess.TimeoutExpired:
            timed_out = True
            exit_status = _stop_run(process, stop_wait_s)
        except BaseException:
            _stop_run(process, stop_wait_s)
            raise
    wall_time_s = time.monotonic() - started
    if exit_status == EXIT_BAD_INPUT:
        raise RunOptionsRefused(f"`auv-sil {' '.join(command[3:])}` refused its options:\n"
                                f"{log_file.read_text()[-2000:]}")
    record = {"run": number, "domain_id": domain_id, "exit_status": exit_status, "timed_out": timed_out,
              "wall_time_s": wall_time_s, "load_average_1min": load_average_1min(), "bag": str(bag),
              "complete": None, "missing_samples": None, "faults_total": None, "real_time_factor": None,
              "simulated_time_s": None, "bag_missing_samples": None, "bag_missing_by_stream": None}
    try:
        outcome = json.loads(outcome_file.read_text())
        record.update(complete=outcome["mission_complete"], simulated_time_s=outcome["simulated_time_s"],
                      real_time_factor=outcome["real_time_factor"],
                      missing_samples=outcome["faults"]["missing_samples"]["count"],
                      faults_total=sum(entry["count"] for entry in outcome["faults"].values()))
    except (OSError, ValueError, KeyError, TypeError) as exc:
        record["outcome_error"] = f"{outcome_file}: {exc}"      # no outcome is a result: the run is not counted
    try:
        counted = bag_missing_samples(bag)
        record.update(bag_missing_samples=counted["missing_samples"],
                      bag_missing_by_stream=counted["missing_by_stream"])
    except BagError as exc:
        record["bag_error"] = str(exc)
    return record


def loaded_processes(runs=20, busy_loops=3, first_domain_id=171, out_dir="loaded-runs", run_options=(),
                     wall_limit_s=RUN_WALL_LIMIT_S, settle_s=BUSY_LOOP_SETTLE_S, report=None):
    """`runs` runs of run_once one after another (run i on domain first_domain_id + i - 1) beside
    `busy_loops` busy loops started `settle_s` seconds before the first; `report(record)` is called
    as each run ends. The busy loops are killed at the end, also on an error or Ctrl-C.

    Returns {'runs': [record per run], 'busy_loops', 'busy_loop_pids', 'cores', 'run_options',
    'wall_limit_s', 'environment'}; a record holds exit_status, complete, missing_samples (the
    outcome's), faults_total, wall_time_s (the run's process, start-up and report included),
    real_time_factor, load_average_1min (at the run's end), bag_missing_samples (bag_missing_samples'),
    and where a count could not be made, outcome_error or bag_error.
    """
    if runs < 1 or busy_loops < 0:
        raise ValueError(f"runs {runs}, busy loops {busy_loops}: expected at least 1 run and 0 busy loops")
    if not 0 <= first_domain_id <= MAX_DOMAIN_ID - runs + 1:
        raise ValueError(f"first domain id {first_domain_id}: {runs} runs need 0..{MAX_DOMAIN_ID} (ROS_DOMAIN_ID)")
    check_run_options(run_options)
    out_dir = Path(out_dir).resolve()
    out_dir.mkdir(parents=True, exist_ok=True)
    series_bound_s = settle_s + runs * (wall_limit_s + STOP_WAIT_S) + BUSY_LOOP_MARGIN_S
    loops = start_busy_loops(busy_loops, series_bound_s)
    records = []
    try:
        time.sleep(settle_s)
        for number in range(1, runs + 1):
            record = run_once(number, first_domain_id + number - 1, out_dir, tuple(run_options), wall_limit_s)
            records.append(record)
            if report is not None:
                report(record)
    finally:
        stop_busy_loops(loops)
    return {"runs": records, "busy_loops": busy_loops, "busy_loop_pids": [loop.pid for loop in loops],
            "cores": os.cpu_count(), "run_options": list(run_options), "wall_limit_s": wall_limit_s,
            "environment": environment()}


def goal_met(record):
    """A run that ended within its bound and lost no sample by either count."""
    return not record["timed_out"] and record["missing_samples"] == 0 and record["bag_missing_samples"] == 0


TABLE_HEADER = ("| run | domain | exit | complete | stop [s] | missing (outcome) | missing (bag) | faults "
                "| wall [s] | real-time factor | load 1-min |\n|---|---|---|---|---|---|---|---|---|---|---|")


def table_row(record):
    """A run as a row of TABLE_HEADER's table."""
    def shown(value, digits=None):
        return "-" if value is None else f"{value:.{digits}f}" if digits is not None else str(value)
    exit_status = f"{record['exit_status']}{' (past its bound)' if record['timed_out'] else ''}"
    return (f"| {record['run']} | {record['domain_id']} | {exit_status} | {shown(record['complete'])} "
            f"| {shown(record['simulated_time_s'], 1)} | {shown(record['missing_samples'])} "
            f"| {shown(record['bag_missing_samples'])} | {shown(record['faults_total'])} "
            f"| {record['wall_time_s']:.0f} | {shown(record['real_time_factor'], 2)} "
            f"| {record['load_average_1min']:.2f} |")


def _integer(least):
    """An argparse type: an integer of at least `least`, refused with the value named otherwise."""
    def parse(text):
        try:
            value = int(text)
        except ValueError:
            value = None
        if value is None or value < least:
            raise argparse.ArgumentTypeError(f"expected an integer of at least {least}, got {text!r}")
        return value
    return parse


def _seconds(text):
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"expected a positive number of seconds, got {text!r}")
    return value


def build_parser():
    parser = argparse.ArgumentParser(
        prog="python -m auv_sim.experiments.benchmarks.loaded_processes",
        description="Run `auv-sil run --processes` of the paper preset one after another beside busy loops, "
                    "and count each run's missing samples from its outcome and from its bag.",
        epilog=f"Exit status 0 when every run ended within its bound with 0 missing samples by both counts, "
               f"{EXIT_GOAL_MISSED} otherwise, {EXIT_BAD_INPUT} for a refused option. Options after `--` go to "
               f"every `auv-sil run` (--t-max 20, --set mpc.solver=daqp).")
    parser.add_argument("--runs", type=_integer(1), default=20, help="runs, one after another (default 20)")
    parser.add_argument("--busy-loops", type=_integer(0), default=3, help="busy loops beside the runs (default 3)")
    parser.add_argument("--first-domain-id", type=domain_id_argument, default=171,
                        help="ROS_DOMAIN_ID of the first run, one more for each next (default 171)")
    parser.add_argument("--out-dir", type=Path, default=Path("loaded-runs"),
                        help="where each run's bag, outcome and output go (default loaded-runs/)")
    parser.add_argument("--wall-limit", type=_seconds, default=RUN_WALL_LIMIT_S, metavar="SECONDS",
                        help=f"a run's wall-time bound, then SIGINT (default {RUN_WALL_LIMIT_S} s)")
    parser.add_argument("--json", type=Path, help="write the runs here as JSON (rewritten as each run ends)")
    parser.add_argument("run_options", nargs="*", metavar="-- RUN OPTION",
                        help="more `auv-sil run` options, after --")
    return parser


def main(argv=None):
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.first_domain_id + args.runs - 1 > MAX_DOMAIN_ID:
        parser.error(f"argument --first-domain-id: {args.runs} runs from {args.first_domain_id} go past "
                     f"{MAX_DOMAIN_ID} (ROS_DOMAIN_ID)")
    try:
        check_run_options(args.run_options)
    except ValueError as exc:
        parser.error(str(exc))
    # SIGTERM (a make or a CI job stopped) ends the series as Ctrl-C does: the run stopped, the loops killed.
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(128 + signal.SIGTERM))
    done = []

    def report(record):
        done.append(record)
        print(table_row(record), flush=True)
        if args.json:
            args.json.write_text(json.dumps({"runs": done}, indent=2) + "\n")

    print(TABLE_HEADER, flush=True)
    try:
        series = loaded_processes(args.runs, args.busy_loops, args.first_domain_id, args.out_dir, args.run_options,
                                  args.wall_limit, report=report)
    except RunOptionsRefused as exc:
        print(f"{parser.prog}: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print(f"{parser.prog}: stopped after {len(done)} of {args.runs} runs", file=sys.stderr)
        return 128 + signal.SIGINT
    if args.json:
        args.json.write_text(json.dumps(series, indent=2) + "\n")
    met = sum(goal_met(record) for record in series["runs"])
    complete = sum(bool(record["complete"]) for record in series["runs"])
    print(f"{complete}/{args.runs} complete, {met}/{args.runs} within their bound with 0 missing samples by both "
          f"counts, beside {args.busy_loops} busy loops on {series['cores']} cores")
    return 0 if met == args.runs else EXIT_GOAL_MISSED


if __name__ == "__main__":
    sys.exit(main())
