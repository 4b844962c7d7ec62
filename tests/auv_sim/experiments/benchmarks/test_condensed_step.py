"""The condensed step's benchmark times both formulations over the same states and reports their ratios."""

import pytest

from auv_sim.experiments.benchmarks.condensed_step import CASES, condensed_step_cost


def test_both_formulations_are_timed_over_the_same_states_and_plan_alike():
    cost = condensed_step_cost(samples=15, rounds=1)
    assert set(cost) == set(CASES)
    for row in cost.values():
        assert row["states"] == 15
        assert row["p50_ratio"] == pytest.approx(row["condensed"]["p50_ms"] / row["epigraph"]["p50_ms"])
        assert row["p99_ratio"] == pytest.approx(row["condensed"]["p99_ms"] / row["epigraph"]["p99_ms"])
        assert row["max_plan_difference"] < 1e-9
