"""Changing parameters while a run flies: which may change, when a change takes effect, what is recorded.

A running node (through the ROS parameter services: `ros2 param set`, Foxglove's Parameters
panel, `auv-sil param set`) and the plain loop (`simulation.parameter_schedule`) change their
parameters through a Tuning, so that both take a change the same way:

* a request is checked whole, by the same readers that checked the run's parameters (the
  schema's range and shape, and the cross-field rules: Nu <= N, R positive definite), and is
  refused whole with the reader's reason, changing nothing; a parameter the schema does not
  declare `dynamic` is refused as read-only;
* an accepted request is staged, and the owner takes what is staged at the start of its next
  sample (`take`), every change of the request together (as `set_parameters_atomically`);
* each change taken is a ParameterChange (sim time of the sample, node, name, old and new value),
  which the run's record lists.

A schedule entry {t_s, set} is a request made at the first sample with t_k >= t_s: in lockstep a
live change and the same change scheduled at the sample the live one took effect fly the same
trajectory. Nothing here imports rclpy.
"""

import json
import math
from dataclasses import dataclass

import yaml

from auv_msgs_py.core.params import ConfigError, nest, typed
from auv_msgs_py.core.schema import declared

SCHEDULE = "simulation.parameter_schedule"


@dataclass(frozen=True)
class ParameterChange:
    """One parameter changed on a running node or loop.

    Attributes
    ----------
    time_s : float
        Sim time of the sample from which the new value was used [s].
    node : str
        Who owns the parameter: "mpc" or "guidance", as the nodes are named.
    name : str
        The dotted parameter name.
    old, new : object
        The values before and after (numbers, lists of numbers, flags, text).

    Examples
    --------
    >>> ParameterChange(12.5, "mpc", "mpc.horizon", 10, 20).as_dict()
    {'time_s': 12.5, 'node': 'mpc', 'name': 'mpc.horizon', 'old': 10, 'new': 20}
    """

    time_s: float
    node: str
    name: str
    old: object
    new: object

    def as_dict(self):
        """The change as the run's outcome lists it (JSON-ready)."""
        return {"time_s": self.time_s, "node": self.node, "name": self.name, "old": self.old, "new": self.new}


@dataclass(frozen=True)
class ScheduledChange:
    """One entry of `simulation.parameter_schedule`: `values` set at the first sample with t_k >= `time_s`.

    Attributes
    ----------
    time_s : float
        Sim time [s], >= 0.
    values : dict
        Dotted parameter name -> value, every name declared dynamic.

    Examples
    --------
    >>> ScheduledChange(0.3, {"mpc.horizon": 20}).time_ns      # 0.3 * 1e9 is 299999999.99999994
    300000000
    """

    time_s: float
    values: dict

    @property
    def time_ns(self):
        """`time_s` in integer nanoseconds, the stamps' unit (auv_msgs_py.ros.conversions.sample_ns)."""
        return int(round(self.time_s * 1e9))


def refuse_unless_dynamic(name, source=None):
    """ConfigError naming `name` (after `source`) unless the schema declares it dynamic.

    Examples
    --------
    >>> refuse_unless_dynamic("mpc.q")                          # dynamic: nothing happens
    >>> refuse_unless_dynamic("mpc.solver", "--set")
    Traceback (most recent call last):
    ...
    auv_msgs_py.core.params.ConfigError: --set: mpc.solver: read-only while the run flies (...)
    """
    prefix = f"{source}: " if source else ""
    try:
        entry = declared(name)
    except KeyError:
        raise ConfigError(f"{prefix}{name}: not a parameter (auv_msgs_py.core.schema declares no such name)") \
            from None
    if not entry.dynamic:
        raise ConfigError(f"{prefix}{name}: read-only while the run flies (the schema's dynamic parameters are "
                          "the MPC's weights, bound, horizons and tolerances, the PID's gains, the observer's "
                          "bandwidth and the LOS radii and gains)")


def read_schedule(value, source=SCHEDULE):
    """The entries of a parameter schedule, in time order (entries at one time in the order given).

    Parameters
    ----------
    value : list or str
        The list of {t_s, set} mappings, or its JSON/YAML text (as a node's string parameter holds
        it; empty text: no entries).
    source : str
        What the error messages name first.

    Returns
    -------
    tuple of ScheduledChange

    Raises
    ------
    ConfigError
        For text that does not parse, an entry that is not {t_s: number >= 0, set: {name: value}}, or a
        name that is not declared dynamic. The values themselves are checked by their owners' readers
        (Tuning.check_schedule), as a live change's are.

    Examples
    --------
    >>> text = '[{"t_s": 30, "set": {"mpc.r": 18}}, {"t_s": 10, "set": {"guidance.circle_of_acceptance_m": 1}}]'
    >>> [(entry.time_s, entry.values) for entry in read_schedule(text)]    # in time order, typed
    [(10.0, {'guidance.circle_of_acceptance_m': 1.0}), (30.0, {'mpc.r': [18.0, 18.0, 18.0, 18.0, 18.0, 18.0]})]
    """
    if isinstance(value, str):
        try:
            value = yaml.safe_load(value) if value.strip() else []
        except yaml.YAMLError as exc:
            raise ConfigError(f"{source}: not valid YAML or JSON ({exc})") from None
    if not isinstance(value, list):
        raise ConfigError(f"{source}: expected a list of {{t_s: s, set: {{name: value}}}}, got {value!r}")
    entries = []
    for index, item in enumerate(value):
        where = f"{source}[{index}]"
        if not isinstance(item, dict) or set(item) != {"t_s", "set"}:
            raise ConfigError(f"{where}: expected {{t_s: s, set: {{name: value}}}}, got {item!r}")
        time_s = item["t_s"]
        if isinstance(time_s, bool) or not isinstance(time_s, (int, float)) or not (
                math.isfinite(time_s) and time_s >= 0.0):
            raise ConfigError(f"{where}.t_s: expected a sim time >= 0 s, got {time_s!r}")
        changes = item["set"]
        if not isinstance(changes, dict) or not changes:
            raise ConfigError(f"{where}.set: expected a mapping of dotted parameter names to values, got {changes!r}")
        for name in changes:
            refuse_unless_dynamic(str(name), where + ".set")
        entries.append(ScheduledChange(float(time_s), {str(name): typed(str(name), v) for name, v in changes.items()}))
    return tuple(sorted(entries, key=lambda entry: entry.time_s))


def schedule_text(value):
    """A schedule as the JSON text a node's string parameter carries ('' for none).

    Examples
    --------
    >>> schedule_text([{"t_s": 5, "set": {"mpc.horizon": 20}}]), schedule_text("")
    ('[{"t_s": 5.0, "set": {"mpc.horizon": 20}}]', '')
    """
    entries = read_schedule(value)
    return json.dumps([{"t_s": entry.time_s, "set": entry.values} for entry in entries]) if entries else ""


class Tuning:
    """One owner's parameters while it flies: their values now, requests checked and staged, taken per sample.

    Parameters
    ----------
    node : str
        The owner's name ("mpc", "guidance"), recorded with each change.
    values : dict
        Dotted name -> value of every parameter the owner's reader reads (read-only ones included:
        the reader needs them).
    read : callable
        read(nested mapping) -> the owner's parsed parameters; raises ConfigError for values it refuses.
    schedule : sequence of ScheduledChange, optional
        The run's schedule; the entries' names the owner does not hold are someone else's and left out.

    Examples
    --------
    >>> def read(nested):                          # the owner's reader: here, a horizon of at most 50
    ...     if nested["mpc"]["horizon"] > 50:
    ...         raise ConfigError(f"mpc.horizon: {nested['mpc']['horizon']} > 50")
    ...     return nested["mpc"]["horizon"]
    >>> tuning = Tuning("mpc", {"mpc.horizon": 10, "mpc.solver": "osqp"}, read)
    >>> tuning.stage({"mpc.horizon": 80})
    Traceback (most recent call last):
    ...
    auv_msgs_py.core.params.ConfigError: mpc.horizon: 80 > 50
    >>> tuning.stage({"mpc.horizon": 20})          # checked whole, kept for the next sample
    >>> tuning.take(1_500_000_000)                 # the sample at t = 1.5 s takes it
    (20, [ParameterChange(time_s=1.5, node='mpc', name='mpc.horizon', old=10, new=20)])
    >>> tuning.take(1_600_000_000)                 # nothing staged: nothing changes
    (None, [])
    """

    def __init__(self, node, values, read, schedule=()):
        self.node = node
        self.values = {name: typed(name, value) for name, value in values.items()}
        self._read = read
        self._staged = {}
        self.taken_ns = None            # the sample of the last change taken [ns]
        self._schedule = [(entry.time_ns, {n: v for n, v in entry.values.items() if n in self.values})
                          for entry in schedule]
        self._schedule = [(time_ns, changes) for time_ns, changes in self._schedule if changes]

    def check(self, changes):
        """The owner's parameters with `changes` (and what is staged) applied; nothing changes here.

        Raises
        ------
        ConfigError
            Naming the parameter: one this owner does not have, one that is read-only, or a value
            its reader refuses (the reader's own message).
        """
        changes = {name: typed(name, value) for name, value in changes.items()}
        for name in changes:
            if name not in self.values:
                raise ConfigError(f"{name}: not a parameter of {self.node}")
            refuse_unless_dynamic(name)
        return self._read(nest({**self.values, **self._staged, **changes}))

    def check_schedule(self, start=None):
        """Check every entry of the schedule still to come that is this owner's, in order, as it will
        be taken, from `start` (dotted name -> value; by default the values now).

        Raises
        ------
        ConfigError
            Naming the entry's time and the reader's reason.
        """
        values = dict(self.values if start is None else start)
        for time_ns, changes in self._schedule:
            values.update(changes)
            try:
                self._read(nest(values))
            except ConfigError as exc:
                raise ConfigError(f"{SCHEDULE}: the change at t_s = {time_ns * 1e-9:g} s: {exc}") from None

    def stage(self, changes):
        """Check `changes` whole (Tuning.check), and the schedule still to come after them (a live change
        the schedule's next entry would make unreadable is refused now, not mid-run), and keep them for
        the next sample."""
        changes = {name: typed(name, value) for name, value in changes.items()}
        self.check(changes)
        staged = {**self._staged, **changes}
        try:
            self.check_schedule({**self.values, **staged})
        except ConfigError as exc:
            raise ConfigError(f"{', '.join(changes)}: refused, as the schedule would then fail: {exc}") from None
        self._staged = staged

    def take(self, stamp_ns):
        """What changes at the sample of `stamp_ns` [ns]: the staged requests and the schedule's entries due.

        Returns
        -------
        parsed : object or None
            The owner's parameters from this sample on (its reader's result), None when nothing changes.
        changes : list of ParameterChange
            Each value that differs from the one before, at this sample's time.
        """
        for time_ns, changes in list(self._schedule):
            if time_ns <= stamp_ns:
                self._staged.update(changes)
                self._schedule.remove((time_ns, changes))
        changes = [ParameterChange(stamp_ns / 1e9, self.node, name, self.values[name], value)
                   for name, value in self._staged.items() if value != self.values[name]]
        self._staged = {}
        if not changes:                 # a value set to what it was: the controller flies on untouched
            return None, []
        values = {**self.values, **{change.name: change.new for change in changes}}
        parsed = self._read(nest(values))   # checked when staged and scheduled: read before it is kept
        self.values, self.taken_ns = values, stamp_ns
        return parsed, changes

    def record(self):
        """What a successor needs to fly on as this owner flies (Tuning.resume): the sample of the last
        change taken [ns] and the dynamic values since (JSON-ready)."""
        return {"node": self.node, "taken_ns": self.taken_ns,
                "values": {name: value for name, value in self.values.items() if declared(name).dynamic}}

    def resume(self, record):
        """Fly on as the owner before this one did (a respawned node): its values are staged, so that they
        are taken at this owner's first sample, and the schedule's entries it had taken are dropped.

        Parameters
        ----------
        record : dict
            A predecessor's Tuning.record.

        Raises
        ------
        ConfigError
            For a record of another owner, or values the reader refuses.
        """
        readable = isinstance(record, dict) and isinstance(record.get("values"), dict)
        if not readable or record.get("node") != self.node:
            raise ConfigError(f"expected the tuning record of {self.node}, got {record!r}")
        if record.get("taken_ns") is not None:
            self._schedule = [(time_ns, changes) for time_ns, changes in self._schedule
                              if time_ns > record["taken_ns"]]
        self.stage({name: value for name, value in record["values"].items() if name in self.values})
