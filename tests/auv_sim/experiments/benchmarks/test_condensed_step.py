"""The condensed step's benchmark times both formulations over the same states and reports their ratios."""

from auv_sim.experiments.benchmarks.condensed_step import CASES, condensed_step_cost


def test_both_formulations_are_timed_over_the_same_states_and_plan_alike():
    cost = condensed_step_cost(samples=15, rounds=1)
    assert set(cost) == set(CASES)
    for row in cost.values():
        assert row["states"] == 15
        for form in ("epigraph", "condensed"):
            assert 0.0 < row[form]["p50_ms"] <= row[form]["p99_ms"], form
        assert row["max_plan_difference"] < 1e-9
