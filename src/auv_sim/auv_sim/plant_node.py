"""plant_node: the simulated vehicle and its waves; owns the graph's time.

The plant, its actuators, the waves, the current and the odometry are the plain loop's
(auv_sim.simulator.assembly: read_plant_config, SimulatedPlant); this node adds time and topics.

Lockstep (default): at sample k it publishes /clock = t_k and /auv/odom(t_k), then waits
for /auv/wrench_cmd stamped t_k, integrates it (with the wave force) to t_{k+1},
publishes /clock and /auv/odom of t_{k+1} and then what it applied over the sample (the
wrench, the wave force and the current, stamped t_k): the state first, since the loop
waits for it and not for the rest (docs/benchmarks.md measures what that order saves). It
holds t_0 until the first wrench arrives and every listener the launcher expects has matched its
writers (`sil.min_subscribers` on the odometry, `sil.expected_readers` on each stream: the streams
are volatile, auv_msgs_py.ros.qos, so what was published before a reader matched never reaches it;
the state held is published once more when they all listen, unless it was since), and re-sends
its state every `sil.resend_period_s` while it waits (late joiners and respawned nodes catch up
from the current state). A slow MPC is waited for, however slow: only an MPC that is gone
(no publisher of the `mpc` node on /auv/wrench_cmd, or every writer's DDS liveliness lost)
for `sil.command_timeout_s` of wall time is a fault, a `command_timeouts` one: the zero
wrench is applied, an ERROR goes to /diagnostics, and the run goes on. So on a busy machine
the trajectory is the same as on an idle one.
Free-running (`sil.lockstep: false`): the plant steps on a wall timer at
`sil.real_time_factor`, holding the newest command (wall time is the point there); its first step
waits for the expected listeners as the lockstep loop's does.
Several vehicles on one graph (`sil.shared_clock`, lockstep: `auv-sil run --vehicles`) share one /clock, the
launcher's (auv_sim.graph.shared_clock): each plant then announces the sample it holds on its vehicle's clock
(/auv/clock in its namespace) instead, and publishes that sample (its state, then what the sample brought) only
once /clock has reached it, so that every vehicle's nodes see the sim time they would see alone; at its run's
end it announces the last time a Clock holds, and holds the others back no more.
A vehicle with thrusters (`vehicle.actuators.kind: thrusters`) takes its command as thruster setpoints
(/auv/thrust_cmd, a sensor_msgs/JointState of one thrust per thruster, named and ordered as the vehicle file
lists them) in place of the wrench: the plant waits for those, applies them through its thrusters (each
clipped to its limits and lagged, tau = B u) as the plain loop's SimulatedPlant.step(tau, thrust) does, and
publishes what they delivered on /auv/thrust_applied beside the wrench they made. Which command it waits for
is the vehicle's actuators' kind, never what happens to arrive, so the lockstep chain stays deterministic.
A non-finite or out-of-bounds state (auv_msgs_py.core.bounds) stops the plant at once
with a `plant_diverged` fault.
The run ends where the plain loop's ends: at the sample whose state guidance answers with a
complete mission (/auv/mission_status; guidance sends that status before the sample's reference,
so it is here before the wrench the reference brings), or at the sample of `simulation.t_max_s`.
The plant integrates no further, says why on /diagnostics and idles (the launcher or a user ends
the graph); with `sil.exit_at_end` its process ends once its last messages are acknowledged.
The path flown goes to /auv/path (transient-local), one pose per second of sim time
(auv_msgs_py.ros.markers).
The navigation sensors that are on (sensors.imu, .dvl, .depth, .usbl) measure at the plant's
integration steps; after each sample the plant publishes, after the state, every measurement that
has arrived by the sample's end, each stamped with the time it was taken (auv_msgs_py.ros.
navigation_messages): an IMU measurement of t_k + j h goes out at t_k+1, a position fix some
samples after its stamp (its acoustic travel time and processing). In lockstep it also publishes, with
each sample's state, the sample's handover (/auv/sensors/handover): the topic and stamp of every
measurement that sample brought, in the order measured, for the navigation node of the lockstep chain.
In that chain (lockstep with navigation.enabled) the measurements and handovers are offered transient-local, the
history a respawned navigation node rebuilds its filter from; elsewhere they are volatile streams
(auv_msgs_py.ros.qos).
The transform tree (REP 105, auv_msgs_py.core.frames): map -> odom once on /tf_static, and odom -> base_link
on /tf with every /auv/odom message it publishes (the same pose, the same stamp), where tf2_msgs is
importable. tf2_msgs is not on PyPI: without it the plant cannot publish /tf over DDS, says so once on its
log, and the graph runs as it does with it (no node of the loop reads /tf); the run's bag and the live view
make the same transforms from /auv/odom (auv_sim.recording.recorder, auv_sim.graph.foxglove_bridge).
"""

import time

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseWithCovarianceStamped, TwistStamped, TwistWithCovarianceStamped, WrenchStamped
from nav_msgs.msg import Odometry, Path
from rclpy.clock import Clock, ClockType
from rclpy.duration import Duration
from rclpy.event_handler import SubscriptionEventCallbacks
from rosgraph_msgs.msg import Clock as ClockMsg
from sensor_msgs.msg import FluidPressure, Imu, JointState

from auv_msgs_py.core.clock import LAST_TIME_NS, sample_ns
from auv_msgs_py.core.compiled_integration import COMPILED
from auv_msgs_py.core.frames import as_measured
from auv_msgs_py.core.params import ConfigError, Section, SilParameters
from auv_msgs_py.ros.conversions import BadMessage
from auv_msgs_py.ros.lifecycle import ManagedNode
from auv_msgs_py.ros.markers import PathTrail
from auv_msgs_py.ros.navigation_messages import dvl_msg, handover_data, imu_msg, position_fix_msg, pressure_msg
from auv_msgs_py.ros.node_support import OK, Diagnostics, ReaderGate, run_node
from auv_msgs_py.ros.parameters import declare_sections
from auv_msgs_py.ros.qos import CHAIN_WRITER_QOS, INPUT_QOS, SHARED_CLOCK_QOS, TRANSFORM_WRITER_QOS, WRITER_QOS
from auv_msgs_py.ros.topics import (
    CLOCK,
    CURRENT,
    DISTURBANCE,
    DVL,
    GROUND_TRUTH,
    IMU,
    MISSION_STATUS,
    ODOM,
    PATH_FLOWN,
    POSITION_FIX,
    PRESSURE,
    SENSOR_HANDOVER,
    TF,
    TF_STATIC,
    THRUST_APPLIED,
    THRUST_CMD,
    VEHICLE_CLOCK,
    WRENCH_APPLIED,
    WRENCH_CMD,
    TFMessage,
    relative,
)
from auv_msgs_py.ros.wire import (
    clock_data,
    current_data,
    frame_prefix,
    later_clock,
    odometry_data,
    odometry_transform_data,
    read_mission_status,
    read_thrust,
    read_wrench,
    static_transform_data,
    thrust_data,
    wrench_data,
)
from auv_sim.simulator.assembly import SimulatedPlant, read_plant_config
from auv_sim.simulator.navigation_sensors import DvlMeasurement, ImuMeasurement, PositionFix, PressureMeasurement

MPC_NODE_NAME = "mpc"      # the node whose answers the lockstep loop waits for
SECTIONS = ("vehicle", "sample_time_s", "input_bound", "plant", "waves", "sensors", "sil")
T_MAX_PARAMETER = "simulation.t_max_s"      # the run's last sample: the plant integrates no further
NAVIGATION_PARAMETER = "navigation.enabled"  # in lockstep, the navigation chain: its measurements are replayed
ACK_TIMEOUT_S = 5.0         # wall time an ending plant waits for its last messages to be acknowledged
# Each navigation sensor's measurement: its topic, its message type, and the message made of it.
NAVIGATION_TOPICS = {
    ImuMeasurement: ("imu", IMU, Imu, lambda m: imu_msg(m.stamp_ns, m.attitude, m.angular_rate, m.specific_force,
                                                         m.attitude_variance, m.angular_rate_variance,
                                                         m.specific_force_variance)),
    DvlMeasurement: ("dvl", DVL, TwistWithCovarianceStamped, lambda m: dvl_msg(m.stamp_ns, m.velocity, m.variance)),
    PressureMeasurement: ("depth", PRESSURE, FluidPressure,
                          lambda m: pressure_msg(m.stamp_ns, m.pressure, m.variance)),
    PositionFix: ("usbl", POSITION_FIX, PoseWithCovarianceStamped,
                  lambda m: position_fix_msg(m.stamp_ns, m.position, m.variance)),
}


class PlantNode(ManagedNode):
    """The plant as a managed node (auv_msgs_py.ros.lifecycle): configure reads its parameters and builds
    the vehicle and its world at t_0; activate publishes the state it holds and starts the loop; inactive,
    it integrates nothing and publishes nothing, so the graph's time stops at the sample it holds (no
    /clock); activated again, it re-sends that sample and the loop goes on from it."""

    def __init__(self, **kwargs):
        super().__init__("plant", **kwargs)

    def configure(self):
        COMPILED.defer()    # the RK4's machine code loads in the background at the first sample, not stalling it
        root = Section(declare_sections(self, SECTIONS, extra=(T_MAX_PARAMETER, NAVIGATION_PARAMETER)))
        config = read_plant_config(root)
        self._sil = SilParameters.from_section(root.section("sil"))
        self._last_sample = int(round(root.section("simulation").number("t_max_s") / config.sample_time))
        navigation = root.section("navigation").flag("enabled")
        chain = self._sil.lockstep and navigation
        root.finish()
        self._sample_time = config.sample_time
        self._world = SimulatedPlant(config)            # the plain loop's plant, stepped as it steps it
        self._plant = self._world.plant
        waves = config.waves

        self._odom = self.create_lifecycle_publisher(Odometry, relative(ODOM), WRITER_QOS[ODOM])
        # Navigation errors (sensors.odometry.*): /auv/odom then carries what the controllers get,
        # with its covariance, and the true state goes to /auv/ground_truth for the run's log.
        self._measured = None
        if self._world.sensor is not None:
            self._variances = config.odometry.variances_enu_flu()
            self._truth = self.create_lifecycle_publisher(Odometry, relative(GROUND_TRUTH), WRITER_QOS[GROUND_TRUTH])
        # Its own clock, or with several vehicles on the graph's shared clock its vehicle's (module docstring).
        if self._sil.shared_clock and not self._sil.lockstep:
            raise ConfigError("sil.shared_clock: true needs sil.lockstep: true (several vehicles share the graph's "
                              "clock in lockstep only)")
        self._shared_clock = self._sil.shared_clock
        self._graph_time = None         # the shared /clock [ns], once heard
        self._held = None               # a shared-clock plant's next sample, until /clock reaches it
        if self._shared_clock:
            self._clock = self.create_lifecycle_publisher(ClockMsg, relative(VEHICLE_CLOCK), WRITER_QOS[VEHICLE_CLOCK])
            self.create_subscription(ClockMsg, CLOCK, self.when_active(self._on_graph_clock), SHARED_CLOCK_QOS,
                                     raw=True)
        else:
            self._clock = self.create_lifecycle_publisher(ClockMsg, CLOCK, WRITER_QOS[CLOCK])
        self._applied = self.create_lifecycle_publisher(WrenchStamped, relative(WRENCH_APPLIED),
                                                        WRITER_QOS[WRENCH_APPLIED])
        # The command the loop waits for: the wrench, or with thrusters each thruster's setpoint (module docstring).
        layout = config.vehicle.actuators
        self._thruster_names = None if layout is None else layout.names
        self._command_topic = WRENCH_CMD if layout is None else THRUST_CMD
        self._zero_command = np.zeros(6 if layout is None else len(layout.thrusters))
        self._thrust_applied = (None if layout is None else
                                self.create_lifecycle_publisher(JointState, relative(THRUST_APPLIED),
                                                                WRITER_QOS[THRUST_APPLIED]))
        self._disturbance = self.create_lifecycle_publisher(WrenchStamped, relative(DISTURBANCE),
                                                            WRITER_QOS[DISTURBANCE])
        self._path = self.create_lifecycle_publisher(Path, relative(PATH_FLOWN), WRITER_QOS[PATH_FLOWN])
        self._current_out = (None if self._world.current is None else
                             self.create_lifecycle_publisher(TwistStamped, relative(CURRENT), WRITER_QOS[CURRENT]))
        on = config.navigation.enabled()
        # In the navigation chain the measurements are its navigation node's replay (auv_msgs_py.ros.qos).
        writer_qos = CHAIN_WRITER_QOS if chain else WRITER_QOS
        self._measurements = {kind: (self.create_lifecycle_publisher(message_type, relative(topic), writer_qos[topic]),
                                     build, topic)
                              for kind, (sensor, topic, message_type, build) in NAVIGATION_TOPICS.items()
                              if sensor in on}
        # Lockstep with the navigation sensors on: each sample's handover names what it brought, so that the
        # navigation node fuses exactly that before it answers the sample (auv_msgs_py.ros.navigation_messages).
        self._handover = None
        if self._measurements and self._sil.lockstep:
            self._handover_out = self.create_lifecycle_publisher(DiagnosticArray, relative(SENSOR_HANDOVER),
                                                                 WRITER_QOS[SENSOR_HANDOVER])
            self._handover = handover_data(sample_ns(0, self._sample_time), [])
        self._trail = PathTrail(every=round(1.0 / self._sample_time))      # one pose per second of sim time
        self._tf = None
        # Beside other vehicles its frames carry its namespace (auv_msgs_py.ros.wire.frame_prefix), as the bag's do.
        self._frame_prefix = frame_prefix(self.get_namespace()) if self._shared_clock else ""
        if TFMessage is None:
            self.get_logger().info(f"tf2_msgs is not importable (it is not on PyPI): {TF} and {TF_STATIC} are not "
                                   "published over DDS; the run's bag and the live view make them from "
                                   f"{self.topic_name(ODOM)}")
        else:
            self._tf = self.create_lifecycle_publisher(TFMessage, TF, TRANSFORM_WRITER_QOS[TF])
            self._tf_static = self.create_lifecycle_publisher(TFMessage, TF_STATIC, TRANSFORM_WRITER_QOS[TF_STATIC])
        self._diagnostics = Diagnostics(self)
        # The loop starts once every reader the launcher expects has matched these writers (module docstring).
        self._readers = ReaderGate(self, self._sil.expected_readers)
        self._announced = False         # the state held published since every expected reader listens
        self._alive_writers = None      # alive writers on the command topic, once DDS has said
        # Before the command's subscription: a status and a command that are both waiting are taken in this order.
        self.create_subscription(DiagnosticArray, relative(MISSION_STATUS), self.when_active(self._on_mission_status),
                                 INPUT_QOS, raw=True)
        self._commands = self.create_subscription(
            WrenchStamped if layout is None else JointState, relative(self._command_topic),
            self.when_active(self._on_command),
            INPUT_QOS, raw=True, event_callbacks=SubscriptionEventCallbacks(liveliness=self._on_liveliness))

        self._k = 0
        self._loop_closed = False
        self._halted = None             # why the plant stopped integrating, if it did
        self._published_once = False    # the sample held has been published (its state, at least once)
        self.ended = False              # the process may end (run_node): the run's end, with sil.exit_at_end
        self._fallbacks = 0
        self._stale = 0
        self._command = None            # free-running: (tau or thrusts, wall time received)
        self._sample_started = self._last_sent = time.monotonic()
        self._gone_since = None         # wall time since which the MPC has been gone
        wall = Clock(clock_type=ClockType.STEADY_TIME)
        if self._sil.lockstep:
            period = min(self._sil.command_timeout_s, self._sil.resend_period_s) / 5.0
            self.create_timer(period, self.when_active(self._on_watchdog), clock=wall)
        else:
            self.create_timer(self._sample_time / self._sil.real_time_factor, self.when_active(self._on_tick),
                              clock=wall)
        self.get_logger().info(
            f"{'lockstep' if self._sil.lockstep else 'free-running'} plant, Ts = {self._sample_time} s, "
            f"waves {'on, seed ' + str(waves.seed) if waves.enabled else 'off'}")

    def activate(self):
        """The transform tree's static part and the state held, the loop's wall-time watch restarted."""
        if self._tf is not None:
            # odom is map from t_0
            self._tf_static.publish(static_transform_data(sample_ns(0, self._sample_time), self._frame_prefix))
        self._sample_started = time.monotonic()
        self._gone_since = None
        if self._held is None:
            self._publish_state()
        else:
            self._publish_released()

    def release(self):
        self._world = self._plant = self._measured = self._command = None

    @property
    def stamp(self):
        return sample_ns(self._k, self._sample_time)

    def _listened_to(self):
        """Whether every expected listener (sil.min_subscribers on the odometry, sil.expected_readers on each
        stream) has matched."""
        return self._odom.get_subscription_count() >= self._sil.min_subscribers and self._readers.open

    def _released(self):
        """Whether the sample held may be published, its clock published: on its own clock /clock, at once; on the
        shared clock its vehicle's (announced again at each re-send), and once the graph's /clock has reached it."""
        self._clock.publish(clock_data(self.stamp))
        if not self._shared_clock:
            return True
        self._last_sent = time.monotonic()      # announced: the watchdog announces again after sil.resend_period_s
        return self._graph_time is not None and self._graph_time >= self.stamp

    def _on_graph_clock(self, data):
        self._graph_time = later_clock(self._graph_time or 0, data)
        self._publish_released()

    def _publish_released(self):
        """On the shared clock, once /clock has reached the sample held: its report (the sample integrated and
        held), or its state (t_0, not yet published)."""
        if self._graph_time is None or self._graph_time < self.stamp or self._halted:
            return
        if self._held is not None:
            sample, stamp = self._held
            self._held = None
            self._report(sample, stamp)
        elif not self._published_once:
            self._publish_sample()

    def _publish_state(self):
        """The state of the sample held (/clock first, on its own clock), once it is released (_released)."""
        if self._released():
            self._publish_sample()

    def _publish_sample(self):
        # Serialized here, not built as message objects (auv_msgs_py.ros.wire): the plant's share of the loop.
        self._published_once = True
        self._announced = self._announced or self._listened_to()
        stamp = self.stamp
        if self._world.sensor is None:
            odometry = odometry_data(self._plant.eta, self._plant.nu, stamp)
            self._odom.publish(odometry)
        else:
            if self._measured is None or self._measured[0] != stamp:      # once per sample, not per re-send
                # What the plain loop measures: the true state after its trip through odometry's frames.
                measured = self._world.measure(*as_measured(self._plant.eta, self._plant.nu))
                self._measured = (stamp, odometry_data(*measured, stamp, *self._variances))
            odometry = self._measured[1]
            self._odom.publish(odometry)
            self._truth.publish(odometry_data(self._plant.eta, self._plant.nu, stamp))
        if self._tf is not None:
            self._tf.publish(odometry_transform_data(odometry, self._frame_prefix))
        if self._handover is not None:
            self._handover_out.publish(self._handover)
        if self._trail.add(self._k, self._plant.eta, stamp):
            self._path.publish(self._trail.data)
        self._last_sent = time.monotonic()

    def _on_liveliness(self, event):
        self._alive_writers = event.alive_count

    def _mpc_gone(self):
        """No MPC to wait for: its publisher left the graph, or DDS says no writer is alive."""
        if self._alive_writers == 0:
            return True
        return not any(info.node_name == MPC_NODE_NAME
                       for info in self.get_publishers_info_by_topic(relative(self._command_topic)))

    def _on_mission_status(self, data):
        try:
            progress = read_mission_status(data)
        except BadMessage as error:
            self._diagnostics.drop(self.topic_name(MISSION_STATUS), error, self.stamp)
            return
        if progress.complete and progress.stamp <= self.stamp and not self._halted:
            self._end(f"mission complete at t = {progress.stamp * 1e-9:.2f} s")

    def _end(self, reason):
        """The run's end: integrate no further, say so, and end the process if asked to."""
        self._halted = reason
        self._diagnostics.publish(self.stamp, OK, f"{reason}: the plant stops", self._counters())
        self.get_logger().info(f"{reason}: the plant stops")
        self._release()

    def _release(self):
        """The run's end: on the shared clock, the vehicle holds it back no more (it announces the last time); with
        sil.exit_at_end, let the process end (run_node) once every reader has acknowledged what was sent."""
        if self._shared_clock:
            self._clock.publish(clock_data(LAST_TIME_NS))
        if self._sil.exit_at_end:
            for publisher in self.publishers:
                publisher.wait_for_all_acked(Duration(seconds=ACK_TIMEOUT_S))
            self.ended = True

    def _on_command(self, data):
        if self._halted:
            return                      # the run has ended, or the plant diverged: nothing more to integrate
        try:
            stamp, command = (read_wrench(data) if self._thruster_names is None
                              else read_thrust(data, self._thruster_names))
        except BadMessage as error:
            self._diagnostics.drop(self.topic_name(self._command_topic), error, self.stamp)
            return
        if not self._sil.lockstep:
            self._command = (command, time.monotonic())
            return
        if stamp != self.stamp:
            self._stale += 1            # a re-sent or late command for another sample
            return
        if not self._loop_closed and not self._start():
            return                      # hold t_0 until every expected listener is there
        self._step(command)

    def _start(self):
        """Close the loop, if every expected listener has matched (False: hold t_0). The streams are volatile
        (auv_msgs_py.ros.qos): a state published before a reader matched never reached it, so the state held
        is published once more first, unless it was published since they all listen."""
        if not self._listened_to():
            return False
        if not self._announced:
            self._publish_state()
        self._loop_closed = True
        return True

    def _on_watchdog(self):
        now = time.monotonic()
        if self._halted:
            return
        waited = now - self._sample_started
        # A sample held for the shared clock waits for the other vehicles, not for a command.
        if self._held is None and self._loop_closed and waited >= self._sil.command_timeout_s and self._mpc_gone():
            self._gone_since = now if self._gone_since is None else self._gone_since
            if now - self._gone_since >= self._sil.command_timeout_s:
                self._gone_since = None
                self._fallback(f"no wrench for t = {self.stamp * 1e-9:.1f} s and no MPC on "
                               f"{self.topic_name(self._command_topic)} for {self._sil.command_timeout_s} s: applied "
                               "the zero wrench", "command_timeouts")
                return
        else:
            self._gone_since = None
        if now - self._last_sent >= self._sil.resend_period_s:
            if not self._loop_closed:
                waiting = self._readers.waiting_for()
                self.get_logger().info(f"waiting for the first command on {self.topic_name(self._command_topic)}"
                                       + (f" and for readers of {waiting}" if waiting else ""),
                                       throttle_duration_sec=5.0)
            self._publish_state()

    def _on_tick(self):
        if self._halted or (not self._loop_closed and not self._start()):
            return                      # ended, or holding t_0 until every expected listener is there
        if self._command and time.monotonic() - self._command[1] <= self._sil.command_timeout_s:
            self._step(self._command[0])
        else:
            self._fallback(f"no wrench within {self._sil.command_timeout_s} s: applied the zero wrench",
                           "command_timeouts")

    def _fallback(self, reason, kind):
        self._fallbacks += 1
        self._diagnostics.fault(self.stamp, kind, reason, self._counters())
        self.get_logger().error(reason, throttle_duration_sec=1.0)
        self._step(self._zero_command)

    def _counters(self):
        return {"sample": self._k, "fallbacks": self._fallbacks, "stale_commands": self._stale}

    def _step(self, command):
        """Integrate one sample under `command`: tau (FRD [N, N m]), or with thrusters each one's thrust [N]; then
        report it (on the shared clock once /clock has reached the new sample)."""
        stamp = self.stamp
        sample = self._world.step(command) if self._thruster_names is None else self._world.step(None, command)
        if sample.diverged:
            self._halted = f"plant diverged at t = {(stamp * 1e-9) + self._sample_time:.2f} s: {sample.diverged}"
            # Stamped with the last sample the plant published: the run's last state.
            self._diagnostics.fault(stamp, "plant_diverged", self._halted, self._counters())
            self.get_logger().error(self._halted)
            self._release()
            return
        self._k += 1
        self._sample_started = time.monotonic()
        if self._handover is not None:
            self._handover = handover_data(self.stamp, [(self._measurements[type(measurement)][2], measurement.stamp_ns)
                                                        for measurement in sample.measurements])
        self._published_once = False
        if self._released():
            self._report(sample, stamp)
        else:
            self._held = (sample, stamp)

    def _report(self, sample, stamp):
        """The new state (its clock published already), then what the sample (which began at `stamp`) brought and
        applied."""
        self._publish_sample()
        for measurement in sample.measurements:
            publisher, build, _ = self._measurements[type(measurement)]
            publisher.publish(build(measurement))
        if self._k >= self._last_sample:        # the plain loop's last sample: it solves no more
            self._end(f"t_max = {self.stamp * 1e-9:.2f} s reached")
        # What acted over the sample goes out after the new state: the loop waits for the state,
        # not for these (so a recorder logs them at t_k+1, when the plant reported them).
        self._applied.publish(wrench_data(sample.applied, stamp))
        if self._thrust_applied is not None:
            self._thrust_applied.publish(thrust_data(sample.thrust, self._thruster_names, stamp))
        self._disturbance.publish(wrench_data(sample.disturbance, stamp))
        if sample.current is not None:
            self._current_out.publish(current_data(sample.current, stamp))
        if self._k % max(1, round(1.0 / self._sample_time)) == 0:
            self._diagnostics.publish(self.stamp, OK, "running", self._counters())


def main(argv=None):
    return run_node(PlantNode, "plant_node: the 6-DoF plant of the vehicle file and its waves; publishes "
                    f"{ODOM}, {CLOCK}, {DISTURBANCE}, {WRENCH_APPLIED}, {PATH_FLOWN} (and, with the navigation sensors "
                    f"on, {IMU}, {DVL}, {PRESSURE}, {POSITION_FIX}; with thrusters, {THRUST_APPLIED}); subscribes "
                    f"{WRENCH_CMD} (with thrusters, {THRUST_CMD}); with sil.shared_clock it announces its sample on "
                    f"{VEHICLE_CLOCK} in place of {CLOCK} and subscribes {CLOCK}. Its topics are in its namespace "
                    "(/auv by default; -r __ns:=/auv2 moves them).",
                    SECTIONS, argv)
