"""The bag of one `auv-sil run`: opened with what the report needs beyond the topics, finished
with the run's outcome (auv_sim.recording.bag.BagWriter's custom data, in metadata.yaml)."""

import json
import sys

from auv_msgs_py.ros.topics import VEHICLE_NAMESPACE
from auv_sim.recording.bag import VEHICLE_KEY_PREFIX, BagWriter, fleet_data, namespace_data
from auv_sim.sil.scenario import Scenario


def run_bag_data(scenario: Scenario):
    """What the report of one vehicle's run needs beyond its topics, as custom_data."""
    limits = scenario.thrust_limits
    return {
        "preset": scenario.name, "seed": scenario.waves.seed, "waves": scenario.waves.enabled,
        "sample_time_s": scenario.sample_time, "input_bound": json.dumps(scenario.input_bound.tolist()),
        "sphere_of_acceptance_m": scenario.guidance.sphere_of_acceptance,
        "circle_of_acceptance_m": scenario.guidance.circle_of_acceptance, "t_max_s": scenario.t_max,
        # A thruster vehicle's (reverse, forward) limits [N]: its thrusters' metrics.
        **({} if limits is None else {"thrust_limits": json.dumps([side.tolist() for side in limits])}),
        # The box the report draws the vehicle as (VehicleParameters.hull), from its vehicle file.
        "vehicle_hull_m": json.dumps(dict(zip(("center", "size"), scenario.vehicle.hull)))}


def open_run_bag(directory, scenario: Scenario, namespace=VEHICLE_NAMESPACE):
    """A bag for one run, its metadata holding what the report needs beyond the topics, and the
    environment that made the run (sil.provenance), which the report made from the bag carries; the vehicle's
    `namespace`, where it is not the default, names the topics the report reads."""
    from auv_sim.sil.provenance import compact, environment
    return BagWriter(directory, custom_data={**run_bag_data(scenario), **namespace_data(namespace),
                                             "environment": compact(environment())})


def open_fleet_bag(directory, vehicles):
    """A bag for several vehicles' run (`vehicles`: [(namespace, Scenario)]): each one's run_bag_data under its
    namespace (auv_sim.recording.bag.fleet_data), the environment once."""
    from auv_sim.sil.provenance import compact, environment
    return BagWriter(directory, custom_data={**fleet_data({ns: run_bag_data(sc) for ns, sc in vehicles}),
                                             "environment": compact(environment())})


def finish_run_bag(bag, log=None, failure=None, namespace=None):
    """The run's outcome (wall time, why it failed, a recording that stopped) into the bag's
    metadata (of a bag of several vehicles, into the part of the one in `namespace`); a recorder's own failure
    cannot be in its bag, so it is written here for the report."""
    outcome = {}
    if log is not None:
        outcome["wall_time_s"] = log.wall_time
        outcome["stop_stamp_ns"] = log.stop_ns     # the report ends where the live run did
        events = log.faults.as_dict()["recorder_errors"].get("events")
        if events:
            outcome["recorder_errors"] = json.dumps(events)
    if failure:
        outcome["failure"] = failure
    if namespace is None:
        bag.custom_data.update(outcome)
    else:
        key = VEHICLE_KEY_PREFIX + namespace
        bag.custom_data[key] = json.dumps({**json.loads(bag.custom_data[key]), **outcome})
    try:
        bag.write_metadata()
    except OSError as exc:
        print(f"auv-sil: cannot write {bag.directory / 'metadata.yaml'} ({exc.strerror or exc})", file=sys.stderr)
