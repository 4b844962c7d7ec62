"""The Examples sections of the functional cores' docstrings, run as doctests.

Each example shows a use and checks a property that matters (a rotation is orthonormal, a frame
conversion round-trips, an MPC solve keeps |tau| within its bound, a wave force is reproducible
by seed), so an example that no longer runs, or no longer shows what it says, fails here. An
example runs in its module's namespace, as the API page lists it under that module: what the
module defines or imports (numpy as np, where it does) needs no import, anything else is imported
in the example.

The modules are listed by name, not collected with pytest's --doctest-modules over src: that imports
every file it collects, the rclpy nodes and adapters too, and the launch file, which needs ROS's
`launch` package (not installable from PyPI), unless each is ignored by pattern; a list says which
modules are the cores. A module listed here must have examples, so that none loses them unnoticed.
"""

import doctest
import importlib

import pytest

CORE_MODULES = (
    "auv_msgs_py.core.actuators",
    "auv_msgs_py.core.clock",
    "auv_msgs_py.core.frames",
    "auv_msgs_py.core.vehicle",
    "auv_msgs_py.core.bounds",
    "auv_msgs_py.core.schema",
    "auv_msgs_py.core.tuning",
    "auv_msgs_py.ros.parameters",
    "auv_guidance.core.assembly",
    "auv_guidance.core.mission",
    "auv_guidance.core.mission_generator",
    "auv_guidance.core.navigation",
    "auv_guidance.core.navigation_kalman",
    "auv_guidance.core.navigation_measurements",
    "auv_guidance.core.navigation_parameters",
    "auv_guidance.core.navigation_state",
    "auv_guidance.core.navigation_checkpoint",
    "auv_guidance.core.navigator",
    "auv_guidance.core.progress",
    "auv_mpc.core.condensed",
    "auv_mpc.core.controller",
    "auv_mpc.core.minimax",
    "auv_mpc.core.observer",
    "auv_mpc.core.pid",
    "auv_mpc.core.qp_backends",
    "auv_sim.simulator.assembly",
    "auv_sim.simulator.waves",
    "auv_sim.simulator.current",
    "auv_sim.simulator.sensors",
    "auv_sim.simulator.navigation_sensors",
    "auv_sim.simulator.model_error",
    "auv_sim.simulator.actuators",
)
OPTIONS = doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE


@pytest.mark.parametrize("name", CORE_MODULES)
def test_the_examples_of_each_core_module_run(name):
    module = importlib.import_module(name)
    tests = [test for test in doctest.DocTestFinder().find(module) if test.examples]
    assert tests, f"{name} has no Examples in its docstrings"
    report = []
    runner = doctest.DocTestRunner(optionflags=OPTIONS)
    for test in tests:
        runner.run(test, out=report.append)
    assert runner.failures == 0, "".join(report)
