"""Every command and option of `auv-sil`, with its help text: `build_parser()` (the
documentation's CLI reference is generated from it), and the option types that refuse a bad
value before any command starts. Each command's handler, a function of the parsed arguments
that returns the exit status, lives in the module of its group (the `*_commands` modules).
"""

import argparse
import json
import math
import sys
from pathlib import Path

from auv_msgs_py.ros.dds import DISCOVERY_TIMEOUT_S, domain_id_argument
from auv_sim.cli.bag_commands import (
    bag_info_command,
    bag_play_command,
    bag_recover_command,
    echo_command,
    record_command,
)
from auv_sim.cli.experiment_commands import bench_command, campaign_command, study_command
from auv_sim.cli.param_commands import (
    param_describe_command,
    param_get_command,
    param_list_command,
    param_set_command,
)
from auv_sim.cli.scenario_commands import report_command, run_command, simulate_command
from auv_sim.cli.statuses import EXIT_BAD_INPUT, EXIT_COMPLETE, EXIT_STATUSES
from auv_sim.sil.provenance import checkout, environment

# --vehicles: one process flies them all on one executor; a bound on its load (16 graphs of 4 nodes), not a design limit
MAX_VEHICLES = 16


class _Parser(argparse.ArgumentParser):
    """argparse, with usage errors on exit status 2 and a one-line message."""

    def error(self, message):
        self.print_usage(sys.stderr)
        self.exit(EXIT_BAD_INPUT, f"{self.prog}: error: {message}\n")


class _Version(argparse.Action):
    """`--version`: the version line, then the environment block (sil.provenance) as JSON; exit 0.
    Not argparse's own version action, which would re-wrap the block's lines."""

    def __init__(self, option_strings, dest, **kwargs):
        super().__init__(option_strings, dest, nargs=0, default=argparse.SUPPRESS,
                         help="print the version and the environment (commit, libraries, OS, CPU), then exit")

    def __call__(self, parser, namespace, values, option_string=None):
        print(version_text())
        parser.exit(EXIT_COMPLETE)


def version_text():
    """The version line, then the environment block: a version alone does not say which commit,
    libraries and CPU made a result (sil.provenance)."""
    block = environment()
    project = block["project"]
    return f"auv-sil {project['version']} ({project['name']}, {checkout(project)})\n{json.dumps(block, indent=2)}"


def _finite_float(text):
    value = float(text)
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"expected a finite number, got {text!r}")
    return value


_domain_id = domain_id_argument       # --domain-id: a ROS_DOMAIN_ID Fast DDS can map to ports


def _vehicle_count(text):
    """--vehicles: how many vehicles fly in the graph, 1 to MAX_VEHICLES."""
    if not (text.isdigit() and 1 <= int(text) <= MAX_VEHICLES):
        raise argparse.ArgumentTypeError(f"expected 1..{MAX_VEHICLES} vehicles, got {text!r}")
    return int(text)


def _namespace(text):
    """--namespace: a ROS 2 namespace for the vehicle's nodes and topics, '/auv2' (or 'auv2', made absolute)."""
    from auv_msgs_py.ros.topics import check_namespace
    try:
        return check_namespace(text if text.startswith("/") else "/" + text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def _add_set_option(command, help_text):
    """--set KEY=VALUE, repeatable, into `args.set_options` (read by scenario_commands.set_options)."""
    command.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", dest="set_options",
                         help=help_text)


def _add_scenario_options(command):
    command.add_argument("--preset", default="paper", help="preset name in config/ or a YAML path")
    command.add_argument("--no-waves", action="store_true", help="switch the wave disturbance off")
    command.add_argument("--seed", type=int, help="wave seed (default: the preset's)")
    command.add_argument("--rho-c", help="circle of acceptance: metres, or a fraction of L as 'L/4'")
    command.add_argument("--t-max", type=_finite_float, help="simulated time limit, s")
    _add_set_option(command, "override one parameter by its dotted name, VALUE in YAML (mpc.d_bar=0, "
                             "waves.seed=7); repeatable, applied after the options above")
    command.add_argument("--json", type=Path, help="write the metrics here as JSON")


def build_parser():
    parser = _Parser(prog="auv-sil", description="Path-following minimax MPC of the Naminow-D AUV.",
                     epilog="exit status: " + "; ".join(f"{status} {short}"
                                                        for status, (short, _) in EXIT_STATUSES.items()))
    parser.add_argument("--version", action=_Version)
    commands = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    sim = commands.add_parser("simulate", help="run a preset in the plain loop (no ROS)")
    _add_scenario_options(sim)
    sim.set_defaults(handler=simulate_command)
    run = commands.add_parser("run", help="run a preset through the ROS 2 graph (lockstep sim time)")
    _add_scenario_options(run)
    run.add_argument("--processes", action="store_true",
                     help="run the three nodes as separate OS processes (default: one executor)")
    run.add_argument("--domain-id", type=_domain_id, help="ROS_DOMAIN_ID of the graph (default: the environment's)")
    run.add_argument("--unconfigured", action="store_true",
                     help="leave every node unconfigured, for a lifecycle manager to configure and activate over "
                          "the lifecycle services (ros2 lifecycle set /auv/plant configure ...); the run waits for "
                          "them")
    run.add_argument("--namespace", type=_namespace, default="/auv",
                     help="ROS namespace of the vehicle's nodes and topics (default /auv: /auv/odom, /auv/mpc)")
    run.add_argument("--vehicles", type=_vehicle_count, default=1,
                     help="fly this many vehicles in one graph and one bag, on one shared clock, in the namespaces "
                          "--namespace + 1, 2, ... (/auv1, /auv2); vehicle i's wave seed is the seed + i - 1 "
                          "(in-process only)")
    run.add_argument("--vehicle-set", action="append", default=[], metavar="I:KEY=VALUE", dest="vehicle_sets",
                     help="with --vehicles, override one parameter of vehicle I only (2:guidance.mission_file="
                          "missions/x.yaml); repeatable, applied after --set")
    run.add_argument("--bag", help="bag name under bags/ (default: <preset>-<seed>-<time>)")
    run.add_argument("--no-record", action="store_true", help="do not record the run")
    run.add_argument("--foxglove", action="store_true", help="stream every topic live to the Foxglove app")
    run.add_argument("--foxglove-host", default="127.0.0.1", help="address of the live view (default 127.0.0.1)")
    run.add_argument("--foxglove-port", type=int, default=8765, help="port of the live view (default 8765)")
    run.set_defaults(handler=run_command)
    report = commands.add_parser("report", help="metrics, figures and report.md from a bag")
    report.add_argument("bag", type=Path, help="a bag directory (metadata.yaml and .mcap)")
    report.set_defaults(handler=report_command)
    record = commands.add_parser("record", help="record topics of a running graph until Ctrl-C")
    record.add_argument("topics", nargs="*", help="topics to record (default: every topic of the graph)")
    record.add_argument("--bag", required=True, help="bag directory to create (a name goes under bags/)")
    record.add_argument("--domain-id", type=_domain_id, help="ROS_DOMAIN_ID (default: the environment's)")
    record.add_argument("--namespace", type=_namespace, default="/auv",
                        help="the vehicle whose topics are recorded by default, its odometry making /tf (default /auv)")
    record.set_defaults(handler=record_command)
    echo = commands.add_parser("echo", help="print a topic's messages as YAML until Ctrl-C")
    echo.add_argument("topic")
    echo.add_argument("--domain-id", type=_domain_id, help="ROS_DOMAIN_ID (default: the environment's)")
    echo.add_argument("--count", type=int, help="stop after this many messages")
    echo.set_defaults(handler=echo_command)
    study = commands.add_parser("study", help="the paper's claims over wave seeds, presets and rho_c (a campaign)")
    study.add_argument("--seeds", type=int, default=20, help="wave seeds 1..N (default 20)")
    study.add_argument("--jobs", type=int, help="local campaign workers (default: one per core)")
    study.add_argument("--t-max", type=_finite_float, help="simulated time limit of each run, s")
    study.add_argument("--out", type=Path, required=True, help="study directory (resumable)")
    _add_set_option(study, "override one parameter in every configuration, VALUE in YAML (mpc.solver=daqp); "
                           "repeatable")
    study.set_defaults(handler=study_command)
    campaign = commands.add_parser("campaign", help="many runs on Dask from a spec: rows, statistics, report")
    campaign.add_argument("spec", type=Path, help="the campaign spec (YAML; docs/campaigns.md)")
    campaign.add_argument("--out", type=Path, required=True, help="campaign directory (resumable)")
    where = campaign.add_mutually_exclusive_group()
    where.add_argument("--workers", type=int, help="local worker processes (default: one per core)")
    where.add_argument("--scheduler", help="an existing Dask scheduler, tcp://HOST:PORT")
    campaign.add_argument("--audit", type=int, default=0, metavar="K",
                          help="replay K random rows through the lockstep ROS graph; fail if any differs")
    campaign.add_argument("--domain-id", type=_domain_id,
                          help="ROS_DOMAIN_ID of the audit's graph (default: the environment's)")
    campaign.add_argument("--batch-size", type=int, help="runs per Dask task (default: chosen from the runs to do)")
    campaign.add_argument("--dashboard", action="store_true", help="serve the Dask dashboard on 127.0.0.1:8787")
    campaign.set_defaults(handler=campaign_command)
    _add_bag_commands(commands)
    _add_param_commands(commands)
    bench = commands.add_parser("bench", help="MPC, plant and SIL speed against a cvxpy baseline (needs .[bench])")
    bench.add_argument("--json", type=Path, help="write the figures here as JSON")
    bench.add_argument("--domain-id", type=_domain_id, default=90, help="first ROS_DOMAIN_ID the graph runs use")
    bench.add_argument("--campaign", action="store_true",
                       help="instead: the campaign engine on 1 and 2 local workers (runs/min, overhead, memory)")
    bench.add_argument("--runs", type=int, default=24, help="--campaign: paper missions per cluster size")
    bench.set_defaults(handler=bench_command)
    return parser


# `auv-sil bag ...`: the pip-only user's `ros2 bag`, one subcommand per tool.
def _add_bag_commands(commands):
    bag = commands.add_parser("bag", help="inspect, replay or recover a bag (ros2 bag info / play / reindex)")
    tools = bag.add_subparsers(dest="bag_command", required=True, parser_class=_Parser)
    info = tools.add_parser("info", help="duration, start and end (sim time), messages per topic, storage")
    info.add_argument("bag", type=Path, help="a bag directory (metadata.yaml and .mcap) or its .mcap file")
    info.set_defaults(handler=bag_info_command)
    play = tools.add_parser("play", help="republish a bag's messages byte for byte with their recorded timing")
    play.add_argument("bag", type=Path, help="a bag directory (metadata.yaml and .mcap) or its .mcap file")
    play.add_argument("--rate", type=float, default=1.0, help="playback speed relative to the recording (default 1)")
    play.add_argument("--topics", nargs="+", help="play only these topics (default: all)")
    play.add_argument("--clock", action="store_true",
                      help="publish /clock with each message's log time (the recorded /clock is then not played)")
    play.add_argument("--wait-for-subscribers", action="store_true",
                      help="start only when every played topic has a subscriber (at most 30 s)")
    play.add_argument("--domain-id", type=_domain_id, help="ROS_DOMAIN_ID (default: the environment's)")
    play.set_defaults(handler=bag_play_command)
    recover = tools.add_parser("recover", help="rewrite a killed recorder's bag into a complete one")
    recover.add_argument("bag", type=Path, help="a bag directory (metadata.yaml and .mcap)")
    recover.set_defaults(handler=bag_recover_command)


# `auv-sil param ...`: the pip-only user's `ros2 param`, over the nodes' parameter services.
def _add_param_commands(commands):
    param = commands.add_parser("param", help="list, describe, get or set a running node's parameters "
                                              "(ros2 param list / describe / get / set)")
    tools = param.add_subparsers(dest="param_command", required=True, parser_class=_Parser)
    listing = tools.add_parser("list", help="the node's parameter names, sorted, one a line; without NODE, "
                                            "every node's (each node's name, then its names)")
    _add_param_arguments(listing, node_required=False)
    listing.add_argument("--filter", metavar="REGEX",
                         help="only the names the regular expression matches from their start (Python's re)")
    listing.add_argument("--describe", action="store_true",
                         help="also each parameter's type, read-only or not, description and range")
    listing.set_defaults(handler=param_list_command)
    describe = tools.add_parser("describe", help="each named parameter's type, description and constraints "
                                                 "(read-only, range), as ros2 param describe prints them")
    _add_param_arguments(describe, "NAMES")
    describe.set_defaults(handler=param_describe_command)
    get = tools.add_parser("get", help="a parameter's value, as ros2 param get prints it")
    _add_param_arguments(get, "NAME")
    get.set_defaults(handler=param_get_command)
    put = tools.add_parser("set", help="set a parameter: VALUE in YAML, converted to the type the node declared")
    _add_param_arguments(put, "NAME", "VALUE")
    put.set_defaults(handler=param_set_command)


def _add_param_arguments(tool, *positionals, node_required=True):
    helps = {"NAME": "the parameter's dotted name (mpc.q)",
             "NAMES": "the parameters' dotted names (mpc.q sample_time_s)",
             "VALUE": "the value in YAML (0.5, '[5, 5, 5, 1, 1, 1]', true, a path)"}
    tool.add_argument("node", metavar="NODE", nargs=None if node_required else "?",
                      help="the node: plant, guidance or mpc (in the vehicle's namespace: /auv/mpc), or a full name")
    for name in positionals:
        tool.add_argument(name.lower(), metavar=name, nargs="+" if name == "NAMES" else None, help=helps[name])
    tool.add_argument("--domain-id", type=_domain_id, help="ROS_DOMAIN_ID (default: the environment's)")
    tool.add_argument("--timeout", type=_finite_float, default=DISCOVERY_TIMEOUT_S,
                      help="seconds to wait for the node, then for each answer")
