"""Shared test setup: DDS confined to shared memory, and the paper runs computed once."""

import itertools
import os

import pytest
from hypothesis import settings

from auv_msgs_py.ros.dds import use_sil_dds
from auv_msgs_py.ros.shm import SharedMemoryRefused, remove_stale_files

# CI explores the same examples every run; local runs keep exploring new ones.
settings.register_profile("ci", derandomize=True, deadline=None)
settings.register_profile("dev", deadline=None)
settings.load_profile("ci" if os.environ.get("CI") else "dev")

# Every ROS process started by the tests inherits this: shared-memory transport only,
# so no DDS packet leaves this process tree, and the graph's Fast DDS profile (auv_msgs_py.ros.dds).
os.environ["FASTDDS_BUILTIN_TRANSPORTS"] = "SHM"
use_sil_dds()


@pytest.fixture(scope="session")
def paper_scenario():
    from auv_sim.sil.scenario import load_scenario
    return load_scenario("paper")


@pytest.fixture(scope="session")
def paper_run(paper_scenario):
    """The paper preset, seed 1, with waves: (log, metrics)."""
    from auv_sim.sil.metrics import metrics_from_log
    from auv_sim.sil.simulation import simulate
    log = simulate(paper_scenario)
    return log, metrics_from_log(log)


# ROS_DOMAIN_IDs for this pytest session: AUV_TEST_DOMAINS="FIRST-LAST" gives each of several
# suites run at once a range of its own; by default 100-232, starting where this process id says.
# The tests outnumber the domains: the range is handed out in turn, and once more from its start
# when it runs out (a domain comes back only after every other one of the range has been used,
# long after its test ended; what a killed test left in shared memory is removed before a graph).
_first, _last = (int(v) for v in os.environ.get("AUV_TEST_DOMAINS", f"{100 + os.getpid() % 50}-232").split("-"))
_domains = itertools.cycle(range(_first, _last + 1))
_STALE = pytest.StashKey()


def pytest_sessionstart(session):
    """What killed processes left in shared memory on this session's domains (an earlier session's
    chaos tests, say) goes before the first test, as it goes before every graph (auv_msgs_py.ros.shm);
    a file that cannot be judged stops the session, naming it."""
    try:
        session.config.stash[_STALE] = remove_stale_files(range(_first, _last + 1))
    except SharedMemoryRefused as exc:
        raise pytest.UsageError(str(exc)) from exc


def pytest_report_header(config):
    """The session's header says how many files went (they are seen piling up otherwise)."""
    stale = config.stash.get(_STALE, None)
    return f"shared memory: {stale}" if stale is not None else None


@pytest.fixture(scope="session")
def domain_ids():
    """Fresh ROS domains, for fixtures wider than one test."""
    return _domains


@pytest.fixture
def domain_id(domain_ids):
    """A ROS domain of this test's own, so that no two tests hear each other."""
    return next(domain_ids)


@pytest.fixture
def short_mission(tmp_path):
    """A two-waypoint mission of about 20 m (ENU map), for graph tests that must be quick."""
    path = tmp_path / "short.yaml"
    path.write_text("frame_id: map\nwaypoints:\n  - {name: P, x: 10.0, y: 4.0, z: -3.0}\n"
                    "  - {name: Q, x: 16.0, y: 12.0, z: -3.0}\n")
    return path
