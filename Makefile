# Two commands on a fresh machine: `make run` (the paper's scenario) and `make test`.
# Both bootstrap .venv from nothing: ROS 2 Jazzy (rclpy, common_interfaces) from PyPI.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
SEED ?= 1
# The environment the suite was run with (pip-tools; `make lock` refreshes it), for the Python it
# was resolved on. Another Python, or `make setup LOCK=`, installs from pyproject.toml's ranges.
LOCK ?= requirements-lock.txt
LOCK_PYTHON := 3.11
PYTHON_VERSION := $(shell $(PYTHON) -c 'import sys; print("%d.%d" % sys.version_info[:2])' 2>/dev/null)
CONSTRAINTS := $(if $(and $(LOCK),$(filter $(LOCK_PYTHON),$(PYTHON_VERSION))),-c $(LOCK))

# DDS over shared memory only: no packet leaves this process tree.
export FASTDDS_BUILTIN_TRANSPORTS := SHM

.PHONY: setup ros2-tools lock run test check docs reference study bench campaign-bench loaded-runs clean

setup: $(STAMP)

$(STAMP): pyproject.toml $(LOCK)
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	@$(if $(CONSTRAINTS),echo "Installing the locked environment ($(LOCK), Python $(LOCK_PYTHON))",\
	    echo "Installing without the lock: Python $(PYTHON_VERSION), the lock is for $(LOCK_PYTHON)$(if $(LOCK),, (LOCK= given))")
	$(BIN)/pip install --quiet $(CONSTRAINTS) -e '.[test,docs]'
	@# The fast-path RK4's machine code (auv_msgs_py.core.compiled_rk4), compiled once into numba's cache
	@# (its __pycache__, gitignored), so that the first runs and the tests' processes load it, not compile it.
	$(BIN)/python -c 'import auv_msgs_py.core.compiled_rk4'
	touch $@

# The ROS 2 command line and launch (`ros2`, `ros2 launch`; not on PyPI) into .venv from their sources,
# one folder per package (.ci/install-ros2-tools says which): ROS2_TOOLS=DIR, by default
# ../shared/ros2-tools-jazzy. tests/test_launch.py runs `ros2 launch` once they are there.
ROS2_TOOLS ?=
ros2-tools: $(STAMP)
	VENV=$(VENV) .ci/install-ros2-tools $(ROS2_TOOLS)

# Resolve pyproject.toml (every extra) into the lock, keeping the pins it has (`make lock UPGRADE=1`:
# the newest versions it allows); then `make setup`.
UPGRADE ?=
lock: $(STAMP)
	$(BIN)/pip install --quiet 'pip-tools>=7.4'
	$(BIN)/pip-compile --quiet $(if $(UPGRADE),--upgrade) --extra test --extra bench --extra docs --strip-extras --allow-unsafe \
	    --no-emit-index-url --no-emit-find-links -o requirements-lock.txt pyproject.toml

run: $(STAMP)
	$(BIN)/auv-sil run --preset paper --seed $(SEED)

# The suite on TEST_WORKERS pytest-xdist workers (most tests wait on DDS and processes, not on the
# CPU), each on a share of the ROS domains (tests/conftest.py); loadgroup keeps the tests that share
# a module's fixture on one worker. `make test TEST_WORKERS=0`: one process, as plain pytest. The 30
# slowest tests are listed at the end, so that every run (CI's too) says where the suite's time goes.
TEST_WORKERS ?= 3
test: $(STAMP)
	$(BIN)/ruff check src tests docs
	$(BIN)/lint-imports
	$(BIN)/python -m pytest -n $(TEST_WORKERS) --dist loadgroup --durations=30
	$(MAKE) docs

# The inner loop, in about a minute: ruff, the contracts, and the tests of the functional cores and
# the plain loop (their own folders and the architecture's), without a DDS graph or a process of
# the project's (tests marked `processes`: the CLI end to end, a pip install), and without the
# validations of tens of CPU seconds (marked `validation`: the filter's Monte Carlo consistency and its
# closed-loop flights, the delayed tuned runs judged as the harsh campaign judges them). `make test` runs all.
CHECK_TESTS := tests/auv_msgs_py/core tests/auv_guidance/core tests/auv_mpc/core tests/auv_sim/simulator \
	tests/auv_sim/sil tests/test_architecture.py
check: $(STAMP)
	$(BIN)/ruff check src tests docs
	$(BIN)/lint-imports
	$(BIN)/python -m pytest -n 2 --dist loadgroup -m "not processes and not validation" $(CHECK_TESTS)

# The documentation site, offline and strict: the generated reference must be current, and any
# warning (a broken link or anchor, a missing image, a bad docstring) fails the build.
docs: $(STAMP)
	$(BIN)/python docs/generate_reference.py --check
	$(BIN)/python -m sphinx -W --keep-going -q -b html docs docs/_build/html
	@echo "docs: docs/_build/html/index.html"

# Rewrite the generated reference pages after a change to the schema, the CLI, topics or outcomes.
reference: $(STAMP)
	$(BIN)/python docs/generate_reference.py

study: $(STAMP)
	$(BIN)/auv-sil study --seeds 20 --out study

# The benchmarks are auv_sim.experiments.benchmarks (docs/benchmarks.md): `make bench` times the MPC, the plant
# and the loop in its three forms, `make campaign-bench` the campaign engine, `make loaded-runs` 20 runs as
# processes beside three busy loops, each run's missing samples counted (about ten minutes on two cores; issue
# 30's goal: none); the plant's integration step and the live view's cost run by themselves:
# .venv/bin/python -m auv_sim.experiments.benchmarks.integration_step (or .foxglove_overhead), each with --help.
bench: $(STAMP)
	$(BIN)/pip install --quiet $(CONSTRAINTS) -e '.[test,bench]'
	$(BIN)/auv-sil bench --json bench.json

campaign-bench: $(STAMP)
	$(BIN)/auv-sil bench --campaign --runs 24 --json campaign-bench.json

loaded-runs: $(STAMP)
	$(BIN)/python -m auv_sim.experiments.benchmarks.loaded_processes --runs 20 --busy-loops 3 --out-dir loaded-runs \
		--json loaded-runs.json

clean:
	rm -rf $(VENV) build install log .pytest_cache .hypothesis docs/_build
