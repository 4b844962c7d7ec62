"""Sample time as every part of the loop counts it: integer nanoseconds, exact and shared.

The plain loop, the nodes and the recordings stamp sample k with the same integer, so that a
sample is found by its stamp everywhere (dictionary keys, message headers, bag log times)
without a float comparison. No ROS here: builtin_interfaces/Time's (sec, nanosec) split is
given as plain integers, and auv_msgs_py.ros.conversions builds the message from it.
"""

NANOSECONDS_PER_SECOND = 1_000_000_000
# The last time builtin_interfaces/Time holds (its sec is an int32): "no longer holding the clock back".
LAST_TIME_NS = (2**31 - 1) * NANOSECONDS_PER_SECOND


def sample_ns(k, sample_time):
    """The stamp of sample k [ns], exact and the same in every node.

    Parameters
    ----------
    k : int
        The sample's index from t_0.
    sample_time : float
        Ts [s].

    Returns
    -------
    int
        round(k Ts 1e9).

    Examples
    --------
    >>> sample_ns(3, 0.1)
    300000000
    >>> [sample_ns(k, 0.1) for k in (0, 1)] == [0, 100_000_000]
    True
    """
    return int(round(k * sample_time * 1e9))


def stamp_parts(nanoseconds):
    """(sec, nanosec) of a time in integer nanoseconds, as builtin_interfaces/Time holds it:
    nanosec in [0, 1e9), also before 0.

    Examples
    --------
    >>> stamp_parts(1_500_000_000)
    (1, 500000000)
    >>> stamp_parts(-1)
    (-1, 999999999)
    """
    return int(nanoseconds // NANOSECONDS_PER_SECOND), int(nanoseconds % NANOSECONDS_PER_SECOND)
