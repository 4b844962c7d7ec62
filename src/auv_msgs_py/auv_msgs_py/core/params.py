"""Parameter files: one reader, one validator, one kind of error for every package.

The files in `config/` are ROS 2 parameter files (`/**: ros__parameters: ...`), so the
batch loop reads exactly what a node would get from `--params-file`. Nested mappings
are ROS's dotted parameter names (`mpc.horizon`). Every value is checked where it is
read, and a bad one raises ConfigError naming the file, the field and the value.
"""

import importlib.resources
from dataclasses import dataclass
from pathlib import Path

import yaml

from auv_msgs_py.core.schema import declared

_MISSING = object()


class ConfigError(ValueError):
    """A parameter or mission file that cannot be used; the message names the field."""


class ImplausibleParameters(ConfigError):
    """Values each within its declared range whose combination is not physical (a vehicle whose
    M = M_RB + M_A is not positive definite): refused like any bad input, and told apart so
    that a campaign can record such a draw as refused instead of stopping."""


def package_config(package):
    """The `config/` directory a package ships its parameter files in.

    After a colcon install the ament index knows the package: its `share/<package>/config`.
    Otherwise (pip, editable or not) the package's own data, through importlib.resources.
    Never the source tree: what is found is what was installed.
    """
    try:
        from ament_index_python.packages import get_package_share_directory
        share = Path(get_package_share_directory(package)) / "config"
        if share.is_dir():
            return share
    except (ImportError, LookupError, OSError, ValueError):
        pass
    return Path(str(importlib.resources.files(package))) / "config"


# libyaml's parser where PyYAML was built with it: about ten times as fast as the pure-Python one on a
# preset (a run and its nodes read the preset files several times), with the same safe constructor and
# resolver building the values, so the data is the same.
FAST_SAFE_LOADER = getattr(yaml, "CSafeLoader", yaml.SafeLoader)


def read_yaml(path, error=ConfigError):
    """Parse a YAML file, turning I/O and syntax errors into `error` (a ConfigError).

    A text libyaml refuses is parsed again by PyYAML's own parser, whose verdict and message (with
    the line it quotes) are the ones given, as they were before libyaml parsed first."""
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as exc:
        raise error(f"{path}: cannot read ({exc.strerror})") from exc
    try:
        return yaml.load(text, Loader=FAST_SAFE_LOADER)
    except yaml.YAMLError:
        pass
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise error(f"{path}: not valid YAML ({exc})") from exc


def load_parameter_file(path):
    """The `ros__parameters` of a ROS 2 parameter file, merged over all node keys."""
    data = read_yaml(path)
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: expected a ROS 2 parameter file (node: ros__parameters: ...)")
    merged = {}
    for node, body in data.items():
        if not isinstance(body, dict) or not isinstance(body.get("ros__parameters"), dict):
            raise ConfigError(f"{path}: {node}: expected a mapping with 'ros__parameters'")
        deep_merge(merged, body["ros__parameters"])
    return merged


def deep_merge(base, override):
    """Merge mapping `override` into `base` in place, recursing into sub-mappings."""
    for key, value in override.items():
        if isinstance(value, dict) and isinstance(base.get(key), dict):
            deep_merge(base[key], value)
        else:
            base[key] = value
    return base


def flatten(nested, prefix=""):
    """Nested mapping -> {dotted name: value}, the shape of ROS parameter names (lists are leaves)."""
    flat = {}
    for key, value in nested.items():
        name = f"{prefix}{key}"
        if isinstance(value, dict):
            flat.update(flatten(value, name + "."))
        else:
            flat[name] = value
    return flat


def nest(dotted, source=None):
    """{dotted name: value} -> the nested mapping; a name that is both a value and a group is
    refused (ConfigError naming it, after `source`, e.g. '--set', when given)."""
    def fail(name, problem):
        raise ConfigError(f"{source} {name}: {problem}" if source else f"{name}: {problem}")
    nested = {}
    for key, value in dotted.items():
        *branches, leaf = key.split(".")
        node = nested
        for depth, branch in enumerate(branches):
            node = node.setdefault(branch, {})
            if not isinstance(node, dict):
                fail(key, f"{'.'.join(branches[:depth + 1])} is set to a value already")
        if isinstance(node.get(leaf), dict):
            fail(key, "is a group of parameters, not one")
        node[leaf] = value
    return nested


def plain(value):
    """A parameter value as Python numbers and lists (ROS hands arrays as array.array or tuples)."""
    if isinstance(value, (list, tuple)) or type(value).__name__ == "array":
        return [plain(item) for item in value]
    return value


def typed(name, value):
    """A value as the declared kind of `name` holds it (2 -> 2.0 for a number, [1, 2] -> [1.0, 2.0] for a
    vector, and a number for a vector broadcast to its length, as Section.vector reads it), so that a
    value given in YAML and the same one over ROS are one value; anything the reader must refuse (a
    bool, a string) is left as it is."""
    value = plain(value)
    try:
        entry = declared(name)
    except KeyError:
        return value

    def number(item):
        return float(item) if isinstance(item, int) and not isinstance(item, bool) else item
    if entry.kind == "number":
        return number(value)
    if entry.kind == "vector" and isinstance(value, (int, float)) and not isinstance(value, bool):
        if entry.length is not None:
            value = [value] * (entry.length[0] if isinstance(entry.length, tuple) else entry.length)
    if entry.kind == "vector" and isinstance(value, list):
        return [number(item) for item in value]
    return value


class Section:
    """Typed, checked access to one mapping of parameters.

    `path` is the dotted parameter path of the mapping (`mpc`, or "" at the top), `source`
    the file or preset it came from, shown in front of every error. Each value read is
    checked against its declaration in `auv_msgs_py.core.schema` (type, length, range), the
    same declaration the ROS descriptors come from. `finish()` refuses keys nobody read, so
    that a misspelt parameter is an error rather than a silent default.
    """

    def __init__(self, data, path="", source=None):
        self._path, self._source = path, source
        if not isinstance(data, dict):
            raise ConfigError(self._message(path or "parameters", f"expected a mapping, got {data!r}"))
        self._data = data
        self._read = set()

    def _name(self, key):
        return f"{self._path}.{key}" if self._path else key

    def _message(self, name, problem):
        return f"{self._source}: {name}: {problem}" if self._source else f"{name}: {problem}"

    def _get(self, key, default):
        self._read.add(key)
        if key in self._data:
            return self._data[key]
        if default is _MISSING:
            raise ConfigError(self._message(self._name(key), "missing"))
        return default

    def _fail(self, key, expected, value):
        raise ConfigError(self._message(self._name(key), f"expected {expected}, got {value!r}"))

    def _declared(self, key, kind):
        entry = declared(self._name(key))
        if entry.kind != kind:
            raise TypeError(f"{self._name(key)} is declared as a {entry.kind}, read as a {kind}")
        return entry

    def peek(self, key):
        """The raw value of `key` (None if absent), to choose how to read it."""
        return self._data.get(key)

    def number(self, key, default=_MISSING):
        """A finite float within its declared range."""
        entry, value = self._declared(key, "number"), self._get(key, default)
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not entry.admits(value):
            self._fail(key, f"a number {entry.range_text()}".rstrip(), value)
        return float(value)

    def integer(self, key, default=_MISSING):
        """An int within its declared range."""
        entry, value = self._declared(key, "integer"), self._get(key, default)
        if isinstance(value, bool) or not isinstance(value, int) or not entry.admits(value):
            self._fail(key, f"an integer {entry.range_text()}".rstrip(), value)
        return value

    def flag(self, key, default=_MISSING):
        """A bool."""
        self._declared(key, "flag")
        value = self._get(key, default)
        if not isinstance(value, bool):
            self._fail(key, "true or false", value)
        return value

    def text(self, key, default=_MISSING):
        """A string (one of the declared choices, where there are any)."""
        entry, value = self._declared(key, "text"), self._get(key, default)
        if not isinstance(value, str) or (entry.choices and value not in entry.choices):
            self._fail(key, entry.range_text() if entry.choices else "a string", value)
        return value

    def vector(self, key, default=_MISSING):
        """A list of finite floats of a declared length (any length of at least one where it is None),
        each within the declared range.

        A scalar is broadcast to the (first) declared length.
        """
        entry, value = self._declared(key, "vector"), self._get(key, default)
        lengths = entry.length if isinstance(entry.length, tuple) else (entry.length,)
        if isinstance(value, (int, float)) and not isinstance(value, bool) and entry.length is not None:
            value = [value] * lengths[0]
        count = "one or more" if entry.length is None else " or ".join(map(str, lengths))
        expected = f"a list of {count} numbers {entry.range_text()}".rstrip()
        if not isinstance(value, (list, tuple)) or (len(value) not in lengths if entry.length is not None
                                                     else not value):
            self._fail(key, expected, value)
        for item in value:
            if isinstance(item, bool) or not isinstance(item, (int, float)) or not entry.admits(item):
                self._fail(key, expected, value)
        return [float(item) for item in value]

    def schedule(self, key, default=_MISSING):
        """A parameter schedule as given: its list of entries or their text (auv_msgs_py.core.tuning
        .read_schedule reads and checks it)."""
        self._declared(key, "schedule")
        return self._get(key, default)

    def refuse(self, key, problem):
        """Raise the ConfigError of a value that fails a rule beyond its declaration, naming the field."""
        raise ConfigError(self._message(self._name(key), problem))

    def section(self, key, default=_MISSING):
        """A nested mapping as a Section of its own."""
        return Section(self._get(key, default), self._name(key), self._source)

    def finish(self):
        """Refuse any key that was never read (a typo or a parameter that does not exist)."""
        unknown = sorted(set(self._data) - self._read)
        if unknown:
            raise ConfigError(self._message(self._path or "parameters",
                                            f"unknown parameter(s) {', '.join(map(str, unknown))}"))


@dataclass(frozen=True)
class SilParameters:
    """How the ROS graph runs: lockstep or free-running, and its wall-clock timeouts."""

    lockstep: bool = True
    real_time_factor: float = 1.0      # free-running only: sim seconds per wall second
    command_timeout_s: float = 0.5     # wall time the plant waits for a wrench
    resend_period_s: float = 0.1       # wall time after which the plant re-sends its state
    max_reference_age_s: float = 0.25  # free-running only: the MPC refuses older references
    min_subscribers: int = 0           # the plant holds t_0 until this many odometry subscribers
    # ((topic, readers), ...) a node's writers of a topic wait for before its first answer (node_support.ReaderGate)
    expected_readers: tuple = ()
    tuning_file: str = ""              # a tuned node keeps its live-tuned values here ("" none; auv-sil run names one)
    # "commanded": the authors' velocity overwrite (schema `sil.velocity_feedback`), plain loop only
    velocity_feedback: str = "measured"
    exit_at_end: bool = False          # the plant node ends its process at the run's end, instead of idling
    shared_clock: bool = False         # lockstep: /clock is the graph's, shared by several vehicles' plants

    @classmethod
    def from_section(cls, section: Section):
        params = cls(
            lockstep=section.flag("lockstep"),
            real_time_factor=section.number("real_time_factor"),
            command_timeout_s=section.number("command_timeout_s"),
            resend_period_s=section.number("resend_period_s"),
            max_reference_age_s=section.number("max_reference_age_s"),
            min_subscribers=section.integer("min_subscribers"),
            expected_readers=tuple(read_expected_readers(section.text("expected_readers")).items()),
            tuning_file=section.text("tuning_file"),
            velocity_feedback=section.text("velocity_feedback"),
            exit_at_end=section.flag("exit_at_end"),
            shared_clock=section.flag("shared_clock"),
        )
        section.finish()
        return params


def read_expected_readers(text):
    """`sil.expected_readers`: 'TOPIC=COUNT TOPIC=COUNT ...' as {topic: count}; ConfigError naming the parameter.

    >>> read_expected_readers("/auv/odom=5 /diagnostics=2")
    {'/auv/odom': 5, '/diagnostics': 2}
    """
    readers = {}
    for pair in text.split():
        topic, _, count = pair.partition("=")
        if not topic.startswith("/") or not count.isdigit():
            raise ConfigError(f"sil.expected_readers: expected TOPIC=COUNT pairs (an absolute topic name, a "
                              f"count of at least 0), got {pair!r}")
        readers[topic] = int(count)
    return readers


def read_timing(root: Section):
    """(sample time, input bound): the conventions the plant and the MPC must share."""
    return root.number("sample_time_s"), root.vector("input_bound")
