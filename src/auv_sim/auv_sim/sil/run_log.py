"""A run's log: what the plain loop records of one run, sample by sample.

RunLog holds the series the metrics (auv_sim.sil.metrics) and the report read. The plain loop
fills it as it flies; auv_sim.recording.run_assembler rebuilds the same RunLog from the graph's
topics, live or from a bag, so that a plain run, a live graph and a recording give their metrics
through the same code. No ROS here: the plain loop imports no ROS package at all.
"""

from dataclasses import dataclass, field

import numpy as np

from auv_sim.sil.metrics import Faults
from auv_sim.sil.provenance import environment


@dataclass
class RunLog:
    """Everything a run produced; state rows are samples t_0..t_K, input rows t_0..t_{K-1}."""

    waypoints_ned: np.ndarray
    input_bound: np.ndarray
    sample_time: float
    time: list = field(default_factory=list)
    eta: list = field(default_factory=list)
    nu: list = field(default_factory=list)
    reference: list = field(default_factory=list)
    active: list = field(default_factory=list)
    leg_start: list = field(default_factory=list)
    leg_end: list = field(default_factory=list)
    tau: list = field(default_factory=list)           # applied (saturated) input
    disturbance: list = field(default_factory=list)
    # The controller's disturbance observer's d_hat per input row (controller.observer), else empty.
    disturbance_estimate: list = field(default_factory=list)
    solve_time: list = field(default_factory=list)
    iterations: list = field(default_factory=list)
    status: list = field(default_factory=list)
    reached: list = field(default_factory=list)       # (waypoint index, time)
    complete: bool = False
    fault: str = None          # why the run stopped early, if it did
    wall_time: float = 0.0     # [s] the run's, start-up included
    start_up_s: float = 0.0    # [s] of wall_time before the loop's first step (the graph: node processes
    #                            starting, DDS discovery, every listener matched; 0 for the plain loop
    #                            and for a log rebuilt from a bag, which does not keep it)
    faults: Faults = field(default_factory=Faults)
    # navigation.enabled: per state row, (the sample the estimate is of, its NEES of position, velocity
    # and attitude (9 degrees of freedom), its position error per NED axis in its own sigmas); and the
    # measurements it refused as older than its buffer, with the first refusal's words. Empty, 0 and
    # None without navigation.
    navigation: list = field(default_factory=list)
    navigation_refused: int = 0
    navigation_refusal: str = None
    # A vehicle with thrusters: the thrusts delivered per input row [N], each thruster's (reverse, forward)
    # limits [N] as two arrays, and the samples whose generalised-force command (the PID's) was clipped in
    # its allocation to the thrusters. Empty, None and 0 for the generalised-force box.
    thrust: list = field(default_factory=list)
    thrust_limits: tuple = None
    allocation_clipped: int = 0
    # controller.thruster_telemetry: (thruster index, the time [s] of the first sample planned without it) of
    # each thruster the thrusters' report said had stopped, in order; None when the report is not read.
    thrusters_planned_without: list = None
    # The parameters changed while it flew (auv_msgs_py.core.tuning.ParameterChange), in order.
    parameter_changes: list = field(default_factory=list)
    stopped_by: int = None     # the signal (number) that stopped the run, if one did
    stop_ns: int = None        # the stamp the run's log ends at (its last sample)
    # Where the run was made (sil.provenance): this process's, or the recording's for a log rebuilt
    # from a bag (None when the bag does not say).
    environment: dict = field(default_factory=environment)

    def arrays(self):
        """The logged series as numpy arrays, keyed by name."""
        names = ("time", "eta", "nu", "reference", "active", "leg_start", "leg_end",
                 "tau", "disturbance", "solve_time", "iterations")
        return {name: np.asarray(getattr(self, name)) for name in names}
