"""mpc_node: the minimax MPC; turns odometry and reference into /auv/wrench_cmd (and, for a vehicle with
thrusters, /auv/thrust_cmd).

Lockstep (default): it acts only on an odometry and a reference of the same stamp, once
per stamp (a re-sent pair gets the same wrench again, so the solver's warm start, and
with it the trajectory, does not depend on re-sends). Free-running: on each odometry it
uses the newest reference, refusing one older than `sil.max_reference_age_s`.
Solver status, iterations and time go to /diagnostics every sample. With its disturbance
observer on (`controller.observer.enabled`) the node publishes the estimate d_hat it used for
each sample on /auv/disturbance_estimate (base_link, FLU); a respawned node's observer starts
from zero, as the plain loop's does at t_0 (the launcher counts the respawn).
Its dynamic parameters (auv_msgs_py.core.schema.DYNAMIC: mpc.q, mpc.r, mpc.d_bar, the horizons and
tolerances, controller.pid.*, controller.observer.bandwidth_radps) can be set while it runs, and
`simulation.parameter_schedule` sets them at given sim times: each change is checked by the readers
that checked the node's parameters, taken at the start of the next sample it solves, the
controller rebuilt (auv_mpc.core.controller.retuned), and reported on /diagnostics at that stamp;
with `sil.tuning_file` a respawned node flies on with the values the one before it was tuned to.
A SIGINT that lands while OSQP solves reaches the node's stop flag right after the solve
(auv_mpc.core.qp_backends.OsqpBackend.solve), so the node stops at once.

A vehicle with thrusters (`vehicle.actuators.kind: thrusters`): the node publishes each sample's thruster
setpoints on /auv/thrust_cmd (sensor_msgs/JointState, stamped with the sample; docs/graph.md), which its plant
applies, before the wrench they make: the MPC's thrusts in thruster space as it planned them, or the PID's
generalised force allocated as the plain loop's plant allocates it (ThrusterLayout.allocate: B^+ tau, each
thrust clipped to its limits), its clipping said on /diagnostics (`allocation_clipped`). With the thrusters'
report (`controller.thruster_telemetry`, auv_mpc.core.thruster_faults; lockstep only) the node also reads
/auv/thrust_applied and takes the report of each sample it commanded before it plans the next, as the plain
loop does; a thruster that stopped is planned without from then on (and found again by a respawned node at its
first command), each solve's record naming those it planned without (`thrusters_stopped`, counted in the run's
metrics).

Latency-aware control (`controller.latency.enabled`, auv_mpc.core.latency) free-running
(`sil.lockstep: false`): each odometry's age is its header.stamp against the node's clock (sim
time, /clock), both in samples (rounded to the nearest), and the controller plans from the state
predicted from the measurement to the present over the inputs it applied; the observer pairs each
measurement with the input at its own stamp. Navigation that stamps its estimates with their time
(the navigation node, a vehicle's own) is what makes it matter: the plant stamps its odometry with
the present. Guidance plans from the odometry as it arrives, not from the MPC's prediction (a node
of its own; its LOS point is then as far behind as the pose is old).

Lockstep with navigation (`navigation.enabled`: auv-sil run starts the navigation node): the node
plans on the navigation's estimate instead of the plant's odometry, as the plain loop does. For each
sample the navigation node says which estimate serves it (/auv/navigation/epoch: the sample's stamp
and the estimate's, paired here with the /auv/navigation/odom of that stamp, whichever comes first;
one stamp is one estimate, auv_guidance.core.navigator). With latency-aware control on, the estimate
is predicted from its stamp to the sample. The state so made goes out on /auv/control/odom, stamped
with the sample, and guidance (remapped onto it) answers it with the sample's reference: the plain
loop's order (predict, then guide, then solve), each link waiting for the one before. Without
navigation, lockstep latency-aware control is refused: the plant stamps its odometry with the present,
so there is no age to read.
"""

import numpy as np
from geometry_msgs.msg import PoseStamped, WrenchStamped
from nav_msgs.msg import Odometry
from sensor_msgs.msg import JointState, TimeReference

from auv_mpc.core.controller import build_controller, read_controller, retuned
from auv_msgs_py.core.clock import sample_ns
from auv_msgs_py.core.compiled_integration import COMPILED
from auv_msgs_py.core.params import ConfigError, Section, SilParameters, flatten
from auv_msgs_py.core.tuning import SCHEDULE, read_schedule
from auv_msgs_py.ros.conversions import (
    ALLOCATION_CLIPPED_KEY,
    REFERENCE_KEY,
    REFERENCE_STAMP_KEY,
    THRUSTERS_STOPPED_KEY,
    BadMessage,
    reference_text,
)
from auv_msgs_py.ros.lifecycle import ManagedNode
from auv_msgs_py.ros.navigation_messages import epoch_from_msg
from auv_msgs_py.ros.node_support import ERROR, OK, WARN, Diagnostics, LiveTuning, ReaderGate, StampGate, run_node
from auv_msgs_py.ros.parameters import declare_sections
from auv_msgs_py.ros.qos import INPUT_QOS, WRITER_QOS
from auv_msgs_py.ros.topics import (
    CONTROL_ODOM,
    DISTURBANCE_ESTIMATE,
    NAVIGATION_EPOCH,
    NAVIGATION_ODOM,
    ODOM,
    REFERENCE,
    THRUST_APPLIED,
    THRUST_CMD,
    WRENCH_CMD,
    relative,
)
from auv_msgs_py.ros.wire import (
    odometry_data,
    read_odometry,
    read_reference,
    read_thrust,
    thrust_data,
    wrench_data,
)

SECTIONS = ("vehicle", "sample_time_s", "input_bound", "controller", "mpc", "sil")
# The odometry's latency: what controller.observer.delay_samples: -1 stands for.
ODOMETRY_DELAY_PARAMETER = "sensors.odometry.delay_samples"
# Lockstep: plan on the navigation node's estimates (the chain of auv-sil run with navigation).
NAVIGATION_PARAMETER = "navigation.enabled"
# Estimates kept for an epoch still to come [count]: one arrives per sample, its epoch right after it.
KEPT_ESTIMATES = 64


class MpcNode(ManagedNode):
    """The MPC (or PID) as a managed node (auv_msgs_py.ros.lifecycle): configure reads its parameters and
    builds the controller; active, it answers; deactivated, it stops its output (`deactivate`)."""

    def __init__(self, **kwargs):
        super().__init__("mpc", **kwargs)

    def configure(self):
        COMPILED.defer()    # the RK4's machine code loads in the background at the first sample, not stalling it
        declared = declare_sections(self, SECTIONS, extra=(ODOMETRY_DELAY_PARAMETER, NAVIGATION_PARAMETER, SCHEDULE))
        root = Section(declared)
        odometry_delay = root.section("sensors").section("odometry").integer("delay_samples")   # the observer's -1
        navigation = root.section("navigation").flag("enabled")
        setup = read_controller(root, odometry_delay)
        self._sil = SilParameters.from_section(root.section("sil"))
        schedule = read_schedule(root.section("simulation").schedule("parameter_schedule"), SCHEDULE)
        root.finish()
        tuning = setup.tuning(flatten(declared), schedule)
        choice, params = setup.choice, setup.mpc
        if choice.oracle:
            raise ConfigError("controller.oracle: true needs the plant's model error and the true current, which "
                              "the plain loop (auv-sil simulate) hands the controller; a node has neither")
        if choice.latency.enabled and self._sil.lockstep and not navigation:
            raise ConfigError("controller.latency.enabled: true needs each measurement's own stamp, which the "
                              "plant's odometry in lockstep does not carry (it is stamped with the present sample); "
                              "fly it on the navigation filter (navigation.enabled: true), free-running "
                              "(sil.lockstep: false) on a navigation that stamps its estimates, or in the plain "
                              "loop (auv-sil simulate, campaigns)")
        if choice.thruster_telemetry and not self._sil.lockstep:
            raise ConfigError("controller.thruster_telemetry: true in the MPC node takes the report of each sample "
                              f"({THRUST_APPLIED}) before it solves the next, in lockstep (sil.lockstep: true); "
                              "free-running, a report may come after the next solve, which it is not made for")
        self._latency = choice.latency.enabled
        self._chain = navigation and self._sil.lockstep     # plan on the navigation's estimates, sample by sample
        self._mpc = build_controller(setup)
        self._thrusters = setup.vehicle.actuators     # None: the generalised-force box
        self._setpoints = (None if self._thrusters is None else
                           self.create_lifecycle_publisher(JointState, relative(THRUST_CMD), WRITER_QOS[THRUST_CMD]))
        self._wrench = self.create_lifecycle_publisher(WrenchStamped, relative(WRENCH_CMD), WRITER_QOS[WRENCH_CMD])
        self._estimate = (self.create_lifecycle_publisher(WrenchStamped, relative(DISTURBANCE_ESTIMATE),
                                                          WRITER_QOS[DISTURBANCE_ESTIMATE])
                          if choice.observer.enabled else None)
        self._sample_ns = sample_ns(1, setup.sample_time)
        # controller.thruster_telemetry: the thrusts delivered over a sample (the plant's report, as its
        # thrusters' ESCs would give it), taken before the next sample is planned.
        self._telemetry = choice.thruster_telemetry
        self._commanded = None          # (sample stamp [ns], the thrusts commanded over it [N]) of the last solve
        self._reported = None           # the stamp [ns] of the last sample whose report was taken
        if self._telemetry:
            self.create_subscription(JointState, relative(THRUST_APPLIED), self.when_active(self._on_thrust_report),
                                     INPUT_QOS, raw=True)
        self._diagnostics = Diagnostics(self)
        # No sample is answered before every reader the launcher expects listens (auv_msgs_py.ros.qos).
        self._readers = ReaderGate(self, self._sil.expected_readers)
        self._tuning = LiveTuning(self, tuning, self._diagnostics, self._sil.tuning_file)
        # Raw: odometry and reference come as CDR bytes, the wrench goes as bytes (auv_msgs_py.ros.wire).
        if self._chain:
            self._estimates = {}            # the navigation's estimates by stamp [ns]: (eta, nu)
            self._epoch = None              # (sample, estimate stamp) [ns] of an epoch still to be planned
            self._planned = None            # (sample stamp [ns], its /auv/control/odom) last planned
            self._control = self.create_lifecycle_publisher(Odometry, relative(CONTROL_ODOM), WRITER_QOS[CONTROL_ODOM])
            self.create_subscription(Odometry, relative(NAVIGATION_ODOM),
                                     self.when_active(self._on_estimate), INPUT_QOS,
                                     raw=True)
            self.create_subscription(TimeReference, relative(NAVIGATION_EPOCH),
                                     self.when_active(self._on_epoch), INPUT_QOS)
        else:
            self.create_subscription(Odometry, relative(ODOM), self.when_active(self._on_odometry), INPUT_QOS, raw=True)
        self.create_subscription(PoseStamped, relative(REFERENCE),
                                 self.when_active(self._on_reference), INPUT_QOS, raw=True)
        self._state = None              # (stamp, eta, nu)
        self._reference = None          # (stamp, y_ref)
        self._solved = None             # (stamp, serialized wrench, serialized setpoints or None) of the last solve
        self._refused = 0
        self._stamps = StampGate(self, self._diagnostics, self.topic_name(NAVIGATION_EPOCH if self._chain else ODOM))
        self.get_logger().info(f"minimax MPC, N = {params.horizon}, Nu = {params.control_horizon}, "
                               f"d_bar = {params.d_bar.tolist()}" if choice.kind == "mpc" else
                               f"PID baseline, wn = {choice.pid.natural_frequency.tolist()} rad/s")

    def deactivate(self):
        """Stop the output safely. Free-running (wall time, as on a vehicle) one zero command goes out, stamped
        with the present: the plant applies it at once, and its own fallback, the zero wrench, after
        sil.command_timeout_s without a command (a thruster driver's watchdog): the thrusters stop, as
        Nav2's controller server stops a robot with a zero twist. In lockstep nothing goes out: the plant
        waits for the answer of the sample it holds, so the graph's time stops with the MPC (nothing is
        integrated, no force acts) and goes on from that sample once the MPC is active again."""
        if self._sil.lockstep:
            return
        stamp = self.get_clock().now().nanoseconds
        self._publish(wrench_data(np.zeros(6), stamp), None if self._thrusters is None else
                      thrust_data(np.zeros(len(self._thrusters.thrusters)), self._thrusters.names, stamp))

    def release(self):
        self._tuning.release()
        self._mpc = self._state = self._reference = self._solved = self._commanded = self._reported = None

    def _on_thrust_report(self, data):
        """What the thrusters delivered over a sample: taken (MinimaxMpc.take_thruster_report) when it is
        the report of the sample this node last commanded, then the next sample planned if it waited."""
        try:
            stamp, delivered = read_thrust(data, self._thrusters.names)
        except BadMessage as error:
            self._diagnostics.drop(self.topic_name(THRUST_APPLIED), error)
            return
        if self._commanded is None or stamp != self._commanded[0] or stamp == self._reported:
            return                      # not of the last command (a respawned node's first), or taken already
        stopped = self._mpc.take_thruster_report(self._commanded[1], delivered)
        self._reported = stamp
        if stopped:
            self.get_logger().warning(f"thruster(s) {', '.join(self._thrusters.names[i] for i in sorted(stopped))} "
                                      f"stopped over the sample of t = {stamp * 1e-9:.2f} s: planned without")
        if self._chain:
            self._plan()
        else:
            self._act()

    def _waiting_for_report(self):
        """Whether the thrusters' report of the last sample commanded is still to be taken (lockstep)."""
        return self._telemetry and self._commanded is not None and self._reported != self._commanded[0]

    def _on_odometry(self, data):
        try:
            stamp, eta, nu = read_odometry(data)
        except BadMessage as error:
            self._diagnostics.drop(self.topic_name(ODOM), error)
            return
        if not self._stamps.admit(stamp):
            return
        self._state = (stamp, eta, nu)
        self._act()

    def _on_estimate(self, data):
        try:
            stamp, eta, nu = read_odometry(data)
        except BadMessage as error:
            self._diagnostics.drop(self.topic_name(NAVIGATION_ODOM), error)
            return
        self._estimates[stamp] = (eta, nu)
        if len(self._estimates) > KEPT_ESTIMATES:
            del self._estimates[min(self._estimates)]
        self._plan()

    def _on_epoch(self, msg):
        try:
            sample, estimate_stamp = epoch_from_msg(msg)
        except BadMessage as error:
            self._diagnostics.drop(self.topic_name(NAVIGATION_EPOCH), error)
            return
        if self._planned is not None and sample <= self._planned[0]:
            if sample == self._planned[0]:      # a re-sent sample: the same state and wrench again
                self._control.publish(self._planned[1])
                self._act()
            return                              # an epoch planned before (a respawned navigation's replay)
        if self._stamps.admit(sample):
            self._epoch = (sample, estimate_stamp)
            self._plan()

    def _plan(self):
        """The sample's state, once its epoch and estimate are both here: predicted to the sample by
        latency-aware control, published for guidance, and solved on with the sample's reference."""
        if self._epoch is None or self._epoch[1] not in self._estimates or self._waiting_for_report():
            return
        sample, estimate_stamp = self._epoch
        self._epoch = None
        eta, nu = self._estimates[estimate_stamp]
        if self._latency:
            taken_at, now = round(estimate_stamp / self._sample_ns), round(sample / self._sample_ns)
            eta, nu = self._mpc.present(eta, nu, taken_at, now)
        self._state = (sample, eta, nu)
        self._planned = (sample, odometry_data(eta, nu, sample))
        self._control.publish(self._planned[1])
        self._act()

    def _on_reference(self, data):
        try:
            self._reference = read_reference(data)
        except BadMessage as error:
            self._diagnostics.drop(self.topic_name(REFERENCE), error)
            return
        if self._sil.lockstep:
            self._act()

    def _act(self):
        if self._state is None or self._reference is None:
            return
        if not self._readers.open:      # not solved: the plant re-sends the sample, and guidance its reference
            self.get_logger().info(f"waiting for readers of {self._readers.waiting_for()}", throttle_duration_sec=5.0)
            return
        stamp, eta, nu = self._state
        reference_stamp, y_ref = self._reference
        if self._solved and self._solved[0] == stamp:
            self._publish(*self._solved[1:])        # a re-sent sample: the same answer
            return
        if self._sil.lockstep and reference_stamp != stamp:
            return                                  # wait for the pair of this stamp
        if self._waiting_for_report():
            return                                  # and for the thrusters' report of the sample before
        age = (stamp - reference_stamp) * 1e-9
        if not self._sil.lockstep and age > self._sil.max_reference_age_s:
            self._refused += 1
            self._diagnostics.publish(stamp, WARN, f"reference {age:.3f} s old: refused",
                                      {"refused_references": self._refused})
            return
        if (self._estimate is not None and not self._latency and self._solved
                and stamp - self._solved[0] != self._sample_ns):
            self._mpc.observer.skip()               # not the next sample: the observer differences anew
        parsed, changes = self._tuning.take(stamp)  # what was set since the last solve, or is scheduled now
        if parsed is not None:
            self._mpc = retuned(self._mpc, parsed, changes)
        if self._latency and not self._chain:   # the state predicted from the measurement's stamp to the present
            now = round(self.get_clock().now().nanoseconds / self._sample_ns)
            eta, nu = self._mpc.present(eta, nu, min(round(stamp / self._sample_ns), now), now)
        result = self._mpc.solve(eta, nu, y_ref)
        setpoints, thruster_record = None, {}
        if self._thrusters is not None:
            thrust = getattr(result, "thrust", None)    # the MPC's, planned in thruster space
            if thrust is None:                          # the PID's tau, allocated as the plain loop's plant does
                thrust, clipped = self._thrusters.allocate(result.tau)
                thruster_record = {ALLOCATION_CLIPPED_KEY: clipped}
            if self._telemetry:
                stopped = sorted(self._mpc.inner.stopped)     # the MPC's own set (a retune keeps it)
                thruster_record[THRUSTERS_STOPPED_KEY] = " ".join(str(index) for index in stopped)
            setpoints = thrust_data(thrust, self._thrusters.names, stamp)
            self._commanded = (stamp, thrust)
        self._solved = (stamp, wrench_data(result.tau, stamp), setpoints)
        self._publish(*self._solved[1:])
        if self._estimate is not None:
            self._estimate.publish(wrench_data(self._mpc.estimate, stamp))
        level = ERROR if result.fallback else OK
        # With the reference it solved for (REFERENCE_KEY): a run's log has it even when the guidance
        # that sent it died before the launcher heard it (auv_sim.recording.run_assembler).
        self._diagnostics.publish(stamp, level, result.status, {
            "stamp_ns": stamp, "solve_time_s": result.solve_time, "iterations": result.iterations,
            "fallback": result.fallback, "restarted": result.restarted,
            "worst_case_cost": result.worst_case_cost, "refused_references": self._refused,
            REFERENCE_STAMP_KEY: reference_stamp, REFERENCE_KEY: reference_text(y_ref), **thruster_record})

    def _publish(self, wrench, setpoints):
        """A sample's answer: the thruster setpoints first (what a thruster vehicle's plant waits for), then
        the wrench."""
        if setpoints is not None:
            self._setpoints.publish(setpoints)
        self._wrench.publish(wrench)


def main(argv=None):
    return run_node(MpcNode, "mpc_node: velocity-form LPV minimax MPC on OSQP; subscribes "
                    f"{ODOM} and {REFERENCE}; publishes {WRENCH_CMD} (and, for a vehicle with thrusters, "
                    f"{THRUST_CMD}).", SECTIONS, argv)
