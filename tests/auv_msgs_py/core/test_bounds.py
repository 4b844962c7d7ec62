"""The state's physical bounds: the plant's divergence check."""

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from auv_msgs_py.core import bounds

value = st.floats(allow_nan=True, allow_infinity=True) | st.floats(-60.0, 60.0) | st.sampled_from([-50.0, 50.0, 1e5])


def numpy_beyond(values, limit):
    """The same predicate in numpy, as the check was written before it ran on floats."""
    values = np.asarray(values, dtype=float)
    return not np.all(np.isfinite(values)) or bool(np.any(np.abs(values) > limit))


@given(st.lists(value, min_size=3, max_size=3), st.sampled_from([50.0, 1e5]))
def test_beyond_is_the_numpy_predicate(values, limit):
    assert bounds.beyond(values, limit) == numpy_beyond(values, limit)


@given(st.lists(value, min_size=6, max_size=6), st.lists(value, min_size=6, max_size=6))
def test_a_state_is_refused_exactly_when_one_of_its_parts_is_beyond_its_bound(eta, nu):
    expected = (numpy_beyond(eta[:3], bounds.POSITION_LIMIT_M) or not np.all(np.isfinite(eta[3:]))
                or numpy_beyond(nu[:3], bounds.LINEAR_VELOCITY_LIMIT_MPS)
                or numpy_beyond(nu[3:], bounds.ANGULAR_VELOCITY_LIMIT_RADPS))
    reason = bounds.state_out_of_bounds(np.array(eta), np.array(nu))
    assert (reason is not None) == expected
    assert reason is None or any(word in reason for word in ("position", "attitude", "velocity"))
