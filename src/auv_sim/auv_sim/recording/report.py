"""The report of a run, made from its bag alone: metrics.json, figures and report.md.

The bag's messages are fed, as the CDR bytes they were recorded as, to the
same RunAssembler the live graph uses, so the metrics equal the live run's. What the
topics do not carry (sample time, input bound, a thruster vehicle's thrust limits, sphere of acceptance,
t_max, wall time, the vehicle's hull)
comes from the bag's metadata.yaml `custom_data`, which `auv-sil run` writes; for another
bag the sample time is taken from the odometry stamps and the rest is left out.

The path figures draw the vehicle at its own size where the bag gives its hull (`vehicle_hull_m`: the box
VehicleParameters.hull describes, from the vehicle file): at the start and at the end of the run, posed as
it was there. Their limits are the data's, the hulls and the spheres of acceptance with them, one metre as
long on every axis: a 20 m ROV mission is drawn as 20 m with a half-metre vehicle, the paper's 70 m mission
with its 3 m one.

The metrics' `environment` is the one that made the run (custom_data `environment`, null when
the bag does not say), so that the report equals the live run's metrics; when the report is
made elsewhere (or the run's is unknown), `report_environment` adds the report's own.
"""

import json
from pathlib import Path

import numpy as np

from auv_msgs_py.core.frames import ned_to_enu, rotation_zyx
from auv_msgs_py.ros.topics import MISSION_STATUS, TOPIC_TYPES, in_namespace, type_name
from auv_sim.recording.bag import (
    BagError,
    bag_file,
    bag_namespace,
    bag_vehicles,
    read_messages,
    read_metadata,
    vehicle_custom_data,
)
from auv_sim.recording.run_assembler import RunAssembler
from auv_sim.sil.metrics import cross_track_errors, metrics_from_log
from auv_sim.sil.provenance import describe, environment

# /auv/mission_status's type in bags recorded before it became a stamped DiagnosticArray.
UNSTAMPED_STATUS_TYPE = "diagnostic_msgs/msg/DiagnosticStatus"
FIGURE_SIZE = (9.0, 6.0)    # inches, at 100 dpi: 900 x 600 pixels
DPI = 100
HULL_COLOR = "tab:gray"
# The 12 edges of a box, as pairs of its corners numbered by their signs (bit 0: x, 1: y, 2: z; set: +).
BOX_EDGES = tuple((a, a | bit) for a in range(8) for bit in (1, 2, 4) if not a & bit)
FORCE_LABELS = (("tau_X", "N"), ("tau_Y", "N"), ("tau_Z", "N"), ("tau_K", "N m"), ("tau_M", "N m"), ("tau_N", "N m"))


def load_run(directory, namespace=None):
    """(RunLog, metadata) of a bag directory, up to mission complete or its last sample; of a bag of several
    vehicles, the run of the one in `namespace` and its part of the metadata."""
    metadata = read_metadata(directory)
    custom = metadata.get("custom_data") or {}
    if namespace is not None:
        custom = vehicle_custom_data(custom, namespace)
    messages, _ = read_messages(bag_file(directory))
    # The vehicle's topics as recorded (in its namespace), each read under the name the assembler knows it by.
    namespace = bag_namespace(custom)
    run = RunAssembler(namespace)
    expected = {in_namespace(topic, namespace): (topic, type_name(TOPIC_TYPES[topic])) for topic in RunAssembler.topics}
    status = in_namespace(MISSION_STATUS, namespace)
    for message in messages:
        # The CDR bytes as recorded, read as the live monitor reads them; a topic of another type is not ours.
        topic, type_text = expected.get(message.topic, (None, None))
        if type_text == message.type_name:
            run.add(topic, message.data)
        elif message.topic == status and message.type_name == UNSTAMPED_STATUS_TYPE:
            run.add_unstamped_progress(message.data)        # a bag recorded before the status had a header
    if not run.states or not run.progress:
        raise BagError(f"{directory}: no odometry or mission status recorded: nothing to report")
    stamps = np.array(sorted(run.states))
    sample_time = float(custom.get("sample_time_s", np.median(np.diff(stamps)) * 1e-9 if len(stamps) > 1 else 0.1))
    bound = np.array(json.loads(custom["input_bound"])) if "input_bound" in custom else np.full(6, np.inf)
    last = int(stamps[-1])
    if "t_max_s" in custom:
        last = min(last, int(round(float(custom["t_max_s"]) * 1e9)))
    ends = [stamp for stamp in (run.complete_stamp(), run.diverged_stamp()) if stamp is not None]
    stop = min(ends) if ends else last
    if custom.get("stop_stamp_ns") not in (None, "None"):
        stop = int(custom["stop_stamp_ns"])     # where the live run ended (a stop request, a dead plant)
    limits = tuple(np.array(side) for side in json.loads(custom["thrust_limits"])) if "thrust_limits" in custom \
        else None
    log = run.run_log(stop, sample_time, bound, float(custom.get("wall_time_s", 0.0)), limits)
    log.environment = json.loads(custom["environment"]) if "environment" in custom else None
    if "recorder_errors" in custom and not log.faults.count("recorder_errors"):
        for event in json.loads(custom["recorder_errors"]):
            log.faults.add("recorder_errors", event.get("time_s"), detail=event)
    return log, custom


def make_report(directory):
    """Write metrics.json, the figures and report.md into the bag directory; returns the metrics. Of a bag of
    several vehicles, each one's into a directory of its own in it, named by its namespace (auv2 for /auv2,
    fleet-auv1 for /fleet/auv1); returns {namespace: its metrics}."""
    directory = Path(directory)
    vehicles = bag_vehicles(read_metadata(directory).get("custom_data") or {})
    if vehicles:
        return {namespace: _make_report(directory, directory / vehicle_directory(namespace), namespace)
                for namespace in vehicles}
    return _make_report(directory, directory)


def vehicle_directory(namespace):
    """The directory of a vehicle's report in a bag of several: its namespace, '/' as '-'."""
    return namespace.strip("/").replace("/", "-")


def _make_report(bag, directory, namespace=None):
    directory.mkdir(exist_ok=True)
    log, custom = load_run(bag, namespace)
    metrics = metrics_from_log(log)
    if custom.get("failure"):
        metrics["failure"] = custom["failure"]
    if metrics["environment"] != environment():
        metrics["report_environment"] = environment()
    (directory / "metrics.json").write_text(json.dumps(metrics, indent=2) + "\n")
    rho_s = float(custom["sphere_of_acceptance_m"]) if "sphere_of_acceptance_m" in custom else None
    figures = _figures(log, rho_s, directory, bag_hull(custom))
    name = directory.name if namespace is None else f"{bag.name}, {namespace}"
    (directory / "report.md").write_text(_markdown(name, custom, metrics, figures))
    return metrics


def _pyplot():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def bag_hull(custom):
    """The vehicle's hull a bag's custom_data gives, as VehicleParameters.hull: (centre FRD, size) [m]; None
    for a bag without it (`auv-sil record`'s, or one recorded before runs wrote it)."""
    if "vehicle_hull_m" not in custom:
        return None
    hull = json.loads(custom["vehicle_hull_m"])
    return tuple(hull["center"]), tuple(hull["size"])


def hull_edges_enu(eta, hull):
    """The 12 edges of the hull box at pose `eta` (NED/FRD, as RunLog.eta), in the map's ENU [m]: an
    (36, 3) array, three rows an edge (its two ends and a NaN row, which breaks a drawn line there)."""
    center, size = (np.asarray(v, dtype=float) for v in hull)
    signs = np.array([[1.0 if corner & bit else -1.0 for bit in (1, 2, 4)] for corner in range(8)])
    corners = np.asarray(eta[:3], dtype=float) + (center + 0.5 * signs * size) @ rotation_zyx(*eta[3:6]).T
    return ned_to_enu(np.vstack([[corners[a], corners[b], np.full(3, np.nan)] for a, b in BOX_EDGES]))


def _hull_poses(log):
    """Where the hull is drawn: (gid, eta) at the run's first and last sample."""
    return (("hull-start", log.eta[0]), ("hull-end", log.eta[-1]))


def path_3d_figure(log, rho_s, hull=None):
    """The 3-D path with the waypoints and their spheres of acceptance, in the map's ENU (z up), and
    the vehicle's hull (VehicleParameters.hull, when given) at the start and at the end; one metre is as
    long on every axis (a sphere is drawn round, a hull at its size), the box shaped by the data."""
    plt = _pyplot()
    path, waypoints = ned_to_enu(np.asarray(log.eta)[:, :3]), ned_to_enu(log.waypoints_ned)
    fig = plt.figure(figsize=FIGURE_SIZE)
    ax = fig.add_subplot(projection="3d")
    ax.plot(*path.T, label="vehicle path")
    if hull is not None:
        for index, (gid, eta) in enumerate(_hull_poses(log)):
            ax.plot(*hull_edges_enu(eta, hull).T, color=HULL_COLOR, linewidth=1.0, gid=gid,
                    label=_hull_label(hull) if index == 0 else None)
    ax.scatter(*waypoints.T, color="tab:red", label="waypoints")
    if rho_s:
        u, v = np.meshgrid(np.linspace(0, 2 * np.pi, 24), np.linspace(0, np.pi, 12))
        for x, y, z in waypoints:
            ax.plot_wireframe(x + rho_s * np.cos(u) * np.sin(v), y + rho_s * np.sin(u) * np.sin(v),
                              z + rho_s * np.cos(v), color="tab:red", alpha=0.15, linewidth=0.5)
    ax.set_xlabel("x (east) [m]")
    ax.set_ylabel("y (north) [m]")
    ax.set_zlabel("z (up) [m]")
    ax.autoscale_view()         # the limits the data call for, before the box is shaped by them
    ax.set_aspect("equal", adjustable="box")
    ax.legend()
    return fig


def path_xy_figure(log, rho_s, hull=None, time=None, changed_at=()):
    """The horizontal path (ENU x east, y north) with the waypoints, their circles of radius rho_s and the
    vehicle's hull seen from above (its box's edges projected on the plane) at the start and at the end; one
    metre as long on both axes. `changed_at` [s]: the sim times parameters changed at (on `time`, [s]), marked."""
    plt = _pyplot()
    path, waypoints = ned_to_enu(np.asarray(log.eta)[:, :3]), ned_to_enu(log.waypoints_ned)
    fig, ax = plt.subplots(figsize=FIGURE_SIZE)
    ax.plot(path[:, 0], path[:, 1], label="vehicle path")
    ax.plot(waypoints[:, 0], waypoints[:, 1], "o--", color="tab:red", label="waypoints")
    if rho_s:
        for x, y, _ in waypoints:
            ax.add_patch(plt.Circle((x, y), rho_s, color="tab:red", fill=False, alpha=0.5))
    if hull is not None:
        for index, (gid, eta) in enumerate(_hull_poses(log)):
            ax.plot(*hull_edges_enu(eta, hull)[:, :2].T, color=HULL_COLOR, linewidth=1.0, gid=gid,
                    label=_hull_label(hull) if index == 0 else None)
    if changed_at:
        where = path[np.searchsorted(time, changed_at).clip(max=len(time) - 1)]
        ax.scatter(where[:, 0], where[:, 1], marker="D", color="tab:purple", zorder=3, label="parameters changed")
    ax.set_aspect("equal")
    ax.set_xlabel("x (east) [m]")
    ax.set_ylabel("y (north) [m]")
    ax.legend()
    ax.grid(True)
    return fig


def _hull_label(hull):
    length, width, height = hull[1]
    return f"vehicle {length:g} x {width:g} x {height:g} m, at the start and the end"


def _figures(log, rho_s, directory, hull=None):
    plt = _pyplot()
    series = log.arrays()
    # What acted over each sample, (samples, 6) even for a run stopped before its first step (no sample at all).
    for name in ("tau", "disturbance"):
        series[name] = series[name].reshape(-1, 6)
    t = series["time"]
    t_in = t[:len(series["tau"])]
    figures = {}

    changed_at = sorted({change.time_s for change in log.parameter_changes})

    def save(name, title, fig, over_time=True):
        if changed_at and over_time:    # every panel over time marks the samples parameters changed at
            for ax in fig.axes:
                for time_s in changed_at:
                    ax.axvline(time_s, color="tab:purple", linestyle=":", linewidth=1.2)
            title += " (dotted: parameters changed)"
        fig.suptitle(title)
        fig.tight_layout()
        fig.savefig(directory / name, dpi=DPI)
        plt.close(fig)
        figures[name] = title

    save("path_3d.png", "3-D path with waypoints" + (f" and spheres of acceptance (rho_s = {rho_s:g} m)"
                                                      if rho_s else ""), path_3d_figure(log, rho_s, hull),
         over_time=False)

    save("path_xy.png", "Horizontal path", path_xy_figure(log, rho_s, hull, t, changed_at), over_time=False)

    def six_axes(labels, draw):
        """One panel per degree of freedom (surge, sway, heave left; roll, pitch, yaw right)."""
        fig, axes = plt.subplots(3, 2, figsize=FIGURE_SIZE, sharex=True)
        for i, (name, unit) in enumerate(labels):
            ax = axes[i % 3, i // 3]
            draw(ax, i)
            ax.set_ylabel(f"{name} [{unit}]")
            ax.grid(True)
        for ax in axes[-1]:
            ax.set_xlabel("time [s]")
        return fig, axes

    fig, _ = six_axes([("u", "m/s"), ("v", "m/s"), ("w", "m/s"), ("p", "rad/s"), ("q", "rad/s"), ("r", "rad/s")],
                      lambda ax, i: ax.plot(t, series["nu"][:, i]))
    save("velocities.png", "Body velocities (FRD)", fig)

    def inputs(ax, i):
        ax.plot(t_in, series["tau"][:, i], label="applied")
        if np.isfinite(log.input_bound[i]):
            for sign in (1, -1):
                ax.axhline(sign * log.input_bound[i], color="tab:red", linestyle="--",
                           label="bound" if sign > 0 else None)
    fig, axes = six_axes(FORCE_LABELS, inputs)
    axes[0, 0].legend(loc="upper right")
    save("inputs.png", "Generalised forces and moments (FRD) with their bounds", fig)

    fig, ax = plt.subplots(figsize=FIGURE_SIZE)
    for i, axis in enumerate("XYZ"):
        ax.plot(t_in, series["disturbance"][:, i], label=f"tau_w_{axis}")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("wave force [N]")
    ax.legend()
    ax.grid(True)
    save("waves.png", "Wave disturbance applied (body frame)", fig)

    if log.disturbance_estimate:
        estimate = np.array(log.disturbance_estimate)

        def estimates(ax, i):
            ax.plot(t_in[:len(estimate)], estimate[:, i], label="observer's estimate")
            ax.plot(t_in, series["disturbance"][:, i], label="wave force applied", alpha=0.7)
        fig, axes = six_axes(FORCE_LABELS, estimates)
        axes[0, 0].legend(loc="upper right")
        save("disturbance_estimate.png", "Observer's lumped-force estimate and the wave force (FRD)", fig)

    fig, (top, bottom) = plt.subplots(2, 1, figsize=FIGURE_SIZE, sharex=True)
    top.plot(t, cross_track_errors(series["eta"][:, :3], series["leg_start"], series["leg_end"]))
    top.set_ylabel("cross-track error [m]")
    top.grid(True)
    bottom.plot(t_in, 1e3 * series["solve_time"])
    bottom.set_ylabel("MPC step time [ms]")
    bottom.set_xlabel("time [s]")
    bottom.grid(True)
    save("tracking.png", "Cross-track error to the active leg and MPC step time", fig)
    return figures


def _markdown(name, custom, metrics, figures):
    outcome = "mission complete" if metrics["mission_complete"] else "mission NOT complete"
    lines = [f"# Run {name}: {outcome}", ""]
    run = {k: v for k, v in custom.items() if k != "environment"}      # a section of its own, below
    if run:
        lines += ["| run | |", "|---|---|"] + [f"| {k} | {v} |" for k, v in run.items()] + [""]
    changes = metrics.get("parameter_changes") or []
    if changes:
        preset = custom.get("preset", "its preset")
        lines += [f"This run is not the preset {preset} as it is: {len(changes)} parameter change(s) while it flew "
                  "(live or `simulation.parameter_schedule`), each from the sample at its time.", "",
                  "| from t [s] | node | parameter | old | new |", "|---|---|---|---|---|"]
        lines += [f"| {c['time_s']:g} | {c['node']} | {c['name']} | {c['old']} | {c['new']} |" for c in changes]
        lines.append("")
    lines += ["| metric | value |", "|---|---|"]
    for key, value in metrics.items():
        if key in ("faults", "environment", "report_environment", "parameter_changes"):
            continue                    # sections of their own, below
        if isinstance(value, float):
            value = f"{value:.4g}"
        elif isinstance(value, list):
            value = ", ".join(f"{v:.4g}" for v in value)
        elif isinstance(value, dict):
            value = ", ".join(f"{k}: {v:.4g}" if isinstance(v, float) else f"{k}: {v}" for k, v in value.items())
        lines.append(f"| {key} | {value} |")
    lines += ["", "| fault | count | first at [s] | details |", "|---|---|---|---|"]
    for kind, entry in metrics.get("faults", {}).items():
        first = "" if entry["first_time_s"] is None else f"{entry['first_time_s']:.1f}"
        details = entry.get("by_topic") or entry.get("events") or ""
        lines.append(f"| {kind} | {entry['count']} | {first} | {json.dumps(details) if details else ''} |")
    lines += ["", f"Environment of the run: {describe(metrics['environment'])}."]
    if "report_environment" in metrics:
        lines.append(f"Environment of this report: {describe(metrics['report_environment'])}.")
    lines.append("")
    for file, title in figures.items():
        lines += [f"## {title}", "", f"![{title}]({file})", ""]
    return "\n".join(lines)
