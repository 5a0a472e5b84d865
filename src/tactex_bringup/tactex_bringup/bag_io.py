"""Writing and reading tactex bags: rosbag2 directories with one zstd-chunked MCAP file (no rclpy).

Bags are written with ``rosbags`` so that every topic carries a full ``ros2msg`` definition, including the
project's own interfaces, and can be read back by ``rosbags``, ``mcap_ros2`` and Foxglove alike.
"""

from contextlib import contextmanager
import json
import os
import re
import struct
import sys
from pathlib import Path

import yaml
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rosbags.rosbag2 import CompressionFormat, CompressionMode, Reader, StoragePlugin, Writer
from rosbags.rosbag2.errors import ReaderError
from rosbags.rosbag2.metadata import parse_qos
from rosbags.serde import SerdeError
from rosbags.typesys import Stores, get_types_from_msg, get_typestore
from rosbags.typesys.base import TypesysError

try:  # the zstd module rosbags decompresses chunks with
    from compression.zstd import ZstdError
except ImportError:
    from backports.zstd import ZstdError

# What reading damaged bytes raises in rosbags, its decompressors (lz4: RuntimeError) and the CDR decoder: garbage
# lengths and offsets also end in overflows, failed allocations and bad seeks.
DECODING_ERRORS = (ReaderError, SerdeError, ZstdError, RuntimeError, struct.error, ValueError, ArithmeticError,
                   LookupError, EOFError, MemoryError, OSError)


class BagError(ValueError):
    """A bag that cannot be used (missing, not a rosbag2 bag, damaged); the message names it and says why."""


def one_line(error):
    """``error``'s message in one line: its unindented lines, and the last 'line N, column M' of the indented ones
    (a YAML error draws the offending text between them)."""
    lines = str(error).splitlines()
    text = '; '.join(line for line in lines if line and not line[0].isspace()) or type(error).__name__
    positions = re.findall(r'line \d+, column \d+', '\n'.join(line for line in lines if line[:1].isspace()))
    return f'{text} ({positions[-1]})' if positions else text


@contextmanager
def reading(bag):
    """Within it, what reading the damaged bag ``bag`` raises becomes one BagError naming it."""
    try:
        yield
    except DECODING_ERRORS as error:
        raise BagError(f'bag {bag} is not readable: {one_line(error)}') from None


def topic_selected(topic, prefixes, include_hidden=False):
    """Return True when ``topic`` is recorded: under one of the absolute ``prefixes`` and, unless
    ``include_hidden``, not hidden (no name token starting with ``_``, e.g. action internals).

    Prefixes match whole name tokens, so ``/t`` selects ``/t`` and ``/t/x`` but not ``/tf``; ``/``
    selects every topic, including ``/clock``, ``/rosout`` and ``/parameter_events``.
    """
    if not include_hidden and any(token.startswith('_') for token in topic.split('/')):
        return False
    return any(topic == prefix.rstrip('/') or topic.startswith(prefix.rstrip('/') + '/')
               for prefix in prefixes)


def build_typestore(prefixes=None):
    """Return the ROS 2 Jazzy typestore extended by the .msg files installed under the ament prefixes.

    ``prefixes`` defaults to ``AMENT_PREFIX_PATH`` and this interpreter's prefix (the venv the interfaces are
    installed into, so ``.venv/bin/tactex`` reads bags without a sourced environment). Every
    ``<prefix>/share/<pkg>/msg/*.msg`` whose type is not in the Jazzy store is registered; a file that does
    not parse is left out, so a topic of that type is reported as unknown by :meth:`BagWriter.add_topic`
    instead of breaking every other topic.
    """
    if prefixes is None:
        prefixes = [p for p in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep) if p] + [sys.prefix]
    typestore = get_typestore(Stores.ROS2_JAZZY)
    found = {}
    for prefix in prefixes:
        for msg_file in sorted(Path(prefix, 'share').glob('*/msg/*.msg')):
            name = f'{msg_file.parent.parent.name}/msg/{msg_file.stem}'
            if name in typestore.fielddefs or name in found:
                continue
            try:
                found.update(get_types_from_msg(msg_file.read_text(encoding='utf-8'), name))
            except TypesysError:
                continue
    if found:
        typestore.register(found)
    return typestore


class BagWriter:
    """A rosbag2 (version 9) MCAP bag with zstd-compressed chunks, written from serialized CDR messages.

    The bag directory must not exist yet. ``metadata.yaml`` and the MCAP summary are only written by
    :meth:`close`, so callers close it in a ``finally`` (or use the writer as a context manager).
    """

    def __init__(self, path, typestore=None):
        """Create the bag directory at ``path``; raise ``FileExistsError`` when it exists already."""
        path = Path(path)
        if path.exists():
            raise FileExistsError(f'bag {path} exists already, not overwriting')
        self.path = path
        self._typestore = typestore if typestore is not None else build_typestore()
        self._writer = Writer(path, version=9, storage_plugin=StoragePlugin.MCAP)
        self._writer.set_compression(CompressionMode.STORAGE, CompressionFormat.ZSTD)
        self._writer.open()
        self._connections = {}

    def add_topic(self, topic, msgtype, offered_qos=None):
        """Add ``topic`` of ``msgtype`` (e.g. ``std_msgs/msg/String``); return False if the type is unknown.

        ``offered_qos`` is the publishers' QoS in rosbag2's ``offered_qos_profiles`` form (a YAML string or
        a list of dicts with history, depth, reliability, durability, deadline, lifespan, liveliness,
        liveliness_lease_duration, avoid_ros_namespace_conventions), or None.
        A type the typestore cannot describe is skipped: the caller reports it and does not write it.
        """
        if topic in self._connections:
            raise ValueError(f'topic {topic} was added already')
        try:
            msgdef, _ = self._typestore.generate_msgdef(msgtype, ros_version=2)
            rihs01 = self._typestore.hash_rihs01(msgtype)
        except (KeyError, TypesysError):
            return False
        self._connections[topic] = self._writer.add_connection(
            topic, msgtype, msgdef=msgdef, rihs01=rihs01,
            offered_qos_profiles=parse_qos(offered_qos) if offered_qos else ())
        return True

    def write(self, topic, timestamp_ns, data):
        """Append one serialized CDR message (exact wire bytes) of an added topic at ``timestamp_ns``."""
        self._writer.write(self._connections[topic], timestamp_ns, data)

    def message_counts(self):
        """Messages written so far per topic."""
        return {topic: self._writer.counts[conn.id] for topic, conn in self._connections.items()}

    def close(self):
        """Finalise the bag (MCAP summary, metadata.yaml); further calls do nothing."""
        writer, self._writer = self._writer, None
        if writer is not None:
            writer.close()

    def __enter__(self):
        """Return the open writer."""
        return self

    def __exit__(self, *exc_info):
        """Close the bag, also when the block raised, so what was written stays readable."""
        self.close()
        return False


def read_messages_rosbags(path, typestore=None):
    """Yield ``(topic, msgtype, timestamp_ns, message)`` of the bag at ``path``, decoded by rosbags.

    ``typestore`` defaults to :func:`build_typestore`, which knows the installed custom interfaces.
    """
    if typestore is None:
        typestore = build_typestore()
    with reading(path), Reader(path) as reader:
        for connection, timestamp, rawdata in reader.messages():
            yield connection.topic, connection.msgtype, timestamp, \
                typestore.deserialize_cdr(rawdata, connection.msgtype)


def _topic_messages(path, name, msgtype):
    """Raw (connection, data) of the topics whose last name segment is ``name``, in log order; BagError when the
    bag cannot be read."""
    with reading(path), Reader(path) as reader:
        connections = [c for c in reader.connections if c.topic.rsplit('/', 1)[-1] == name
                       and (msgtype is None or c.msgtype == msgtype)]
        if not connections:
            return  # rosbags reads every topic when given no connections
        for connection, _, data in reader.messages(connections=connections):
            yield connection, data


def topic_messages(path, name, typestore=None, msgtype=None):
    """Yield the decoded messages of topic ``*/name`` in the bag at ``path``, in log order; only that topic is
    read. ``msgtype`` optionally restricts the match to one type."""
    typestore = typestore or build_typestore()
    for connection, data in _topic_messages(path, name, msgtype):
        yield _decoded(path, typestore, data, connection.msgtype)


def _decoded(path, typestore, data, msgtype):
    """One message of the bag at ``path`` decoded; BagError naming the bag when its bytes do not decode."""
    with reading(path):
        return typestore.deserialize_cdr(data, msgtype)


def last_message(path, name, typestore=None, msgtype=None):
    """The last message of topic ``*/name`` in the bag at ``path``, decoded; None when there is none.

    Only that topic is read, so the final contact_cloud of a long run costs one topic, not the bag.
    ``msgtype`` optionally restricts the match to one type.
    """
    last = None
    for last in _topic_messages(path, name, msgtype):
        pass
    if last is None:
        return None
    return _decoded(path, typestore or build_typestore(), last[1], last[0].msgtype)


def final_cloud(path):
    """(points, normals, stamps, sensor ids) of the bag's last contact_cloud (see cloud_from_msg); None when it
    has none; BagError naming the bag when it cannot be read or the cloud is malformed. Only that topic is decoded,
    as a standard type, so bags of older custom interfaces still read."""
    from tactex_common.conversions import cloud_from_msg
    msg = last_message(path, 'contact_cloud', get_typestore(Stores.ROS2_JAZZY), 'sensor_msgs/msg/PointCloud2')
    if msg is None:
        return None
    try:
        return cloud_from_msg(msg)
    except ValueError as error:
        raise BagError(f'bag {path}: bad contact_cloud: {error}') from None


def require_final_cloud(bag):
    """final_cloud of ``bag`` for the tools that need one: BagError naming ``bag`` when it is not a bag directory,
    cannot be read or holds no contact_cloud message."""
    if not (Path(bag) / 'metadata.yaml').is_file():
        raise BagError(f'not a bag directory: {bag}')
    cloud = final_cloud(bag)
    if cloud is None:
        raise BagError(f'bag {bag} holds no contact_cloud message')
    return cloud


# The summary keys that place the true object: a run's scene, for metrics, reports and the grasp lift test.
SCENE_KEYS = ('object', 'object_mesh', 'object_scale', 'object_pose')


def read_summary(bag, required=()):
    """The run summary (summary.json) of an exploration bag as a dict.

    Raises ValueError naming the file when it is missing, not a JSON object, or lacks one of ``required``.
    """
    path = Path(bag) / 'summary.json'
    try:
        summary = json.loads(path.read_text(encoding='utf-8'))
    except FileNotFoundError:
        raise ValueError(f'bag {bag} has no summary.json') from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as error:
        raise ValueError(f'{path}: not a run summary ({error})') from None
    if not isinstance(summary, dict):
        raise ValueError(f'{path}: not a run summary (a JSON object)')
    missing = [key for key in required if key not in summary]
    if missing:
        raise ValueError(f'{path} lacks {", ".join(missing)}')
    return summary


def first_message(path, name, typestore=None, msgtype=None):
    """The first message of topic ``*/name`` in the bag at ``path``, decoded; None when there is none."""
    for connection, data in _topic_messages(path, name, msgtype):
        return _decoded(path, typestore or build_typestore(), data, connection.msgtype)
    return None


def exploration_start(path):
    """Sim time [s] of the first rcp_targets in the bag: the first step of its exploration (0 when none)."""
    first = first_message(path, 'rcp_targets')
    return 0.0 if first is None else first.header.stamp.sec + first.header.stamp.nanosec * 1e-9


def read_messages_mcap(path):
    """Yield ``(topic, msgtype, timestamp_ns, message)`` from the .mcap file(s) of the bag at ``path``.

    Decoding uses only the schemas stored in the file (``mcap_ros2``), which checks that the bag is
    self-describing. ``path`` may also be a single .mcap file.
    """
    path = Path(path)
    files = [path] if path.is_file() else sorted(path.glob('*.mcap'))
    if not files:
        raise FileNotFoundError(f'no .mcap file in {path}')
    for mcap_file in files:
        with open(mcap_file, 'rb') as stream:
            reader = make_reader(stream, decoder_factories=[DecoderFactory()])
            for schema, channel, message, decoded in reader.iter_decoded_messages():
                yield channel.topic, schema.name, message.log_time, decoded


def topic_counts(path):
    """Return ``{topic: message count}`` from the bag's metadata.yaml."""
    with open(Path(path) / 'metadata.yaml', encoding='utf-8') as stream:
        info = yaml.safe_load(stream)['rosbag2_bagfile_information']
    counts = {}
    for entry in info['topics_with_message_count']:
        name = entry['topic_metadata']['name']
        counts[name] = counts.get(name, 0) + entry['message_count']
    return counts
