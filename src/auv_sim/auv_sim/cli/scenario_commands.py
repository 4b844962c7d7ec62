"""`auv-sil simulate`, `run` and `report`: a preset in the plain loop, the same scenario
through the ROS 2 graph (recorded to bags/ with its report), and the report again from a bag;
and what they share with the other commands: a scenario from the options, the metrics printed,
a bag's place, an output checked writable before a run.
"""

import json
import sys
import time
from pathlib import Path

from auv_guidance.core.los import parse_length
from auv_msgs_py.core.params import ConfigError, deep_merge
from auv_msgs_py.core.vehicle import Vehicle
from auv_sim.cli.statuses import EXIT_COMPLETE, EXIT_INCOMPLETE, EXIT_SIGNAL_BASE, exit_status, worst_status
from auv_sim.sil.metrics import Faults, failure_reason, metrics_from_log
from auv_sim.sil.overrides import nest, parse_set_option
from auv_sim.sil.provenance import describe, environment
from auv_sim.sil.scenario import load_scenario
from auv_sim.sil.simulation import simulate


def set_options(args):
    """The `--set` options as {dotted name: value}."""
    return dict(parse_set_option(text) for text in args.set_options)


def scenario_overrides(args, vehicle_length):
    """The command-line options as parameter overrides (validated with the preset)."""
    overrides = {}
    if args.no_waves:
        overrides.setdefault("waves", {})["enabled"] = False
    if args.seed is not None:
        overrides.setdefault("waves", {})["seed"] = args.seed
    if args.rho_c is not None:
        overrides.setdefault("guidance", {})["circle_of_acceptance_m"] = parse_length(
            args.rho_c, vehicle_length, "--rho-c")
    if args.t_max is not None:
        overrides.setdefault("simulation", {})["t_max_s"] = args.t_max
    return deep_merge(overrides, nest(set_options(args)))


def format_metrics(metrics):
    """A short human-readable summary of a metrics dict."""
    lines = []
    for key, value in metrics.items():
        if isinstance(value, float):
            value = f"{value:.4g}"
        elif key == "parameter_changes":
            value = "; ".join(f"t = {change['time_s']:g} s {change['name']} {change['old']} -> {change['new']}"
                              for change in value) or "none"
        elif isinstance(value, list):
            value = "[" + ", ".join(f"{v:.4g}" for v in value) + "]"
        elif key == "faults":
            continue                # printed on a line of its own, by kind
        elif key in ("environment", "report_environment"):
            value = describe(value)
        elif isinstance(value, dict):
            value = ", ".join(f"{k}={v:.4g}" if isinstance(v, float) else f"{k}={v}"
                              for k, v in value.items())
        lines.append(f"  {key:24s} {value}")
    return "\n".join(lines)


def check_writable(path, option):
    """Fail before a run, not after it, when its output cannot be written."""
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        with open(path, "a"):
            pass
    except OSError as exc:
        raise ConfigError(f"{option}: cannot write {path} ({exc.strerror})") from exc


def bag_directory(name):
    """A bag name goes under ./bags/; a path stays as it is."""
    path = Path(name)
    return path if len(path.parts) > 1 else Path("bags") / path


def _scenario(args):
    # The vehicle length only matters to read --rho-c given in lengths ('L/4').
    length = load_scenario(args.preset).vehicle.length if args.rho_c is not None else None
    scenario = load_scenario(args.preset, scenario_overrides(args, length))
    smallest = Vehicle(scenario.vehicle).smallest_mass_eigenvalue
    if not smallest > 0.0:      # only the authors' added-mass signs are let through (vehicle.py)
        print(f"warning: vehicle.added_mass_sign: authors_code: M = M_RB + M_A is indefinite (smallest eigenvalue "
              f"{smallest:.4g}); a reproduction of the authors' simulation, not physics", file=sys.stderr)
    if args.json:
        check_writable(args.json, "--json")
    return scenario


def _print_outcome(args, scenario, log):
    """Print the metrics (and write them with --json); the exit status of the run."""
    metrics = metrics_from_log(log)
    reason = failure_reason(log, scenario.mission)
    if reason:
        metrics["failure"] = reason
    if args.json:
        args.json.write_text(json.dumps(metrics, indent=2) + "\n")
    faulty = log.faults.total > 0
    outcome = ("MISSION NOT COMPLETE" if not log.complete else
               "mission complete WITH FAULTS" if faulty else "mission complete")
    print(f"{scenario.name}: {outcome}")
    print(format_metrics(metrics))
    print(f"  {'faults':24s} {log.faults.summary()}")
    return exit_status(log)


def simulate_command(args):
    scenario = _scenario(args)
    return _print_outcome(args, scenario, simulate(scenario))


def run_command(args):
    from auv_msgs_py.ros.node_support import StopRequest
    from auv_sim.graph.bringup import run_graph
    from auv_sim.graph.failure import GraphFailure
    from auv_sim.graph.progress import Progress
    from auv_sim.graph.run_bag import finish_run_bag, open_run_bag
    from auv_sim.recording.bag import BagError
    from auv_sim.recording.report import make_report
    if args.vehicles > 1 or args.vehicle_sets:
        return _run_fleet(args)
    scenario = _scenario(args)
    if reason := scenario.plain_loop_only():
        raise ConfigError(reason)
    # From here on SIGINT, SIGTERM and SIGHUP end the run in order: the graph stopped, the bag
    # finalized, the report written, then the exit status 128 + the signal.
    live = _live_server(args)
    with StopRequest() as stop:
        bag = None
        if not args.no_record:
            name = args.bag or f"{scenario.name}-{scenario.waves.seed}-{time.strftime('%Y%m%d-%H%M%S')}"
            try:
                bag = open_run_bag(bag_directory(name), scenario, args.namespace)
            except BagError as exc:
                if live is not None:
                    live.stop()
                raise ConfigError(f"--bag: {exc}") from exc
        if args.unconfigured:
            ns = args.namespace.rstrip("/")
            print("auv-sil: the nodes are unconfigured; the run starts once a lifecycle manager has configured and "
                  f"activated each of them (ros2 lifecycle set {ns}/plant configure, then activate; likewise "
                  f"{ns}/guidance, {ns}/mpc and, with navigation, {ns}/navigation)", file=sys.stderr)
        try:
            log, _ = run_graph(scenario, processes=args.processes, domain_id=args.domain_id, progress=Progress(),
                               bag=bag, stop=stop, live=live, unconfigured=args.unconfigured,
                               namespace=args.namespace)
        except GraphFailure as exc:
            print(f"auv-sil: the graph failed: {exc}", file=sys.stderr)
            faults = exc.faults or Faults()
            print(f"  {'faults':24s} {faults.summary()}")
            if bag is not None:
                finish_run_bag(bag, failure=str(exc))
            if args.json:       # no sample to make metrics from, but never an empty outcome
                args.json.write_text(json.dumps({"mission_complete": False, "failure": str(exc),
                                                 "faults": faults.as_dict(), "environment": environment()},
                                                indent=2) + "\n")
            return EXIT_SIGNAL_BASE + stop.signal if stop.signal else EXIT_INCOMPLETE
        if log.fault:
            print(f"auv-sil: {log.fault}", file=sys.stderr)
        status = _print_outcome(args, scenario, log)
        if bag is not None:
            finish_run_bag(bag, log=log, failure=failure_reason(log, scenario.mission))
            make_report(bag.directory)
            print(f"recorded {bag.message_count} messages to {bag.directory}; report: {bag.directory / 'report.md'}")
        return status


def fleet_scenarios(args):
    """--vehicles: [(namespace, Scenario)] of each vehicle: the options' scenario, vehicle i's wave seed the seed
    + i - 1 and its --vehicle-set overrides on top, in the namespace --namespace + i."""
    from auv_msgs_py.ros.topics import check_namespace
    if args.vehicles < 2:
        raise ConfigError(f"--vehicle-set: needs --vehicles 2 or more, got --vehicles {args.vehicles}")
    for option, given in (("--processes", args.processes), ("--unconfigured", args.unconfigured),
                          ("--foxglove", args.foxglove)):
        if given:
            raise ConfigError(f"{option}: several vehicles (--vehicles {args.vehicles}) fly in-process, brought up "
                              "by the launcher, without a live view")
    own = {i: {} for i in range(1, args.vehicles + 1)}
    for text in args.vehicle_sets:
        index, separator, setting = text.partition(":")
        if not separator or not index.isdigit() or int(index) not in own:
            raise ConfigError(f"--vehicle-set {text!r}: expected I:KEY=VALUE with I a vehicle, 1..{args.vehicles}")
        try:
            key, value = parse_set_option(setting)
        except ConfigError as exc:
            raise ConfigError(f"--vehicle-set {text!r}: {exc}") from None
        own[int(index)][key] = value
    length = load_scenario(args.preset).vehicle.length if args.rho_c is not None else None
    common = scenario_overrides(args, length)
    seed = args.seed if args.seed is not None else load_scenario(args.preset, common).waves.seed
    vehicles = []
    for i, settings in own.items():
        overrides = deep_merge(deep_merge(json.loads(json.dumps(common)), {"waves": {"seed": seed + i - 1}}),
                               nest(settings))
        try:
            scenario = load_scenario(args.preset, overrides)
        except ConfigError as exc:
            raise ConfigError(f"vehicle {i}: {exc}") from exc
        if reason := scenario.plain_loop_only():
            raise ConfigError(f"vehicle {i}: {reason}")
        if not scenario.parameters["sil"]["lockstep"]:
            raise ConfigError(f"vehicle {i}: sil.lockstep: false: several vehicles share the graph's clock in "
                              "lockstep only")
        namespace = f"{args.namespace.rstrip('/')}{i}"
        try:
            vehicles.append((check_namespace(namespace), scenario))
        except ValueError as exc:
            raise ConfigError(f"--namespace {args.namespace}: vehicle {i}'s {exc}") from None
    return vehicles


def _run_fleet(args):
    """`auv-sil run --vehicles N`: every vehicle in one graph and one bag, each one's outcome printed (with --json
    {namespace: metrics}); the exit status the worst of theirs (statuses.worst_status)."""
    from auv_msgs_py.ros.node_support import StopRequest
    from auv_sim.graph.bringup import run_fleet
    from auv_sim.graph.failure import GraphFailure
    from auv_sim.graph.run_bag import finish_run_bag, open_fleet_bag
    from auv_sim.recording.bag import BagError
    from auv_sim.recording.report import make_report, vehicle_directory
    vehicles = fleet_scenarios(args)
    if args.json:
        check_writable(args.json, "--json")
    with StopRequest() as stop:
        bag = None
        if not args.no_record:
            first = vehicles[0][1]
            name = args.bag or f"{first.name}-{first.waves.seed}-x{len(vehicles)}-{time.strftime('%Y%m%d-%H%M%S')}"
            try:
                bag = open_fleet_bag(bag_directory(name), vehicles)
            except BagError as exc:
                raise ConfigError(f"--bag: {exc}") from exc
        try:
            outcomes = run_fleet(vehicles, domain_id=args.domain_id, bag=bag, stop=stop)
        except GraphFailure as exc:
            print(f"auv-sil: the graph failed: {exc}", file=sys.stderr)
            faults = exc.faults or Faults()
            print(f"  {'faults':24s} {faults.summary()}")
            if bag is not None:
                for namespace, _ in vehicles:
                    finish_run_bag(bag, failure=str(exc), namespace=namespace)
            if args.json:       # no sample to make metrics from, but never an empty outcome
                failed = {"mission_complete": False, "failure": str(exc), "faults": faults.as_dict(),
                          "environment": environment()}
                args.json.write_text(json.dumps({ns: failed for ns, _ in vehicles}, indent=2) + "\n")
            return EXIT_SIGNAL_BASE + stop.signal if stop.signal else EXIT_INCOMPLETE
        statuses, everything = [], {}
        for (namespace, scenario), (log, _) in zip(vehicles, outcomes):
            if log.fault:
                print(f"auv-sil: {namespace}: {log.fault}", file=sys.stderr)
            metrics = metrics_from_log(log)
            reason = failure_reason(log, scenario.mission)
            if reason:
                metrics["failure"] = reason
            everything[namespace] = metrics
            outcome = ("MISSION NOT COMPLETE" if not log.complete else
                       "mission complete WITH FAULTS" if log.faults.total else "mission complete")
            print(f"{namespace} ({scenario.name}, seed {scenario.waves.seed}): {outcome}")
            print(format_metrics(metrics))
            print(f"  {'faults':24s} {log.faults.summary()}")
            statuses.append(exit_status(log))
            if bag is not None:
                finish_run_bag(bag, log=log, failure=reason, namespace=namespace)
        if args.json:
            args.json.write_text(json.dumps(everything, indent=2) + "\n")
        if bag is not None:
            make_report(bag.directory)
            reports = ", ".join(str(bag.directory / vehicle_directory(ns) / "report.md") for ns, _ in vehicles)
            print(f"recorded {bag.message_count} messages to {bag.directory}; reports: {reports}")
        return worst_status(statuses)


def _live_server(args):
    """With --foxglove, the live view's server, started before the run so that a taken port stops it first."""
    if not args.foxglove:
        return None
    if not 0 <= args.foxglove_port <= 65535:
        raise ConfigError(f"--foxglove-port: expected 0..65535, got {args.foxglove_port}")
    from auv_sim.graph.foxglove_bridge import LiveServer
    live = LiveServer(args.foxglove_host, args.foxglove_port)
    print(f"live view: open {live.url} in the Foxglove app (Open connection > Foxglove WebSocket)", file=sys.stderr)
    return live


def report_command(args):
    from auv_sim.recording.bag import BagError, bag_vehicles, read_metadata
    from auv_sim.recording.report import make_report, vehicle_directory
    try:
        made = make_report(args.bag)
    except BagError as exc:
        raise ConfigError(str(exc)) from exc
    # A bag of several vehicles gives each one's report in a directory of its own.
    reports = made if bag_vehicles(read_metadata(args.bag).get("custom_data") or {}) else {None: made}
    for namespace, metrics in reports.items():
        where = args.bag if namespace is None else args.bag / vehicle_directory(namespace)
        print(f"{where}: report.md, metrics.json and figures written")
        print(format_metrics(metrics))
        counted = [f"{kind} {entry['count']}" for kind, entry in metrics["faults"].items() if entry["count"]]
        print(f"  {'faults':24s} {', '.join(counted) or 'none'}")
    return EXIT_COMPLETE
