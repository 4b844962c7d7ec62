"""A run's log rebuilt from what its topics say: live (auv_sim.graph.monitor) or from a bag
(auv_sim.recording.report).

RunAssembler keeps each sample by stamp, knows the mission's progress from /auv/mission_status,
and gives the RunLog (auv_sim.sil.run_log) the plain loop would have written, so that a plain run,
a live graph and a recording give their metrics through the same code. No Node lives here and
nothing imports rclpy: serialized messages in (auv_msgs_py.ros.wire reads them), numpy out.
"""

import json
import math

import numpy as np
from diagnostic_msgs.msg import DiagnosticStatus

from auv_msgs_py.core.clock import sample_ns
from auv_msgs_py.core.frames import enu_to_ned
from auv_msgs_py.core.tuning import ParameterChange
from auv_msgs_py.ros.conversions import (
    ALLOCATION_CLIPPED_KEY,
    DROP_PREFIX,
    FIRST_DROP_KEY,
    PARAMETER_CHANGES_KEY,
    REFERENCE_KEY,
    REFERENCE_STAMP_KEY,
    THRUSTERS_STOPPED_KEY,
    BadMessage,
    mission_progress_from_values,
    reference_from_text,
)
from auv_msgs_py.ros.topics import (
    DIAGNOSTICS,
    DISTURBANCE,
    DISTURBANCE_ESTIMATE,
    GROUND_TRUTH,
    MISSION_STATUS,
    ODOM,
    REFERENCE,
    THRUST_APPLIED,
    VEHICLE_NAMESPACE,
    WRENCH_APPLIED,
)
from auv_msgs_py.ros.wire import (
    read_diagnostic_array,
    read_diagnostic_status,
    read_mission_status,
    read_odometry,
    read_reference,
    read_thrust,
    read_wrench,
)
from auv_sim.sil.metrics import FAULT_KINDS, Faults
from auv_sim.sil.run_log import RunLog


class RunAssembler:
    """What a run's topics say, sample by sample, from a live graph or from a bag.

    Each sample is kept by stamp (so re-sent messages count once); unusable messages are
    skipped here as the nodes skip them. Faults come from /diagnostics: an entry whose
    `fault` value names a kind of FAULT_KINDS is one event; `drop TOPIC | REASON` values
    are a node's cumulative counts of refused messages (a respawned node counts from 0 again).
    /diagnostics is the graph's, global: of its statuses only the vehicle's are taken, those of the nodes in its
    `namespace` and of nodes in the root namespace (the launcher's monitor, the recorder), never another vehicle's.
    """

    topics = (ODOM, GROUND_TRUTH, WRENCH_APPLIED, THRUST_APPLIED, DISTURBANCE, DISTURBANCE_ESTIMATE, REFERENCE,
              DIAGNOSTICS, MISSION_STATUS)

    def __init__(self, namespace=VEHICLE_NAMESPACE):
        self._vehicle_prefix = namespace.rstrip("/") + "/"
        self.states, self.applied, self.disturbance, self.references, self.solver = {}, {}, {}, {}, {}
        self.estimates = {}             # stamp -> the MPC node's observer's d_hat, when it has one
        self.thrust = {}                # stamp -> the thrusts a thruster vehicle's plant delivered [N]
        self.solved_references = {}     # stamp -> the reference the MPC solved that sample for (its record)
        self.planned_without = {}       # stamp -> the thrusters the MPC planned that sample without (its record,
        #                                 controller.thruster_telemetry: every solve's, empty while none stopped)
        self.truth = {}                 # /auv/ground_truth by stamp: with navigation errors, the log's state
        self.progress = []              # MissionProgress, in stamp order
        self.faults = []                # (stamp, node, message) of every ERROR on /diagnostics
        self.fault_events = {}          # (kind, node, stamp, detail) -> values, in arrival order
        self.drop_reports = []          # (stamp, node, {(topic, reason): cumulative count}, first stamp)
        self.parameter_changes = {}     # (stamp, node) -> [ParameterChange] the node took at that sample
        self._latest = None             # the newest odometry stamp, kept as it comes (asked for every spin)
        self._take_state = self._keyed(self.states, read_odometry)
        self._handlers = {
            ODOM: self._on_odometry,
            GROUND_TRUTH: self._keyed(self.truth, read_odometry),
            WRENCH_APPLIED: self._keyed(self.applied, read_wrench),
            THRUST_APPLIED: self._keyed(self.thrust, read_thrust),
            DISTURBANCE: self._keyed(self.disturbance, read_wrench),
            DISTURBANCE_ESTIMATE: self._keyed(self.estimates, read_wrench),
            REFERENCE: self._keyed(self.references, read_reference),
            DIAGNOSTICS: self._on_diagnostics,
            MISSION_STATUS: self._on_progress,
        }

    def add(self, topic, data):
        """Take one serialized message (its CDR bytes, as a raw subscription or a bag holds it) of one
        of `topics`, read by auv_msgs_py.ros.wire: no message objects on the way."""
        self._handlers[topic](data)

    @staticmethod
    def _keyed(store, read):
        """A handler keeping what read(data) gives after the stamp, by stamp (the first of a stamp);
        it returns the stamp, None for a message that is unusable."""
        def take(data):
            try:
                stamp, *value = read(data)
            except BadMessage:
                return None
            store.setdefault(stamp, value[0] if len(value) == 1 else tuple(value))
            return stamp
        return take

    def _on_odometry(self, data):
        stamp = self._take_state(data)
        if stamp is not None and (self._latest is None or stamp > self._latest):
            self._latest = stamp

    def _on_diagnostics(self, data):
        try:
            stamp, statuses = read_diagnostic_array(data)
        except BadMessage:
            return
        for entry in statuses:
            if not (entry.name.startswith(self._vehicle_prefix) or entry.name.count("/") <= 1):
                continue                # another vehicle's node
            values = entry.values
            try:
                solve = None if "solve_time_s" not in values else (
                    float(values["solve_time_s"]), entry.message, int(values["iterations"]),
                    values.get("fallback") == "True", values.get("restarted") == "True",
                    values.get(ALLOCATION_CLIPPED_KEY) == "True")
                solved_for = (reference_from_text(values[REFERENCE_KEY]) if solve and REFERENCE_KEY in values
                              and values.get(REFERENCE_STAMP_KEY) == str(stamp) else None)
                drops = {tuple(key[len(DROP_PREFIX):].split(" | ", 1)): int(value)
                         for key, value in values.items() if key.startswith(DROP_PREFIX) and " | " in key}
                first = int(values[FIRST_DROP_KEY]) if values.get(FIRST_DROP_KEY) else stamp
                changes = ([ParameterChange(**change) for change in json.loads(values[PARAMETER_CHANGES_KEY])]
                           if PARAMETER_CHANGES_KEY in values else None)
                stopped = (tuple(int(index) for index in values[THRUSTERS_STOPPED_KEY].split())
                           if solve and THRUSTERS_STOPPED_KEY in values else None)
            except (ValueError, KeyError, TypeError):
                continue                # not one of this project's records: nothing of it is taken
            if changes:
                self.parameter_changes.setdefault((stamp, entry.name), changes)
            if solve:
                self.solver.setdefault(stamp, solve)
            if solved_for is not None:
                self.solved_references.setdefault(stamp, solved_for)
            if stopped is not None:
                self.planned_without.setdefault(stamp, stopped)
            if drops:
                self.drop_reports.append((stamp, entry.name, drops, first))
            kind = values.get("fault")
            if kind in FAULT_KINDS:
                detail = values.get("detail", "")
                key = (kind, "", 0, detail) if kind == "foreign_publishers" else (kind, entry.name, stamp, detail)
                self.fault_events.setdefault(key, {**values, "node": values.get("node", entry.name),
                                                   "message": entry.message})
            if entry.level == DiagnosticStatus.ERROR:
                self.faults.append((stamp, entry.name, entry.message))

    def _on_progress(self, data):
        try:
            progress = read_mission_status(data)
        except BadMessage:
            return
        self._keep_progress(progress)

    def add_unstamped_progress(self, data):
        """Take one serialized diagnostic_msgs/DiagnosticStatus of /auv/mission_status, its stamp in its
        `stamp_ns` value: what bags recorded before the status became a stamped DiagnosticArray hold."""
        try:
            progress = mission_progress_from_values(read_diagnostic_status(data).values)
        except BadMessage:
            return
        self._keep_progress(progress)

    def _keep_progress(self, progress):
        if not self.progress or progress.stamp >= self.progress[-1].stamp:
            self.progress.append(progress)

    @property
    def latest_stamp(self):
        """The newest stamp with odometry [ns], None before the first."""
        return self._latest

    def complete_stamp(self):
        """The stamp at which the mission was complete, or None."""
        done = [p.stamp for p in self.progress if p.complete]
        return done[0] if done else None

    def diverged_stamp(self):
        """The stamp of the first plant_diverged event, or None."""
        stamps = [key[2] for key in self.fault_events if key[0] == "plant_diverged"]
        return min(stamps) if stamps else None

    def _first_planned_without(self, stop):
        """(thruster, time [s]) of the first sample up to `stop` the MPC planned without each stopped thruster, in
        order (RunLog.thrusters_planned_without); None when no record says (no thrusters' report)."""
        if not self.planned_without:
            return None
        first = {}
        for stamp in sorted(s for s in self.planned_without if s <= stop):
            for index in self.planned_without[stamp]:
                first.setdefault(index, stamp * 1e-9)
        return sorted(first.items(), key=lambda item: (item[1], item[0]))

    def _missing(self, stamp, final):
        return (stamp not in self.states or self._reference(stamp) is None
                or not final and (stamp not in self.applied or stamp not in self.disturbance
                                  or stamp not in self.solver))

    def _reference(self, stamp):
        """The sample's reference: as guidance published it, else as the MPC's record of its solve
        names it (a guidance killed mid-publish may reach the MPC and not the launcher)."""
        reference = self.references.get(stamp)
        return self.solved_references.get(stamp) if reference is None else reference

    def missing_up_to(self, stop, sample_time):
        """How many samples up to `stop` lack their odometry, reference, wrench, wave force or solver record."""
        last = int(round(stop * 1e-9 / sample_time))
        return sum(self._missing(sample_ns(k, sample_time), sample_ns(k, sample_time) >= stop)
                   for k in range(last + 1))

    def has_everything_up_to(self, stop):
        """True once every sample before `stop` has its state, input and solver record."""
        stamps = [s for s in self.states if s < stop]
        return stop in self.states and all(s in self.applied and s in self.solver for s in stamps)

    def run_log(self, stop, sample_time, input_bound, wall_time, thrust_limits=None):
        """The run up to the sample `stop` as a RunLog (states to stop, inputs before it).

        Only aligned samples enter the series: sample k needs its odometry and reference and,
        before `stop`, the applied wrench and the MPC's record; any other is counted in
        faults.missing_samples (with the time of the first), never silently skipped. A thruster
        vehicle's run (`thrust_limits`: each thruster's (reverse, forward) limits [N]) has the thrusts
        delivered too, and the samples whose allocation the MPC node's record says was clipped.
        """
        log = RunLog(waypoints_ned=enu_to_ned(self.progress[-1].waypoints_enu),
                     input_bound=np.asarray(input_bound), sample_time=sample_time, wall_time=wall_time,
                     stop_ns=stop, thrust_limits=thrust_limits)
        last = int(round(stop * 1e-9 / sample_time))
        for k in range(last + 1):
            stamp = sample_ns(k, sample_time)
            final = stamp >= stop
            if self._missing(stamp, final):
                log.faults.add("missing_samples", stamp * 1e-9)
                continue
            # Before guidance's first answer (a free-running plant starts at once) the mission's
            # first state applies.
            progress = ([p for p in self.progress if p.stamp <= stamp] or self.progress[:1])[-1]
            # The metrics come from the true state: /auv/ground_truth when odometry carries errors.
            eta, nu = self.truth.get(stamp) or self.states[stamp]
            log.time.append(stamp * 1e-9)
            log.eta.append(eta)
            log.nu.append(nu)
            log.reference.append(self._reference(stamp))
            log.active.append(progress.active)
            log.leg_start.append(enu_to_ned(progress.leg_start))
            log.leg_end.append(enu_to_ned(progress.leg_end))
            if not final:
                solve_time, status, iterations, fallback, restarted, clipped = self.solver[stamp]
                log.tau.append(self.applied[stamp])
                if thrust_limits is not None:   # a sample its plant's record lacks is a gap, not a shift
                    log.thrust.append(self.thrust.get(stamp, np.full(len(thrust_limits[0]), np.nan)))
                    log.allocation_clipped += int(clipped)
                log.disturbance.append(self.disturbance.get(stamp, np.zeros(6)))
                if self.estimates:      # a sample a respawned MPC never published is a gap, not a shift
                    log.disturbance_estimate.append(self.estimates.get(stamp, np.full(6, np.nan)))
                log.solve_time.append(solve_time)
                log.status.append(status)
                log.iterations.append(iterations)
                log.faults.add("solver_fallbacks", stamp * 1e-9, int(fallback))
                log.faults.add("solver_restarts", stamp * 1e-9, int(restarted))
        self._add_reported(log.faults, stop)
        log.parameter_changes = self._changes_up_to(stop)
        log.thrusters_planned_without = self._first_planned_without(stop)
        final = [p for p in self.progress if p.stamp <= stop][-1]
        log.reached = [(index, stamp * 1e-9) for index, stamp in final.reached]
        log.complete = final.complete
        return log

    def _changes_up_to(self, stop):
        """The parameter changes the nodes reported up to `stop`, in the plain loop's order (at one sample
        guidance takes its changes before the controller), each value once: a respawned node takes the
        schedule's past entries again at its first sample, which changes nothing the run had not."""
        changes, holding = [], {}
        for (stamp, _), reported in sorted(self.parameter_changes.items()):
            for change in reported:
                if stamp <= stop and holding.get((change.node, change.name)) != change.new:
                    changes.append(change)
                    holding[(change.node, change.name)] = change.new
        return changes

    def event_faults(self, stop=None):
        """The faults reported up to the stamp `stop` (all, when None): events and dropped
        messages, for a run that ended before it had a RunLog to count its samples in."""
        faults = Faults()
        self._add_reported(faults, math.inf if stop is None else stop)
        return faults

    def _add_reported(self, faults, stop):
        """What the nodes reported up to `stop`: the fault events and the dropped messages."""
        self._add_events(faults, stop)
        self._add_drops(faults, stop)

    def _add_events(self, faults, stop):
        for (kind, _node, stamp, _detail), values in self.fault_events.items():
            if stamp > stop or kind in ("solver_fallbacks", "solver_restarts", "missing_samples"):
                continue            # counted from the samples themselves
            time_s = stamp * 1e-9
            if kind in ("node_exits", "node_restarts", "plant_diverged", "recorder_errors"):
                info = {"node": values["node"], "time_s": time_s}
                for key in ("status", "signal"):
                    if key in values:
                        info[key] = int(values[key]) if key == "status" else values[key]
                if kind in ("plant_diverged", "recorder_errors"):
                    info["reason"] = values["message"]
                faults.add(kind, time_s, detail=info)
            else:
                faults.add(kind, time_s)

    def _add_drops(self, faults, stop):
        """Each node's cumulative drop counts up to `stop`, summed over its restarts."""
        banked, latest, first = {}, {}, {}
        for stamp, node, counts, first_stamp in self.drop_reports:
            if stamp > stop:
                continue
            for key, count in counts.items():
                previous = latest.get((node, key), 0)
                if count < previous:            # the node was respawned: its count began again
                    banked[(node, key)] = banked.get((node, key), 0) + previous
                latest[(node, key)] = count
                first[key] = min(first.get(key, first_stamp), first_stamp)
        totals = {}
        for (node, key), count in latest.items():
            totals[key] = totals.get(key, 0) + count + banked.get((node, key), 0)
        for (topic, reason), count in sorted(totals.items()):
            faults.drop(topic, reason, first[(topic, reason)] * 1e-9, count)
