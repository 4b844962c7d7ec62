"""One rule per parameter: the parameter-file loader, `auv-sil simulate` and the nodes agree.

Values are drawn per declared parameter, inside and outside its declared range. Inside, every
layer accepts the value (a run may then fail for physical reasons, exit 1, but never refuses
it); outside, every layer refuses it: a ConfigError (exit status 2) whose message names the
parameter, never a traceback.
"""

import math

import pytest
import rclpy
import yaml
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st
from rclpy.exceptions import ParameterException
from rclpy.parameter import Parameter

from auv_guidance.guidance_node import GuidanceNode
from auv_mpc.mpc_node import MpcNode
from auv_msgs_py.core.params import ConfigError, package_config
from auv_msgs_py.core.schema import PARAMETERS
from auv_msgs_py.ros.lifecycle import bring_up
from auv_msgs_py.ros.parameters import default_parameters, descriptor, flatten, nest
from auv_sim.cli import main
from auv_sim.plant_node import PlantNode
from auv_sim.sil.scenario import load_scenario, preset_parameters

DEFAULTS = flatten(default_parameters())
SAMPLE_TIME = DEFAULTS["sample_time_s"]
# Which node declares which top-level section (simulation.* is the plain loop's and the bringup's).
NODES = {**{s: PlantNode for s in ("vehicle", "sample_time_s", "input_bound", "plant", "waves", "sil")},
         "guidance": GuidanceNode, "mpc": MpcNode}
# In range, but bounded further where a cross-field rule or the run's cost asks it:
# the steps (the plant's, the latency prediction's) divide Ts, Ts is a multiple of the step,
# Nu <= N = 10, a random mission's box has its lower corner below its upper one, and runs stay short.
IN_RANGE_OVERRIDES = {
    "plant.integration_step_s": st.sampled_from([SAMPLE_TIME / n for n in (1, 2, 4, 5, 8, 10, 16)]),
    "controller.latency.integration_step_s": st.sampled_from([SAMPLE_TIME / n for n in (1, 2, 4, 5, 8, 10, 16)]),
    "sample_time_s": st.sampled_from([0.0125 * n for n in (1, 2, 4, 8, 16)]),
    "mpc.horizon": st.integers(10, 30),
    "mpc.control_horizon": st.integers(1, 10),
    "simulation.t_max_s": st.floats(SAMPLE_TIME, 1.0),
    "guidance.random_mission.box_min_m": st.lists(st.floats(-1e5, -3.0), min_size=3, max_size=3),
    "guidance.random_mission.box_max_m": st.lists(st.floats(1.0, 1e5), min_size=3, max_size=3),
    "guidance.progress_file": st.just(""),      # a file of the launcher's (auv_guidance tests it), or none
    "sil.tuning_file": st.just(""),             # likewise (tests/auv_sim/graph/test_live_tuning.py tests it)
    "navigation.checkpoint_file": st.just(""),  # likewise (tests/auv_sim/graph/test_navigation_graph.py tests it)
    "sil.expected_readers": st.just(""),        # a graph's wiring, counted by its launcher (test_qos_roles.py tests it)
    "guidance.mission_file": st.sampled_from(["missions/paper.yaml", str(package_config("auv_guidance")
                                                                         / "missions" / "paper.yaml")]),
}
NAMES = sorted(PARAMETERS)
# libyaml's emitter where PyYAML has it (the same safe representer writes the values): the pure-Python one took a
# third of an example's time writing its preset.
FAST_SAFE_DUMPER = getattr(yaml, "CSafeDumper", yaml.SafeDumper)


def test_every_shipped_parameter_is_declared_and_every_declared_one_is_shipped():
    assert set(DEFAULTS) == set(PARAMETERS)
    for preset in ("paper", "tuned", "authors-code"):
        shipped = preset_parameters(preset)
        assert set(flatten(shipped)) == set(PARAMETERS), preset


def test_ros_descriptors_carry_the_declared_range():
    entry = PARAMETERS["waves.seed"]
    desc = descriptor("waves.seed")
    assert (desc.integer_range[0].from_value, desc.integer_range[0].to_value) == (entry.low, entry.high)
    desc = descriptor("sample_time_s")
    assert desc.floating_point_range[0].from_value == PARAMETERS["sample_time_s"].low
    assert "in [" in descriptor("mpc.d_bar").additional_constraints


def in_range(name):
    if name in IN_RANGE_OVERRIDES:
        return IN_RANGE_OVERRIDES[name]
    entry = PARAMETERS[name]
    if entry.kind == "number":
        return st.floats(entry.low, entry.high)
    if entry.kind == "integer":
        return st.integers(entry.low, min(entry.high, 10**12))
    if entry.kind == "flag":
        return st.booleans()
    if entry.kind == "text" and entry.choices:
        return st.sampled_from(list(entry.choices))
    if entry.kind == "vector":
        length = entry.length[0] if isinstance(entry.length, tuple) else entry.length
        return st.lists(st.floats(entry.low, entry.high), min_size=length, max_size=length)
    if entry.kind == "schedule":
        return st.sampled_from([[], [{"t_s": 0.1, "set": {"mpc.q": [1.0] * 6, "guidance.ilos.kappa": 2.0}}]])
    raise AssertionError(name)


def out_of_range(name):
    entry = PARAMETERS[name]
    if entry.kind == "number":
        return st.one_of(st.floats(max_value=entry.low, exclude_max=True), st.floats(min_value=entry.high,
                                                                                     exclude_min=True),
                         st.sampled_from([math.nan, math.inf, -math.inf]))
    if entry.kind == "integer":
        return st.one_of(st.integers(max_value=entry.low - 1), st.integers(entry.high + 1, entry.high + 10**6))
    if entry.kind == "flag":
        return st.sampled_from(["yes", 1, 0.0])
    if entry.kind == "text":
        return st.sampled_from([5, 1.5, True] + (["nonesuch"] if entry.choices else []))
    if entry.kind == "vector":
        length = entry.length[0] if isinstance(entry.length, tuple) else entry.length
        bad_element = st.one_of(st.floats(max_value=entry.low, exclude_max=True),
                                st.floats(min_value=entry.high, exclude_min=True))
        return st.one_of(
            st.tuples(st.integers(0, length - 1), bad_element).map(
                lambda pair: [pair[1] if i == pair[0] else DEFAULTS[name][i] for i in range(length)]),
            st.just(DEFAULTS[name][:-1]))
    if entry.kind == "schedule":
        return st.sampled_from([5, [{"t_s": -1.0, "set": {"mpc.q": [1.0] * 6}}],
                                [{"t_s": 0.1, "set": {"vehicle.length_m": 1.0}}],
                                [{"t_s": 0.1, "set": {"mpc.r": [0.0] * 6}}]])
    raise AssertionError(name)


def draw(in_bounds):
    return st.sampled_from(NAMES).flatmap(
        lambda name: st.tuples(st.just(name), in_range(name) if in_bounds else out_of_range(name)))


def preset_file(tmp_path, name, value):
    """The paper preset with one value replaced, as a ROS 2 parameter file; runs 0.2 s."""
    flat = dict(DEFAULTS, **{"simulation.t_max_s": 0.2})
    flat[name] = value
    path = tmp_path / "preset.yaml"
    path.write_text(yaml.dump({"/**": {"ros__parameters": nest(flat)}}, Dumper=FAST_SAFE_DUMPER))
    return path


@pytest.fixture(scope="module")
def context(domain_ids):
    """The nodes' context, on a ROS domain of this module's own (its nodes join no one's graph)."""
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=next(domain_ids))
    yield ctx
    rclpy.try_shutdown(context=ctx)


def build_node(context, name, value):
    """The node that declares `name`, built with the value as a ROS parameter override."""
    node_class = NODES.get(name.split(".")[0])
    if node_class is None:
        return None
    if isinstance(value, float) and PARAMETERS[name].kind == "integer":
        value = int(value)
    node = node_class(context=context, parameter_overrides=[Parameter(name, value=value)])
    try:
        bring_up(node)
    finally:
        node.destroy_node()
    return node_class


SETTINGS = settings(max_examples=60, suppress_health_check=[HealthCheck.function_scoped_fixture,
                                                            HealthCheck.too_slow], deadline=None)


def outcome(call):
    """None if the call accepts, else the refusal's message (ConfigError or rclpy's ParameterException)."""
    try:
        call()
    except (ConfigError, ParameterException) as exc:
        return str(exc)
    return None


# Cross-field rules an in-range value can meet alone: the switch and what it says it needs.
NEEDS_ANOTHER = {"navigation.enabled": "navigation.enabled: true needs sensors.imu.enabled: true",
                 "mpc.formulation": "mpc.formulation: condensed needs mpc.solver: daqp",    # the presets' OSQP
                 # the thrusters' report, on the presets' box vehicle
                 "controller.thruster_telemetry": "controller.thruster_telemetry: true needs the MPC",
                 # faults per thruster, on the presets' box vehicle
                 "plant.actuators.thruster_loss_max": "no thrusters", "plant.actuators.failed_thruster": "no thrusters"}


@SETTINGS
@given(draw(in_bounds=True))
@example(("controller.thruster_telemetry", True))       # a cross-field refusal on the presets' box vehicle
def test_in_range_values_are_accepted_by_every_layer(tmp_path, capsys, context, example):
    """Accepted everywhere; or, where a cross-field rule (M > 0) refuses it, refused everywhere alike."""
    name, value = example
    path = preset_file(tmp_path, name, value)
    loader = outcome(lambda: load_scenario(str(path)))
    status = main(["simulate", "--preset", str(path)])
    err = capsys.readouterr().err
    assert "Traceback" not in err
    node = None if name == "guidance.mission_file" else outcome(lambda: build_node(context, name, value))
    if loader is None:
        assert status in (0, 1) and node is None, (status, err, node)
    elif name in NEEDS_ANOTHER:       # a switch that needs another one on, which the preset leaves off
        assert NEEDS_ANOTHER[name] in loader and status == 2 and NEEDS_ANOTHER[name] in err, (loader, err)
    else:
        assert "expected" not in loader and "M = M_RB + M_A" in loader, loader   # not a range refusal
        assert status == 2 and "M = M_RB + M_A" in err and node is not None and "M = M_RB + M_A" in node


def refused(call, name):
    message = outcome(call)
    assert message is not None and name in message, message


@SETTINGS
@given(draw(in_bounds=False))
def test_out_of_range_values_are_refused_by_every_layer(tmp_path, capsys, context, example):
    name, value = example
    path = preset_file(tmp_path, name, value)
    refused(lambda: load_scenario(str(path)), name)
    assert main(["simulate", "--preset", str(path)]) == 2
    err = capsys.readouterr().err
    assert name in err and "Traceback" not in err, err
    if NODES.get(name.split(".")[0]) and PARAMETERS[name].kind in ("number", "integer", "vector"):
        refused(lambda: build_node(context, name, value), name)


@pytest.mark.parametrize("name", [n for n in NAMES if PARAMETERS[n].kind in ("number", "integer")
                                  and n not in IN_RANGE_OVERRIDES])
def test_the_declared_range_is_closed_in_every_check(tmp_path, name):
    """Both ends of a declared range are in range for the loader's own checks too: no second,
    stricter range anywhere (mpc.daqp.*_tolerance once refused the declared maximum 1)."""
    entry = PARAMETERS[name]
    for value in (entry.low, entry.high):
        message = outcome(lambda value=value: load_scenario(str(preset_file(tmp_path, name, value))))
        assert message is None or ("expected" not in message and "M = M_RB + M_A" in message) or (
            name in NEEDS_ANOTHER and NEEDS_ANOTHER[name] in message), (value, message)
