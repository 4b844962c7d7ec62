"""Fly a brought-up graph (auv_sim.graph.bringup.Graph) to the end of its run and make each vehicle's RunLog.

The run ends at mission complete, at the plant's divergence, at t_max, or at a stop request; a stall or a dead
plant ends it too. Then the samples up to the stop come in, for as long as they keep coming (a busy machine
delivers them late, not never), and the log is made from what the launcher's monitor heard. The graph is
taken by what it does (spin_until, caught_up, its vehicles' monitors), so that this module needs none of the
nodes the graph is built of.
"""

import math
import signal
import time

from auv_msgs_py.core.clock import sample_ns
from auv_msgs_py.ros.topics import DIAGNOSTICS, MISSION_STATUS
from auv_sim.graph.failure import GraphFailure

STALL_TIMEOUT_S = 30.0      # wall time without a new sample before a run is given up
# Wall time without one more of the last samples before they are given up (and counted missing):
# four graphs at once on two cores can starve a monitor for seconds, and a sample that comes late
# is not lost; only a run whose samples truly stopped waits this long at its end.
SETTLE_TIMEOUT_S = 15.0
# However long the monitor keeps taking messages at the end (a launcher behind a backlog of other
# messages, e.g. a flood of bad ones, reaches the last samples after them), it waits at most this.
SETTLE_LIMIT_S = 120.0
SETTLE_IGNORED = (DIAGNOSTICS, MISSION_STATUS)


def fly_to_the_end(graph, progress, interrupt):
    """Spin `graph` to the end of its run and give the run's RunLog (with several vehicles, theirs, in order).

    The run ends at mission complete, at the plant's divergence, at t_max, or when `interrupt`
    (a StopRequest, or None) is requested; a stall or a dead plant (GraphFailure) ends it too,
    and is the log's fault. Then the samples up to the stop come in (for as long as they keep
    coming) and the log is made from them. GraphFailure if the run stopped before its first
    sample. Several vehicles fly until each has come to its end.
    """
    runs = [VehicleRun(graph, vehicle, progress, interrupt) for vehicle in graph.vehicles]
    _fly(graph, runs, progress, interrupt)
    if progress:                # where the loop got to, now: not after the last samples have settled
        progress.update(graph.newest, force=True)
    for run in runs:
        if run.stop is None:
            run.stop_where_the_loop_got_to()
    for run in runs:
        run.settle()
    logs = [run.log() for run in runs]
    return logs[0] if len(logs) == 1 else logs


def _fly(graph, runs, progress, interrupt):
    """Spin until every run is finished or `interrupt` is requested, each new sample of a vehicle still flying
    within STALL_TIMEOUT_S (the first step past t_0, of a graph left unconfigured, whenever its lifecycle manager
    has brought every node up); a GraphFailure (a stall, a dead plant) ends the flight, its text kept as each
    run's `failure`. Each run's wall time is taken when it has come to its end."""
    started = time.monotonic()

    def flying():
        """The runs still flying; each one that has come to its end is given its wall time then."""
        left = [run for run in runs if not run.finished()]
        for run in runs:
            if run.stop is not None and run.wall_time_s is None:
                run.wall_time_s = time.monotonic() - started
        return left

    def interrupted():
        return interrupt is not None and interrupt.requested

    try:
        while (left := flying()) and not interrupted():
            last = [run.monitor.latest_stamp for run in left]
            # Left unconfigured, the plant announces t_0 when activated and steps once every node is active.
            timeout = math.inf if not any(last) and graph.unconfigured else STALL_TIMEOUT_S

            def moved_on(left=left, last=last):
                return interrupted() or any(run.finished() or run.monitor.latest_stamp != stamp
                                            for run, stamp in zip(left, last))

            if not graph.spin_until(moved_on, timeout, progress):
                newest = max((stamp or 0 for stamp in last), default=0)
                raise GraphFailure(f"no new sample for {STALL_TIMEOUT_S} s (last at {newest * 1e-9:.1f} s "
                                   "sim time)")
            now = time.monotonic()
            for run, stamp in zip(left, last):
                if run.start_up_s is None and stamp is not None and run.monitor.latest_stamp != stamp:
                    run.start_up_s = now - started
    except GraphFailure as exc:
        for run in runs:
            run.failure = str(exc)
    for run in runs:
        if run.wall_time_s is None:
            run.wall_time_s = time.monotonic() - started


class VehicleRun:
    """One vehicle's run in a graph on its way to the end (fly_to_the_end's steps).

    Attributes
    ----------
    stop : int or None
        The stamp [ns] the run's log ends at, once known.
    failure : str or None
        The first GraphFailure's text (a stall, a node that died), if any.
    start_up_s : float or None
        Wall time [s] until the monitor heard the loop's first step.
    wall_time_s : float or None
        Wall time [s] the run flew, once it has stopped.
    """

    def __init__(self, graph, vehicle, progress, interrupt):
        self.graph, self.vehicle, self.progress, self.interrupt = graph, vehicle, progress, interrupt
        self.monitor, self.newest, self.scenario = vehicle.monitor, vehicle.newest, vehicle.scenario
        self.end = sample_ns(int(round(self.scenario.t_max / self.scenario.sample_time)), self.scenario.sample_time)
        self.start_up_s = self.wall_time_s = None
        self.stop = None
        self.failure = None

    def finished(self):
        """Whether the run has come to its end (mission complete, plant diverged, t_max), `stop`
        set to it; never before guidance's first status, which every end is stamped against."""
        if self.stop is not None:
            return True
        if not self.monitor.progress:
            return False
        self.stop = self._end_stamp()
        return self.stop is not None

    def _end_stamp(self):
        """The first of mission complete and the plant's divergence, else t_max once the loop is past it."""
        monitor = self.monitor
        stop = monitor.complete_stamp()
        diverged = monitor.diverged_stamp()
        if diverged is not None and (stop is None or diverged < stop):
            stop = diverged
        if stop is None and monitor.latest_stamp is not None and monitor.latest_stamp >= self.end:
            stop = self.end
        return stop

    def interrupted(self):
        return self.interrupt is not None and self.interrupt.requested

    def stop_where_the_loop_got_to(self):
        """`stop` for a run that did not come to its end: the loop's newest sample, at least
        guidance's first status; GraphFailure (the monitor's faults with it) if there is none."""
        monitor = self.monitor
        # Where the loop got to, not where the monitor has got to: a fault the launcher saw (a dead
        # plant) is stamped at the loop's newest sample, and its samples are already in this
        # process's readers, for the monitor to take while the run settles.
        self.stop = max((stamp for stamp in (monitor.latest_stamp, self.newest.refresh().stamp)
                         if stamp is not None), default=None)
        # Stopped early, this process may not have discovered guidance's writers yet though the
        # loop runs (a node process's discovery announcements can be lost on a loaded machine and
        # the next come seconds later): their TRANSIENT_LOCAL history, the mission's progress
        # from t_0 on, arrives once they are matched.
        if self.stop is not None and not monitor.progress:
            try:
                self.graph.spin_until(lambda: bool(monitor.progress), SETTLE_TIMEOUT_S)
            except GraphFailure as exc:
                self.failure = self.failure or str(exc)
        if self.stop is None or not monitor.progress:
            raise GraphFailure(self.failure or f"stopped ({_signal_name(self.interrupt)}) before the first sample",
                               monitor.event_faults())
        self.stop = max(self.stop, monitor.progress[0].stamp)     # free-running, guidance may be a sample ahead

    def settle(self):
        """Wait for the samples up to `stop` for as long as they keep coming (a busy machine
        delivers them late, not never): give up only after SETTLE_TIMEOUT_S in which the monitor
        took no message at all, or after SETTLE_LIMIT_S. Not one more sample is not enough: a
        launcher behind a backlog of other messages (a flood of bad ones, each read and counted)
        reaches the last samples only after it. What is still missing then is counted in the faults. A free-running
        run that was stopped settles for SETTLE_TIMEOUT_S at most: its nodes fly on while it settles, so messages keep
        coming, and the samples it lost (it waits for nobody) never will."""
        graph, monitor, sample_time = self.graph, self.monitor, self.scenario.sample_time
        free_running = not self.scenario.parameters["sil"]["lockstep"]
        limit = time.monotonic() + (SETTLE_TIMEOUT_S if free_running and self.interrupted() else SETTLE_LIMIT_S)
        progress = None
        try:
            while not graph.caught_up(self.stop, self.vehicle) and time.monotonic() < limit:
                # The streams a sample is made of: what /diagnostics and the mission's status carry also comes
                # after the end (a node's periodic status), so they are no sign of a backlog.
                now = (monitor.missing_up_to(self.stop, sample_time),
                       sum(count for topic, count in monitor.heard.items() if topic not in SETTLE_IGNORED))
                if now == progress:
                    break               # not one message within SETTLE_TIMEOUT_S
                progress = now
                graph.spin_until(lambda: graph.caught_up(self.stop, self.vehicle), SETTLE_TIMEOUT_S)
        except GraphFailure as exc:         # a node died while the last samples came in
            self.failure = self.failure or str(exc)

    def log(self):
        """The RunLog up to `stop`, with its fault (the failure, else the plant's divergence, else
        the stop request that cut the mission short) and the signal that stopped it."""
        scenario, monitor = self.scenario, self.monitor
        log = monitor.run_log(self.stop, scenario.sample_time, scenario.input_bound, self.wall_time_s,
                              scenario.thrust_limits)
        log.start_up_s = self.wall_time_s if self.start_up_s is None else min(self.start_up_s, self.wall_time_s)
        diverged = [values["message"] for key, values in monitor.fault_events.items()
                    if key[0] == "plant_diverged" and key[2] <= self.stop]
        if self.failure:
            log.fault = self.failure.splitlines()[0]
        elif diverged:
            log.fault = diverged[0]
        elif self.interrupted() and not log.complete:
            log.fault = f"stopped by {_signal_name(self.interrupt)} at {self.stop * 1e-9:.1f} s sim time"
        if self.interrupted():
            log.stopped_by = self.interrupt.signal
        return log


def _signal_name(interrupt):
    if interrupt is None or interrupt.signal is None:
        return "a stop request"
    return signal.Signals(interrupt.signal).name
