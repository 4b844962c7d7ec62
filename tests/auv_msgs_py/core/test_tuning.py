"""auv_msgs_py.core.tuning: a change is checked whole by the owner's reader, staged, and taken at one sample."""

import json

import pytest

from auv_msgs_py.core.params import ConfigError, Section
from auv_msgs_py.core.schema import DYNAMIC, PARAMETERS
from auv_msgs_py.core.tuning import ParameterChange, ScheduledChange, Tuning, read_schedule, schedule_text


def horizons(nested):
    """A reader with a cross-field rule, as MpcParameters has: Nu <= N."""
    mpc = Section(nested).section("mpc")
    n, nu = mpc.integer("horizon"), mpc.integer("control_horizon")
    mpc.finish()
    if nu > n:
        raise ConfigError(f"mpc.control_horizon: expected 1 <= Nu <= N = {n}, got {nu}")
    return n, nu


def tuning(schedule=()):
    return Tuning("mpc", {"mpc.horizon": 10, "mpc.control_horizon": 3}, horizons, schedule)


def test_every_dynamic_name_is_declared_and_only_those_are_dynamic():
    assert {name for name, entry in PARAMETERS.items() if entry.dynamic} == set(DYNAMIC)


def test_a_schedule_is_read_in_time_order_and_its_text_reads_back_the_same():
    entries = read_schedule([{"t_s": 60, "set": {"mpc.q": [1, 2, 3, 4, 5, 6]}},
                             {"t_s": 5.5, "set": {"guidance.circle_of_acceptance_m": 2}}])
    assert [entry.time_s for entry in entries] == [5.5, 60.0]
    assert entries[1].values == {"mpc.q": [1.0, 2.0, 3.0, 4.0, 5.0, 6.0]}       # as the schema types it
    assert entries[0].values == {"guidance.circle_of_acceptance_m": 2.0}
    assert read_schedule(schedule_text(entries_as_list(entries))) == entries
    assert read_schedule("") == () and schedule_text([]) == ""


def entries_as_list(entries):
    return [{"t_s": entry.time_s, "set": entry.values} for entry in entries]


@pytest.mark.parametrize("schedule, words", [
    ([{"t_s": 1, "set": {"vehicle.length_m": 2.0}}], "vehicle.length_m: read-only"),
    ([{"t_s": 1, "set": {"mpc.nonsense": 2.0}}], "mpc.nonsense: not a parameter"),
    ([{"t_s": -1, "set": {"mpc.q": [1] * 6}}], "[0].t_s: expected a sim time >= 0 s, got -1"),
    ([{"t_s": 1, "set": {}}], "[0].set: expected a mapping"),
    ([{"t_s": 1}], "[0]: expected {t_s: s, set: {name: value}}"),
    ({"t_s": 1}, "expected a list"),
    ("[{t_s: 1, set: ", "not valid YAML or JSON"),
])
def test_a_bad_schedule_is_refused_naming_the_entry_and_the_field(schedule, words):
    with pytest.raises(ConfigError) as error:
        read_schedule(schedule)
    assert words in str(error.value)


def test_a_request_is_refused_whole_and_changes_nothing():
    owner = tuning()
    with pytest.raises(ConfigError, match="Nu <= N = 2, got 3"):
        owner.stage({"mpc.horizon": 2})             # alone it breaks Nu <= N
    with pytest.raises(ConfigError, match="mpc.sample: not a parameter of mpc"):
        owner.stage({"mpc.horizon": 20, "mpc.sample": 1})
    assert owner.take(0) == (None, [])
    assert owner.values == {"mpc.horizon": 10, "mpc.control_horizon": 3}


def test_a_request_is_taken_together_at_the_next_sample_and_recorded():
    owner = tuning()
    owner.stage({"mpc.horizon": 2, "mpc.control_horizon": 2})      # together they keep Nu <= N
    parsed, changes = owner.take(3_000_000_000)
    assert parsed == (2, 2)
    assert changes == [ParameterChange(3.0, "mpc", "mpc.horizon", 10, 2),
                       ParameterChange(3.0, "mpc", "mpc.control_horizon", 3, 2)]
    assert json.loads(json.dumps(changes[0].as_dict())) == {"time_s": 3.0, "node": "mpc", "name": "mpc.horizon",
                                                              "old": 10, "new": 2}
    assert owner.take(3_100_000_000) == (None, [])                  # taken once


def test_a_value_set_to_what_it_was_changes_nothing():
    owner = tuning()
    owner.stage({"mpc.horizon": 10})
    assert owner.take(0) == (None, [])


def test_the_schedule_is_taken_at_the_first_sample_at_or_after_its_time_and_only_its_owners_names():
    schedule = read_schedule([{"t_s": 0.25, "set": {"mpc.horizon": 12, "guidance.circle_of_acceptance_m": 1.0}}])
    owner = tuning(schedule)
    assert owner.take(200_000_000) == (None, [])
    parsed, changes = owner.take(300_000_000)
    assert parsed == (12, 3) and [change.name for change in changes] == ["mpc.horizon"]
    assert changes[0].time_s == 0.3


def test_a_schedule_the_reader_refuses_is_refused_before_the_run_naming_its_time():
    owner = tuning((ScheduledChange(4.0, {"mpc.control_horizon": 11}),))
    with pytest.raises(ConfigError, match="the change at t_s = 4 s: mpc.control_horizon: expected 1 <= Nu <= N"):
        owner.check_schedule()


def test_a_live_change_the_schedule_would_then_refuse_is_refused_now():
    # N = 10, Nu = 3; the schedule makes N = 4 at 60 s: a live Nu = 6 is fine now, not then.
    owner = tuning(read_schedule([{"t_s": 60, "set": {"mpc.horizon": 4}}]))
    with pytest.raises(ConfigError, match=r"mpc.control_horizon: refused, as the schedule would then fail: "
                                          r".*t_s = 60 s: mpc.control_horizon: expected 1 <= Nu <= N = 4, got 6"):
        owner.stage({"mpc.control_horizon": 6})
    owner.stage({"mpc.control_horizon": 4})
    assert owner.take(1_000_000_000)[0] == (10, 4)
    assert owner.take(60_000_000_000)[0] == (4, 4)


def test_a_successor_flies_on_with_the_values_and_skips_the_schedule_taken():
    schedule = read_schedule([{"t_s": 1, "set": {"mpc.horizon": 12}}, {"t_s": 5, "set": {"mpc.horizon": 14}}])
    before = tuning(schedule)
    before.take(1_000_000_000)
    before.stage({"mpc.control_horizon": 4})
    before.take(2_000_000_000)
    record = json.loads(json.dumps(before.record()))
    assert record == {"node": "mpc", "taken_ns": 2_000_000_000,
                      "values": {"mpc.horizon": 12, "mpc.control_horizon": 4}}
    after = tuning(schedule)                    # respawned: the run's parameters again
    after.resume(record)
    parsed, changes = after.take(3_000_000_000)
    assert parsed == (12, 4) and {c.name for c in changes} == {"mpc.horizon", "mpc.control_horizon"}
    assert after.take(4_000_000_000) == (None, [])          # the entry at 1 s is not taken again
    assert after.take(5_000_000_000)[0] == (14, 4)          # the one still to come is
    with pytest.raises(ConfigError, match="expected the tuning record of mpc"):
        tuning().resume({"node": "guidance", "values": {}})
