"""What the node shells share: diagnostics, dropping bad messages, live tuning, a main()."""

import json
import math
import os
import signal
import sys
import threading
import time

import rclpy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from rcl_interfaces.msg import SetParametersResult
from rclpy.clock import Clock, ClockType
from rclpy.exceptions import ParameterException
from rclpy.executors import ExternalShutdownException
from rclpy.experimental import EventsExecutor
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.parameter import Parameter
from rclpy.signals import SignalHandlerOptions

from auv_msgs_py.core.params import ConfigError, plain
from auv_msgs_py.ros.conversions import DROP_PREFIX, FIRST_DROP_KEY, HARDWARE_ID, PARAMETER_CHANGES_KEY, BadMessage
from auv_msgs_py.ros.lifecycle import UNCONFIGURED_ARGUMENT, bring_up, shut_down
from auv_msgs_py.ros.parameters import default_parameters, describe, flatten, optional_parameters
from auv_msgs_py.ros.qos import WRITER_QOS
from auv_msgs_py.ros.topics import DIAGNOSTICS, in_namespace
from auv_msgs_py.ros.wire import diagnostic_array_data

OK, WARN, ERROR = DiagnosticStatus.OK, DiagnosticStatus.WARN, DiagnosticStatus.ERROR


class Diagnostics:
    """Publishes this node's DiagnosticStatus on /diagnostics; counts and reports refused messages.

    Every status carries the node's cumulative drop counts (`drop TOPIC | REASON`, and the
    total per topic as `dropped TOPIC`); a drop also publishes them within DROP_REPORT_PERIOD_S
    of wall time, so that a run's faults hold them even from a node that reports once a second.
    """

    DROP_REPORT_PERIOD_S = 0.2

    def __init__(self, node):
        self._node = node
        self._name = node.get_fully_qualified_name()
        # A managed node's (auv_msgs_py.ros.lifecycle) reports only while it is active, as its other topics.
        create = getattr(node, "create_lifecycle_publisher", node.create_publisher)
        self._publisher = create(DiagnosticArray, DIAGNOSTICS, WRITER_QOS[DIAGNOSTICS])
        self.dropped = {}               # topic -> count
        self.dropped_by_reason = {}     # (topic, reason) -> count
        self._first_drop = None         # this node's time (ns) at its first drop
        self._warned = {}
        self._reported = -math.inf

    def publish(self, stamp, level, message, values=None):
        """One DiagnosticStatus of this node at `stamp` (ns), written as bytes (auv_msgs_py.ros.wire:
        the MPC reports every sample); returns the serialized DiagnosticArray published."""
        dropped = {f"dropped {topic}": count for topic, count in self.dropped.items()}
        dropped.update({f"{DROP_PREFIX}{topic} | {reason}": count
                        for (topic, reason), count in self.dropped_by_reason.items()})
        if self._first_drop is not None:
            dropped[FIRST_DROP_KEY] = self._first_drop
        data = diagnostic_array_data(stamp, [(level, self._name, message, HARDWARE_ID, {**(values or {}), **dropped})])
        self._publisher.publish(data)
        return data

    def fault(self, stamp, kind, message, values=None):
        """One fault event of `kind` (auv_sim.sil.metrics.FAULT_KINDS) at `stamp` (ns), as an ERROR;
        returns the serialized DiagnosticArray published."""
        return self.publish(stamp, ERROR, message, {"fault": kind, **(values or {})})

    def drop(self, topic, error, stamp=None):
        """A refused message: counted by topic and reason, and a WARN naming the field (once a
        second per topic and field). `stamp` is the node's sample time (ns) for the report."""
        reason = getattr(error, "reason", str(error))
        self.dropped[topic] = self.dropped.get(topic, 0) + 1
        self.dropped_by_reason[(topic, reason)] = self.dropped_by_reason.get((topic, reason), 0) + 1
        if stamp is None:
            stamp = self._node.get_clock().now().nanoseconds
        if self._first_drop is None:
            self._first_drop = stamp
        now = time.monotonic()
        key = (topic, getattr(error, "field", str(error)))
        if now - self._warned.get(key, -math.inf) >= 1.0:
            self._warned[key] = now
            self._node.get_logger().warning(
                f"dropped a message on {topic}: {error} ({self.dropped[topic]} dropped so far)")
        if now - self._reported >= self.DROP_REPORT_PERIOD_S:
            self._reported = now
            self.publish(stamp, WARN, f"dropped a message on {topic}: {reason}")


class LiveTuning:
    """A node's Tuning (auv_msgs_py.core.tuning) on the ROS parameter services.

    A set request (`ros2 param set`, `set_parameters_atomically`, Foxglove's Parameters panel,
    `auv-sil param set`) of the node's dynamic parameters is checked whole by the Tuning's reader:
    refused with its reason in the SetParametersResult (nothing changes), else staged. rclpy refuses
    the read-only ones itself, saying so, and checks type and scalar range before this;
    `use_sim_time` is refused here (the graph's time is the plant's /clock). The node calls
    `take(stamp)` at the start of each sample it acts on. What changed is reported on /diagnostics
    at that stamp (PARAMETER_CHANGES_KEY), so that the run's record says at which sample, and a
    scheduled change is set on the node's parameters too (so that `ros2 param get`, Foxglove and
    /parameter_events show it). With `tuning_file` (sil.tuning_file: `auv-sil run --processes` names
    one per node) the Tuning's record is written there at each change, and a node started with the
    file present (a respawned one) flies on with its predecessor's values from its first sample,
    the schedule's entries already taken left out; the run's record keeps each value once
    (auv_sim.recording.run_assembler).

    Parameters
    ----------
    node : rclpy.node.Node
        The node whose parameters are tuned (they are declared already).
    tuning : Tuning
        Its values, reader and schedule.
    diagnostics : Diagnostics
        Where the changes taken are reported.
    tuning_file : str, optional
        Where the node keeps its Tuning's record; "" none.

    A managed node's cleanup calls `release()`: its parameters stay declared, and a set of them is then
    checked by the next configure's readers.

    Raises
    ------
    ConfigError
        For a tuning file that cannot be read, or whose values the node's reader refuses.
    """

    def __init__(self, node, tuning, diagnostics, tuning_file=""):
        self._node, self._tuning, self._diagnostics = node, tuning, diagnostics
        self._file = tuning_file
        self._mirroring = False         # setting the node's parameters to what the schedule took
        if tuning_file and os.path.exists(tuning_file):
            try:
                with open(tuning_file) as stream:
                    tuning.resume(json.load(stream))
            except (OSError, ValueError) as exc:    # ConfigError is a ValueError: named with the file
                raise ConfigError(f"sil.tuning_file: {tuning_file}: {exc}") from None
            node.get_logger().info(f"flies on with the values of {tuning_file}")
        node.add_on_set_parameters_callback(self._on_set_parameters)

    def release(self):
        """Stop checking the node's parameter sets (its cleanup)."""
        self._node.remove_on_set_parameters_callback(self._on_set_parameters)

    def _on_set_parameters(self, parameters):
        if self._mirroring:
            return SetParametersResult(successful=True)
        if any(parameter.name == "use_sim_time" for parameter in parameters):
            return SetParametersResult(successful=False, reason="use_sim_time: read-only while the run flies "
                                       "(the graph's time is the plant's /clock)")
        changes = {parameter.name: parameter.value for parameter in parameters if parameter.name in self._tuning.values}
        if changes:
            try:
                self._tuning.stage(changes)
            except ConfigError as exc:
                return SetParametersResult(successful=False, reason=str(exc))
        return SetParametersResult(successful=True)

    def take(self, stamp):
        """The Tuning's take at the sample of `stamp` [ns]: (parsed parameters or None, [ParameterChange])."""
        parsed, changes = self._tuning.take(stamp)
        if changes:
            self._keep()
            self._mirror(changes)
            names = ", ".join(change.name for change in changes)
            self._node.get_logger().info(f"t = {stamp / 1e9:.1f} s: parameters changed: {names}")
            self._diagnostics.publish(stamp, OK, f"parameters changed: {names}", {
                PARAMETER_CHANGES_KEY: json.dumps([change.as_dict() for change in changes])})
        return parsed, changes

    def _keep(self):
        """The Tuning's record into the tuning file, whole or not at all (a rename)."""
        if self._file:
            partial = f"{self._file}.partial"
            with open(partial, "w") as stream:
                json.dump(self._tuning.record(), stream)
            os.replace(partial, self._file)

    def _mirror(self, changes):
        """The node's parameters set to the values taken that they do not hold yet (the schedule's)."""
        pending = [Parameter(change.name, value=change.new) for change in changes
                   if plain(self._node.get_parameter(change.name).value) != change.new]
        if pending:
            self._mirroring = True
            try:
                self._node.set_parameters_atomically(pending)
            finally:
                self._mirroring = False


class ReaderGate:
    """Whether a node may answer its first sample: each of its writers of a topic that `expected` counts
    readers on ({topic: readers}: `sil.expected_readers`, as `auv-sil run` counts the other nodes', the
    monitor's and the recorder's) has matched at least that many readers. The graph's streams are volatile
    (auv_msgs_py.ros.qos): what a writer publishes before a reader has matched it never reaches that reader,
    so the plant closes the loop, and guidance and the MPC answer, only once their listeners listen. Open
    once, it stays open: a reader that goes later (a killed node) is not waited for; a node that is
    respawned makes a gate of its own. With nothing expected it is open from the start (a node of a
    user's, `ros2 run`)."""

    def __init__(self, node, expected):
        # Counted on the default namespace's names (auv_msgs_py.ros.topics), waited for in the node's.
        self._node = node
        self._expected = {in_namespace(topic, node.get_namespace()): count for topic, count in dict(expected).items()}
        self._open = not any(self._expected.values())

    @property
    def open(self):
        if not self._open:
            self._open = all(publisher.get_subscription_count() >= self._expected[publisher.topic_name]
                             for publisher in self._node.publishers if publisher.topic_name in self._expected)
        return self._open

    def waiting_for(self):
        """'TOPIC (matched/expected)' of each writer still short of its readers, for the node's log."""
        return ", ".join(f"{p.topic_name} ({p.get_subscription_count()}/{self._expected[p.topic_name]})"
                         for p in self._node.publishers if p.topic_name in self._expected
                         and p.get_subscription_count() < self._expected[p.topic_name])


class StampGate:
    """Which odometry stamps a node may act on: never one from the future (beyond its sim clock
    by more than FUTURE_TOLERANCE_NS: one such message once ended a mission, "t_max reached"),
    never one older than the newest it acted on (it would rewind the guidance's waypoint
    switching); the newest again is a re-send. Before the first /clock (a respawned node) a
    later stamp is waited out, not counted: the plant re-sends its state. Also watches for a second publisher on
    the topic: each new one is a `foreign_publishers` fault.
    """

    FUTURE_TOLERANCE_NS = 1_000_000_000     # /clock and odometry come by different readers
    WATCH_PERIOD_S = 0.5                     # wall time between looks at the topic's publishers

    def __init__(self, node, diagnostics, topic):
        self._node, self._diagnostics, self._topic = node, diagnostics, topic
        self.latest = None              # the newest stamp acted on
        self._publishers_seen = 1
        watch = getattr(node, "when_active", lambda callback: callback)(self._watch_publishers)  # a managed node's
        node.create_timer(self.WATCH_PERIOD_S, watch, clock=Clock(clock_type=ClockType.STEADY_TIME))

    def admit(self, stamp):
        """True to act on `stamp` [ns]; a refused one is counted as a drop (BadMessage reasons). A
        stamp before 0 is in the past of every run: sim time starts at 0."""
        now = self._node.get_clock().now().nanoseconds
        if stamp > now + self.FUTURE_TOLERANCE_NS:
            if now == 0:
                return False            # no /clock yet (a respawned node): wait for the plant's re-send
            self._diagnostics.drop(self._topic, BadMessage(
                "header.stamp", f"{stamp * 1e-9:.3f} s is in the future (sim time {now * 1e-9:.3f} s)",
                "in the future"), now)
            return False
        if stamp < 0 or (self.latest is not None and stamp < self.latest):     # sim time starts at 0
            why = ("before the run's start" if stamp < 0 else
                   f"older than {self.latest * 1e-9:.3f} s, already acted on")
            self._diagnostics.drop(self._topic, BadMessage("header.stamp", f"{stamp * 1e-9:.3f} s is {why}",
                                                           "in the past"), now)
            return False
        self.latest = stamp
        return True

    def _watch_publishers(self):
        count = self._node.count_publishers(self._topic)
        now = self._node.get_clock().now().nanoseconds
        if count > self._publishers_seen:
            self._publishers_seen = count
            self._diagnostics.fault(now, "foreign_publishers", f"{count} publishers on {self._topic}",
                                    {"detail": f"{self._topic} #{count}"})


def print_parameters(title, sections):
    """`--help`: the node's parameters, their defaults and descriptions."""
    print(title)
    print(f"\n{UNCONFIGURED_ARGUMENT}: leave the node unconfigured, for a lifecycle manager to configure and activate "
          "(ros2 lifecycle set NODE configure, then activate); without it the node configures and activates itself")
    print("\nParameters (ROS, read-only; set with --ros-args -p NAME:=VALUE or --params-file FILE):")
    for name, value in flatten(default_parameters()).items():
        if name.split(".")[0] in sections:
            print(f"  {name} = {value!r}\n      {describe(name)}")
    for name in optional_parameters(sections):     # a vehicle file's description: declared, not set
        print(f"  {name} (not set)\n      {describe(name)}")


class StopRequest:
    """SIGINT, SIGTERM and SIGHUP as a flag that the spin loop reads, so an executable always
    ends in order (bags finalized, nodes destroyed, one shutdown) wherever the signal lands.
    `signal` is the first signal received (its number), for the exit status 128 + signal."""

    def __init__(self, signals=(signal.SIGINT, signal.SIGTERM, signal.SIGHUP)):
        self.requested = False
        self.signal = None
        # Only the main thread may handle signals; elsewhere (a test's worker) nothing is installed.
        in_main = threading.current_thread() is threading.main_thread()
        self._previous = {sig: signal.signal(sig, self._request) for sig in signals} if in_main else {}

    def _request(self, signum, _frame):
        self.requested = True
        if self.signal is None:
            self.signal = signum

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        """Give the signals back to whoever handled them before."""
        for sig, handler in self._previous.items():
            signal.signal(sig, handler)
        return False


def spin_until(node, stop, done=lambda: False, timeout=None):
    """Spin `node` until a stop request, done() or `timeout` seconds; True if done() came true.

    On rclpy's C++ events executor, as the launcher's graph: a node process then spends about
    a third less CPU per sample than on SingleThreadedExecutor (docs/benchmarks.md). Its
    timers here all run on the steady clock, which it supports; a stop request (a Python signal
    handler's flag) is seen when spin_once returns, within its 0.5 s timeout.
    """
    deadline = None if timeout is None else time.monotonic() + timeout
    executor = EventsExecutor(context=node.context)     # one executor for the whole loop
    executor.add_node(node)
    try:
        while not stop.requested and not done():
            if deadline is not None and time.monotonic() > deadline:
                return False
            executor.spin_once(timeout_sec=0.5)
        return done()
    finally:
        executor.remove_node(node)
        executor.shutdown()


def run_node(node_class, title, sections, argv=None):
    """Entry point of a node executable: --help, clear errors on bad input, clean shutdown.

    The node (a managed node, auv_msgs_py.ros.lifecycle) is configured and activated, unless the
    arguments hold UNCONFIGURED_ARGUMENT: then it waits unconfigured for a lifecycle manager. Its end is
    its shutdown transition (from whatever state it is in), then the node's destruction.

    Exit status 0 on a normal stop (SIGINT, SIGTERM, the context shut down from outside:
    ExternalShutdownException, as in ros2/examples; or the node's `ended`, once it has done its work:
    the plant at the run's end with sil.exit_at_end), 2 on bad input: unparsable ROS arguments
    (a missing --params-file among them) or a parameter out of its declared range, named with
    its value and range, never a traceback.
    """
    argv = sys.argv if argv is None else argv
    program = title.split(":")[0]
    try:
        arguments = rclpy.utilities.remove_ros_args(argv)
    except (_rclpy.RCLInvalidROSArgsError, _rclpy.UnknownROSArgsError, _rclpy.RCLError) as exc:
        print(f"{program}: error: bad ROS arguments: {exc}", file=sys.stderr)
        return 2
    if any(arg in ("-h", "--help") for arg in arguments[1:]):
        print_parameters(title, sections)
        return 0
    unconfigured = UNCONFIGURED_ARGUMENT in arguments[1:]
    stop = StopRequest()
    try:
        rclpy.init(args=argv, signal_handler_options=SignalHandlerOptions.NO)
    except (_rclpy.RCLInvalidROSArgsError, _rclpy.UnknownROSArgsError, _rclpy.RCLError) as exc:
        print(f"{program}: error: cannot start: {exc}", file=sys.stderr)
        return 2
    node = None
    try:
        node = node_class()
        if not unconfigured:
            bring_up(node)
        spin_until(node, stop, done=lambda: getattr(node, "ended", False))     # a node that ended its work
    except (ConfigError, ParameterException) as exc:
        print(f"{program}: error: {exc}", file=sys.stderr)
        return 2
    except ExternalShutdownException:
        pass
    finally:
        if node is not None:
            if node.context.ok():       # not after the context was shut down from outside
                shut_down(node)
            node.destroy_node()
        rclpy.try_shutdown()
    return 0
