"""rosbag2-compatible bags: a directory with metadata.yaml and one MCAP file.

The MCAP file uses the `ros2` profile: one schema per message type, encoding `ros2msg`,
holding the complete definition (the type's .msg text, then every type it uses, each
after a line of 80 '=' and `MSG: <type>`), read from the installed interface packages (tf2_msgs,
which PyPI does not have, from its .msg text and type hash held here: NOT_ON_PYPI);
messages are CDR as they came off the wire, in zstd-compressed chunks. The file is
written unbuffered, so every finished chunk is on disk even if the writer is killed;
read_messages() reads such a file up to its last complete chunk, and recover() rewrites it
into a complete one. metadata.yaml is valid from the start (topics, types and QoS as soon as
a topic is added; counts rewritten every METADATA_PERIOD_S), so a killed writer's bag still
lists its topics; at the end the MCAP file also carries rosbag2's own Metadata record
(name `rosbag2`, key `serialized_metadata`), as rosbag2_storage_mcap (Jazzy) writes it: the same
BagMetadata fields, but at the top level of the document, where metadata.yaml has them under
`rosbag2_bagfile_information` (rosbag2 reads the record back with `node["version"]` at the top).
Bags written before that change carry the record wrapped as metadata.yaml is; nothing here reads
the record (metadata.yaml and the file's own records are what the readers use), so they read alike.
"""

import json
import os
import re
import struct
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import yaml
from mcap.exceptions import McapError
from mcap.records import Channel, Message, Schema
from mcap.stream_reader import StreamReader
from mcap.writer import CompressionType, Writer

from auv_msgs_py.ros.topics import TF_MESSAGE_TYPE, VEHICLE_NAMESPACE

ROS_DISTRO = "jazzy"
METADATA_VERSION = 9        # rosbag2's metadata format in Jazzy
DELIMITER = "=" * 80 + "\n"
METADATA_PERIOD_S = 1.0     # wall time between rewrites of metadata.yaml while recording
ROSBAG2_METADATA = "rosbag2"  # the MCAP Metadata record rosbag2_storage_mcap writes, and its key
SERIALIZED_METADATA_KEY = "serialized_metadata"
NAMESPACE_KEY = "namespace"     # custom_data: the recorded vehicle's namespace, where it is not the default one
VEHICLES_KEY = "vehicles"       # custom_data of a bag of several vehicles: their namespaces (fleet_data)
VEHICLE_KEY_PREFIX = "vehicle "  # custom_data of a bag of several vehicles: "vehicle /auv2", that one's own
BAGFILE_INFORMATION = "rosbag2_bagfile_information"     # metadata.yaml's one top-level key
PRIMITIVES = {"bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16",
              "int32", "uint32", "int64", "uint64", "string", "wstring"}
FIELD_TYPE = re.compile(r"(?:^|\n)\s*([a-zA-Z0-9_/]+)(?:\[[^\]]*\])?\s+")
# Interfaces the recorder writes whose package is not on PyPI: their .msg file's text and RIHS01 type hash as
# the package (Jazzy's) installs them, used where the package is not installed. The hash is the
# one rosidl computes from the type's description and those of the geometry_msgs types it uses (tested).
NOT_ON_PYPI = {
    TF_MESSAGE_TYPE: ("geometry_msgs/TransformStamped[] transforms\n",
                      "RIHS01_e369d0f05a23ae52508854b66f6aa0437f3449d652e8cbf22d5abe85d020f087"),
}


def namespace_data(namespace):
    """custom_data naming the recorded vehicle's namespace: nothing for the default one (auv_msgs_py.ros.topics),
    so that a bag of the default vehicle reads as every bag before namespaces did."""
    return {} if namespace == VEHICLE_NAMESPACE else {NAMESPACE_KEY: namespace}


def bag_namespace(custom_data):
    """The namespace of the vehicle a bag recorded (namespace_data's)."""
    return custom_data.get(NAMESPACE_KEY, VEHICLE_NAMESPACE)


def fleet_data(vehicles):
    """custom_data of a bag of several vehicles: `vehicles` {namespace: that vehicle's own custom data (what a bag of
    it alone would hold)}, kept under VEHICLES_KEY (their namespaces, in order) and one key each."""
    return {VEHICLES_KEY: json.dumps(list(vehicles)),
            **{VEHICLE_KEY_PREFIX + namespace: json.dumps(data) for namespace, data in vehicles.items()}}


def bag_vehicles(custom_data):
    """The namespaces of the vehicles a bag of several recorded, in order; empty for a bag of one."""
    return json.loads(custom_data[VEHICLES_KEY]) if VEHICLES_KEY in custom_data else []


def vehicle_custom_data(custom_data, namespace):
    """What a bag of several vehicles holds of the one in `namespace`, as a bag of it alone would hold it (the run's
    environment and the namespace included)."""
    own = json.loads(custom_data[VEHICLE_KEY_PREFIX + namespace])
    return {**own, NAMESPACE_KEY: namespace,
            **({"environment": custom_data["environment"]} if "environment" in custom_data else {})}


class BagError(OSError):
    """A bag that cannot be written or read; the message names the path."""


def share_directory(package):
    """Where an interface package's share/ is: ament's index, else the Python prefix (PyPI wheels)."""
    for prefix in [*filter(None, os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep)), sys.prefix]:
        candidate = Path(prefix) / "share" / package
        if candidate.is_dir():
            return candidate
    raise BagError(f"interface package {package} is not installed (no share/{package})")


def _interface_file(type_name, extension):
    package, *middle, name = type_name.split("/")
    return share_directory(package) / (middle[0] if middle else "msg") / f"{name}{extension}"


def _not_installed(type_name):
    """Whether a type's interface package is missing and its definition is one of NOT_ON_PYPI's."""
    if type_name not in NOT_ON_PYPI:
        return False
    try:
        share_directory(type_name.split("/")[0])
    except BagError:
        return True
    return False


def _msg_text(type_name):
    """A type's .msg file text: 'pkg/Type' or 'pkg/msg/Type'."""
    package, *_, name = type_name.split("/")
    if _not_installed(f"{package}/msg/{name}"):
        return NOT_ON_PYPI[f"{package}/msg/{name}"][0]
    return _interface_file(type_name, ".msg").read_text()


def message_definition(type_name):
    """The complete ros2msg definition of a type such as 'nav_msgs/msg/Odometry'."""
    seen = set()

    def expand(name):
        text = _msg_text(name)
        package = name.split("/")[0]
        used = set()
        for match in FIELD_TYPE.finditer(text):
            field_type = match.group(1)
            if field_type not in PRIMITIVES:
                used.add(field_type if "/" in field_type else f"{package}/{field_type}")
        for dependency in sorted(used):
            if dependency not in seen:
                seen.add(dependency)
                text += "\n" + DELIMITER + f"MSG: {dependency}\n" + expand(dependency)
        return text

    return expand(type_name)


def type_hash(type_name):
    """The type's RIHS01 hash, as the interface package generated it."""
    if _not_installed(type_name):
        return NOT_ON_PYPI[type_name][1]
    description = json.loads(_interface_file(type_name, ".json").read_text())
    return next(entry["hash_string"] for entry in description["type_hashes"] if entry["type_name"] == type_name)


# RMW_DURATION_INFINITE: rmw's "no deadline, no lifespan, no lease", INT64_MAX ns.
INFINITE_NS = 0x7FFF_FFFF_FFFF_FFFF


def rmw_time(nanoseconds):
    """A duration [ns] as rosbag2 (Jazzy, rosbag2_storage/qos.cpp) writes an rmw_time_t: {sec, nsec};
    RMW_DURATION_INFINITE is {sec: 9223372036, nsec: 854775807}, a 1 s lease {sec: 1, nsec: 0}."""
    sec, nsec = divmod(int(nanoseconds), 1_000_000_000)
    return {"sec": sec, "nsec": nsec}


def offered_profile(reliability, durability, liveliness="automatic", liveliness_lease_ns=INFINITE_NS,
                    deadline_ns=INFINITE_NS, lifespan_ns=INFINITE_NS, history="unknown", depth=0,
                    avoid_ros_namespace_conventions=False):
    """One publisher's offered QoS as rosbag2 (Jazzy, metadata version 9) writes it: each policy as rmw's
    string (`reliable`, `best_effort`, `transient_local`, `volatile`, `automatic`, ...), the durations as
    rmw_time. Discovery does not carry a writer's history, so an offered profile's is `unknown`, depth 0."""
    return {"history": history, "depth": depth, "reliability": reliability, "durability": durability,
            "deadline": rmw_time(deadline_ns), "lifespan": rmw_time(lifespan_ns), "liveliness": liveliness,
            "liveliness_lease_duration": rmw_time(liveliness_lease_ns),
            "avoid_ros_namespace_conventions": avoid_ros_namespace_conventions}


def offered_durability(profiles):
    """What a player offers a topic recorded with these profiles, as rosbag2's player chooses it:
    transient-local if every publisher offered it, else volatile."""
    profiles = list(profiles)
    return "transient_local" if profiles and all(p.get("durability") == "transient_local" for p in profiles) \
        else "volatile"


class _WriteThrough:
    """An output the MCAP writer writes straight to the OS (it would buffer a raw file
    itself): every finished chunk is on disk the moment it is written."""

    def __init__(self, path):
        self._file = open(path, "wb", buffering=0)
        self._position = 0

    def write(self, data):
        view = memoryview(data)
        while view:
            view = view[self._file.write(view):]
        self._position += len(data)
        return len(data)

    def tell(self):
        return self._position

    def flush(self):
        pass

    def close(self):
        self._file.close()


@dataclass
class _Topic:
    name: str
    type_name: str
    offered: list           # offered_qos_profiles: one offered_profile per publisher
    channel_id: int
    count: int = 0


@dataclass
class BagWriter:
    """Writes one rosbag2 bag directory: `<directory>/<name>_0.mcap` and metadata.yaml."""

    directory: Path
    chunk_size: int = 256 * 1024
    custom_data: dict = field(default_factory=dict)

    def __post_init__(self):
        self.directory = Path(self.directory)
        if self.directory.exists() and any(self.directory.iterdir()):
            raise BagError(f"{self.directory}: a bag (or something else) is already there")
        try:
            self.directory.mkdir(parents=True, exist_ok=True)
            self.path = self.directory / f"{self.directory.name}_0.mcap"
            self._stream = _WriteThrough(self.path)
        except OSError as exc:
            raise BagError(f"{self.directory}: cannot write a bag there ({exc.strerror})") from exc
        self._writer = Writer(self._stream, chunk_size=self.chunk_size, compression=CompressionType.ZSTD)
        self._writer.start(profile="ros2", library="auv-sil")
        self._schemas, self._topics = {}, {}
        self._first = self._last = None
        self.closed = False
        self.write_metadata()        # a readable bag directory from the first moment

    def list_topic(self, name, type_name):
        """A topic listed in metadata.yaml from now on (a killed writer's bag still lists it), its QoS and its
        MCAP channel to come with add_topic, before its first message."""
        if name not in self._topics:
            self._topics[name] = _Topic(name, type_name, [], None)
            self.write_metadata()

    def add_topic(self, name, type_name, offered):
        """A topic and the QoS its publishers offered (a list of offered_profile, one per publisher, as
        rosbag2 records them), before its first message: its MCAP channel, which holds them for good."""
        if name in self._topics and self._topics[name].channel_id is not None:
            return
        if type_name not in self._schemas:
            self._schemas[type_name] = self._writer.register_schema(
                name=type_name, encoding="ros2msg", data=message_definition(type_name).encode())
        channel = self._writer.register_channel(
            topic=name, message_encoding="cdr", schema_id=self._schemas[type_name],
            metadata={"offered_qos_profiles": yaml.safe_dump(list(offered), sort_keys=False),
                      "topic_type_hash": type_hash(type_name)})
        self._topics[name] = _Topic(name, type_name, [dict(p) for p in offered], channel)
        self.write_metadata()        # the topic, its type and QoS listed before its first message

    def has_channel(self, name):
        """Whether add_topic has given the topic its channel (and QoS)."""
        return name in self._topics and self._topics[name].channel_id is not None

    def write(self, topic, data, log_time):
        """One serialized (CDR) message at `log_time` (ns)."""
        entry = self._topics[topic]
        self._writer.add_message(entry.channel_id, log_time=log_time, data=bytes(data),
                                 publish_time=log_time, sequence=entry.count)
        entry.count += 1
        self._first = log_time if self._first is None else min(self._first, log_time)
        self._last = log_time if self._last is None else max(self._last, log_time)
        if time.monotonic() - self._metadata_written >= METADATA_PERIOD_S:
            self.write_metadata()

    def count(self, topic):
        """Messages written on one topic so far."""
        return self._topics[topic].count if topic in self._topics else 0

    @property
    def message_count(self):
        return sum(topic.count for topic in self._topics.values())

    def close(self):
        """Finish the MCAP file (summary, footer) and write the final metadata.yaml."""
        if self.closed:
            return
        self.closed = True
        try:
            record = serialized_metadata(self._metadata())     # rosbag2's form: not metadata.yaml's wrapping
            self._writer.add_metadata(ROSBAG2_METADATA, {SERIALIZED_METADATA_KEY: record})
            self._writer.finish()
        finally:
            self._stream.close()
            self.write_metadata()

    def _metadata(self):
        topics = [(t.name, t.type_name, t.offered, t.count) for t in self._topics.values()]
        return bag_metadata(self.path.name, topics, self._first, self._last, self.custom_data)

    def write_metadata(self):
        write_metadata_file(self.directory, self._metadata())
        self._metadata_written = time.monotonic()


def bag_metadata(file_name, topics, first, last, custom_data):
    """rosbag2's BagMetadata of a one-file bag, as the mapping its YAML encoding makes (Jazzy's
    rosbag2_storage/yaml.hpp, version 9: fields in its order, offered_qos_profiles a list of
    mappings): topics as (name, type, offered profiles, count); times in ns."""
    start = first or 0
    duration = (last - first) if first is not None else 0
    total = sum(count for *_, count in topics)
    entries = [{"topic_metadata": {"name": name, "type": type_name, "serialization_format": "cdr",
                                   "offered_qos_profiles": [dict(p) for p in offered],
                                   "type_description_hash": type_hash(type_name)},
                "message_count": count} for name, type_name, offered, count in topics]
    info = {"version": METADATA_VERSION, "storage_identifier": "mcap",
            "duration": {"nanoseconds": duration}, "starting_time": {"nanoseconds_since_epoch": start},
            "message_count": total, "topics_with_message_count": entries,
            "compression_format": "", "compression_mode": "",
            "relative_file_paths": [file_name],
            "files": [{"path": file_name, "starting_time": {"nanoseconds_since_epoch": start},
                       "duration": {"nanoseconds": duration}, "message_count": total}],
            "custom_data": {k: str(v) for k, v in custom_data.items()}, "ros_distro": ROS_DISTRO}
    return info


def metadata_yaml(info):
    """metadata.yaml's text: the BagMetadata under `rosbag2_bagfile_information`, as rosbag2's
    MetadataIo writes the file."""
    return yaml.safe_dump({BAGFILE_INFORMATION: info}, sort_keys=False)


def write_metadata_file(directory, info):
    """Write `directory`/metadata.yaml whole or not at all: the text goes to a file beside it, which then
    replaces it (os.replace, atomic on POSIX), so that a reader while recording (`ros2 bag info`, a test
    watching the counts) never reads a half-written file."""
    final = Path(directory) / "metadata.yaml"
    partial = final.with_name(".metadata.yaml.partial")
    partial.write_text(metadata_yaml(info))
    os.replace(partial, final)


def serialized_metadata(info):
    """The `serialized_metadata` of the MCAP `rosbag2` record: the BagMetadata's fields at the top
    level, as rosbag2_storage_mcap's update_metadata writes them (no wrapping key)."""
    return yaml.safe_dump(info, sort_keys=False)


def recover(directory):
    """Rewrite a bag whose writer was killed into a complete one; (messages kept, was it complete).

    What `mcap recover` and `ros2 bag reindex` do: every message of the file's complete chunks
    (and the schemas and channels with their QoS metadata) is written again into a new MCAP
    file with its summary, footer and the rosbag2 Metadata record, which then replaces the old
    one; metadata.yaml is rewritten with the counts, its custom_data kept.
    """
    directory = Path(directory)
    path = bag_file(directory)
    custom = (read_metadata(directory).get("custom_data") or {})
    schemas, channels, messages, complete = {}, {}, [], True
    try:
        with open(path, "rb") as stream:
            for record in StreamReader(stream).records:
                if isinstance(record, Schema):
                    schemas[record.id] = record
                elif isinstance(record, Channel):
                    channels[record.id] = record
                elif isinstance(record, Message):
                    messages.append(record)
    except (McapError, EOFError, ValueError, struct.error):
        complete = False
    except OSError as exc:
        raise BagError(f"{path}: cannot read ({exc.strerror})") from exc
    if not channels:
        raise BagError(f"{path}: no channel in the file: nothing to recover")
    temporary = path.with_name(path.name + ".recovering")
    counts = dict.fromkeys(channels, 0)
    try:
        with open(temporary, "wb") as stream:
            writer = Writer(stream, compression=CompressionType.ZSTD)
            writer.start(profile="ros2", library="auv-sil bag recover")
            schema_ids = {old: writer.register_schema(name=schema.name, encoding=schema.encoding, data=schema.data)
                          for old, schema in schemas.items()}
            channel_ids = {old: writer.register_channel(
                topic=channel.topic, message_encoding=channel.message_encoding,
                schema_id=schema_ids.get(channel.schema_id, 0), metadata=dict(channel.metadata))
                for old, channel in channels.items()}
            for message in messages:
                writer.add_message(channel_ids[message.channel_id], log_time=message.log_time, data=message.data,
                                   publish_time=message.publish_time, sequence=message.sequence)
                counts[message.channel_id] += 1
            topics = [(channel.topic, schemas[channel.schema_id].name if channel.schema_id in schemas else "",
                       _offered(channel), counts[old]) for old, channel in channels.items()]
            times = [m.log_time for m in messages]
            info = bag_metadata(path.name, topics, min(times, default=None), max(times, default=None), custom)
            writer.add_metadata(ROSBAG2_METADATA, {SERIALIZED_METADATA_KEY: serialized_metadata(info)})
            writer.finish()
        os.replace(temporary, path)
        write_metadata_file(directory, info)
    except OSError as exc:
        temporary.unlink(missing_ok=True)
        raise BagError(f"{directory}: cannot rewrite the bag ({exc.strerror or exc})") from exc
    return len(messages), complete


def _offered(channel):
    """A channel's offered_qos_profiles, as its metadata holds them ([] where they cannot be read)."""
    try:
        profiles = yaml.safe_load(channel.metadata.get("offered_qos_profiles", "")) or []
    except yaml.YAMLError:
        return []
    return [p for p in profiles if isinstance(p, dict)] if isinstance(profiles, list) else []


@dataclass(frozen=True)
class BagMessage:
    topic: str
    type_name: str
    log_time: int
    data: bytes


def read_metadata(directory):
    path = Path(directory) / "metadata.yaml"
    try:
        return yaml.safe_load(path.read_text())[BAGFILE_INFORMATION]
    except (OSError, yaml.YAMLError, KeyError, TypeError) as exc:
        raise BagError(f"{directory}: not a rosbag2 bag (no readable metadata.yaml)") from exc


def bag_file(directory):
    """The MCAP file of a bag directory (or the file itself)."""
    directory = Path(directory)
    if directory.is_file():
        return directory
    files = read_metadata(directory).get("relative_file_paths") or []
    if not files:
        raise BagError(f"{directory}: metadata.yaml lists no storage file")
    return directory / files[0]


def read_messages(path):
    """Every message of an MCAP file in file order, up to its last complete chunk.

    Returns (messages, complete): `complete` is False for a file that ends early
    (a writer that was killed); what it holds is still returned.
    """
    schemas, channels, messages = {}, {}, []
    try:
        with open(path, "rb") as stream:
            for record in StreamReader(stream).records:
                if isinstance(record, Schema):
                    schemas[record.id] = record.name
                elif isinstance(record, Channel):
                    channels[record.id] = (record.topic, schemas.get(record.schema_id, ""))
                elif isinstance(record, Message):
                    topic, type_name = channels[record.channel_id]
                    messages.append(BagMessage(topic, type_name, record.log_time, record.data))
    except (McapError, EOFError, ValueError) as exc:
        if not messages and not channels:
            raise BagError(f"{path}: not an MCAP file ({exc})") from exc
        return messages, False
    except OSError as exc:
        raise BagError(f"{path}: cannot read ({exc.strerror})") from exc
    return messages, True
