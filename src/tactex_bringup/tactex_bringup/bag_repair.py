"""Repair of a bag whose recorder died without closing it (pure: no rclpy).

A SIGKILLed recorder leaves ``<bag>/<name>.mcap`` without summary or footer, possibly cut inside a record,
and no ``metadata.yaml``. Every record up to the last complete one is still valid MCAP, so the file is read
sequentially, schemas, channels and messages are kept in file order, and a new, closed rosbag2 (version 9,
zstd-chunked MCAP) is written in its place. The original is kept as ``<name>.mcap.damaged``. A bag whose
metadata.yaml does not parse or count the file's messages, or whose chunks do not decode, is rewritten so too.
"""

from collections import Counter
import io
from pathlib import Path
import shutil
import struct
import tempfile

from mcap.data_stream import ReadDataStream
from mcap.exceptions import McapError
from mcap.opcode import Opcode
from mcap.reader import make_reader
from mcap.records import Channel, Chunk, Message, Schema
from mcap.stream_reader import MAGIC_SIZE, breakup_chunk
from rosbags.rosbag2 import CompressionFormat, CompressionMode, Reader, StoragePlugin, Writer
from rosbags.rosbag2.metadata import parse_qos
from rosbags.typesys import get_types_from_msg
from rosbags.typesys.base import TypesysError
import yaml
import zstandard

from tactex_bringup.bag_io import DECODING_ERRORS, build_typestore, one_line

DAMAGED_SUFFIX = '.damaged'
MAGIC = b'\x89MCAP0\r\n'


class BagRepairError(ValueError):
    """The directory is not a bag that can be repaired; the message names it and why."""


def bag_file(path):
    """The single ``.mcap`` file of the bag directory ``path``; raise BagRepairError if there is none or several."""
    path = Path(path)
    if not path.is_dir():
        raise BagRepairError(f'{path}: not a directory' if path.exists() else f'bag directory not found: {path}')
    files = sorted(path.glob('*.mcap'))
    if len(files) != 1:
        raise BagRepairError(f'{path}: expected one .mcap file, found {len(files)}')
    return files[0]


def damage(mcap_path):
    """Why the bag of the MCAP file ``mcap_path`` needs a repair, or None when it is intact: its metadata.yaml
    parses and counts the messages the file holds, the file ends with a summary, and every chunk decodes.

    Raises BagRepairError naming the file when it does not start with the MCAP magic (empty, or another kind of
    file): nothing in it can be recovered.
    """
    mcap_path = Path(mcap_path)
    with open(mcap_path, 'rb') as stream:
        if stream.read(MAGIC_SIZE) != MAGIC:
            raise BagRepairError(f'{mcap_path}: not an MCAP file (no MCAP magic at its start); nothing to recover')
    bag = mcap_path.parent
    if not (bag / 'metadata.yaml').is_file():
        return 'no metadata.yaml'
    try:
        with open(mcap_path, 'rb') as stream:
            if make_reader(stream).get_summary() is None:
                return f'{mcap_path.name} has no summary'
    except (McapError, OSError, ValueError, EOFError, struct.error) as error:
        return f'{mcap_path.name} has no readable summary ({error})'
    try:
        reader = Reader(bag)
        reader.open()
    except DECODING_ERRORS as error:
        return f'metadata.yaml: {one_line(error)}'
    try:
        counted = Counter()
        for connection in reader.connections:
            counted[connection.topic] += connection.msgcount
        held = Counter(connection.topic for connection, _, _ in reader.messages())  # decodes every chunk
    except DECODING_ERRORS as error:
        return f'{mcap_path.name}: a chunk does not decode ({one_line(error)})'
    finally:
        reader.close()
    if held != counted:
        return f'metadata.yaml counts {counted.total()} messages, {mcap_path.name} holds {held.total()}'
    # the totals too, of the bag and of its file: a reader takes them as the message count (rosbags does)
    information = yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    totals = {'in all': information.get('message_count'),
              **{f'for {entry.get("path")}': entry.get('message_count') for entry in information.get('files') or ()}}
    for where, total in totals.items():
        if total != held.total():
            return f'metadata.yaml counts {total} messages {where}, {mcap_path.name} holds {held.total()}'
    return None


class Salvage:
    """The Schema, Channel and Message records of an MCAP stream, up to the first incomplete or bad record.

    Records are framed here (opcode, length) before they are parsed, so a record cut by the kill is
    recognised by its length and dropped whole; a chunk yields its records only when it is complete and
    decompresses. After iterating, ``end`` is the offset where the valid data ends and ``reason`` says why
    reading stopped (None at a clean end of the data section).
    """

    def __init__(self, stream):
        self._stream = stream
        self._size = stream.seek(0, io.SEEK_END)
        stream.seek(0)
        self.end = 0
        self.reason = None

    def __iter__(self):
        stream = self._stream
        if stream.read(MAGIC_SIZE) != MAGIC:
            self.reason = 'no MCAP magic at the start'
            return
        self.end = MAGIC_SIZE
        while True:
            head = stream.read(9)
            if not head:
                self.reason = 'file ends after a complete record'
                return
            if len(head) < 9:
                self.reason = f'record header cut at byte {self.end + len(head)}'
                return
            opcode, length = struct.unpack('<BQ', head)
            if opcode in (Opcode.DATA_END, Opcode.FOOTER):
                return  # the data section is complete; the summary after it is rebuilt
            available = self._size - self.end - 9
            if length > available:  # checked before reading: a garbage length must not allocate gigabytes
                self.reason = (f'record (opcode 0x{opcode:02x}) at byte {self.end} cut after {max(available, 0)} '
                               f'of {length} bytes')
                return
            body = stream.read(length)
            try:
                records = _parse(opcode, body)
            except (McapError, ValueError, struct.error, zstandard.ZstdError) as error:
                self.reason = f'record (opcode 0x{opcode:02x}) at byte {self.end} does not parse: {error!r}'
                return
            yield from records
            self.end += 9 + length


def _parse(opcode, body):
    """The Schema, Channel and Message records of one complete top-level record; others are skipped."""
    data = ReadDataStream(io.BytesIO(body))
    if opcode == Opcode.CHUNK:
        # rosbags writes chunk CRC 0 (not checked); a set CRC is verified
        return [r for r in breakup_chunk(Chunk.read(data), validate_crc=True)
                if isinstance(r, (Schema, Channel, Message))]
    if opcode == Opcode.SCHEMA:
        return [Schema.read(data)]
    if opcode == Opcode.CHANNEL:
        return [Channel.read(data)]
    if opcode == Opcode.MESSAGE:
        return [Message.read(data, len(body))]
    return []


def _rihs01(typestore, schema):
    """Type hash of a schema's type, registering the definition stored in the bag if the typestore lacks it."""
    if schema.name not in typestore.fielddefs and schema.encoding == 'ros2msg':
        try:
            types = get_types_from_msg(schema.data.decode('utf-8'), schema.name)
            typestore.register({name: fields for name, fields in types.items() if name not in typestore.fielddefs})
        except (TypesysError, UnicodeDecodeError) as error:
            raise BagRepairError(f'schema {schema.name} does not parse: {error}') from None
    return typestore.hash_rihs01(schema.name)


def _add_connection(writer, channel, schema, typestore):
    """Add a channel with the definition and QoS the damaged file stored for it."""
    qos = channel.metadata.get('offered_qos_profiles', '')
    return writer.add_connection(
        channel.topic, schema.name, msgdef=schema.data.decode('utf-8'),
        rihs01=channel.metadata.get('topic_type_hash') or _rihs01(typestore, schema),
        serialization_format=channel.message_encoding, offered_qos_profiles=parse_qos(qos) if qos else ())


def _rewrite(source, target_dir, typestore):
    """Copy every salvageable message of the MCAP file ``source`` into a new bag at ``target_dir``."""
    writer = Writer(target_dir, version=9, storage_plugin=StoragePlugin.MCAP)
    writer.set_compression(CompressionMode.STORAGE, CompressionFormat.ZSTD)
    writer.open()
    schemas, connections, counts = {}, {}, {}
    try:
        with open(source, 'rb') as stream:
            salvage = Salvage(stream)
            for record in salvage:
                if isinstance(record, Schema):
                    schemas[record.id] = record
                elif isinstance(record, Channel):
                    if record.schema_id not in schemas:
                        raise BagRepairError(f'{source}: channel {record.topic} has no schema; not repaired')
                    if record.id not in connections:  # a channel may be restated in every chunk
                        connections[record.id] = _add_connection(writer, record, schemas[record.schema_id],
                                                                 typestore)
                elif record.channel_id in connections:
                    connection = connections[record.channel_id]
                    writer.write(connection, record.log_time, record.data)
                    counts[connection.topic] = counts.get(connection.topic, 0) + 1
    finally:
        writer.close()
    return counts, salvage.end, salvage.reason


def repair_bag(path, typestore=None):
    """Rewrite the bag directory ``path`` from the readable part of its damaged ``.mcap`` file.

    Returns ``dict(repaired, damage, recovered, topics, valid_bytes, dropped_bytes, damaged, reason)``: whether
    a repair was done and why it was needed (see :func:`damage`), messages recovered, their count per topic, the
    bytes of the old file that were used and dropped, the path the old file was kept at, and why reading stopped
    (None at the end of a complete data section). An intact bag is left untouched (``repaired`` False); a file
    without the MCAP magic is a BagRepairError. The old file is renamed, never deleted; a ``.damaged`` file from
    an earlier repair is never overwritten.
    """
    source = bag_file(path)
    why = damage(source)
    if why is None:
        return {'repaired': False, 'damage': None, 'recovered': 0, 'topics': {}, 'valid_bytes': source.stat().st_size,
                'dropped_bytes': 0, 'damaged': None, 'reason': 'intact'}
    damaged = source.with_name(source.name + DAMAGED_SUFFIX)
    if damaged.exists():
        raise BagRepairError(f'{damaged} exists already; move it away before repairing again')
    if typestore is None:
        typestore = build_typestore()
    # rosbags names the file after its directory, so the new bag is built in a sibling directory of the
    # file's stem and moved in only when complete: a failure leaves the original as it was.
    staging = Path(tempfile.mkdtemp(prefix='.repair-', dir=source.parent))
    try:
        counts, end, reason = _rewrite(source, staging / source.stem, typestore)
        size = source.stat().st_size
        source.rename(damaged)
        (staging / source.stem / source.name).rename(source)
        (staging / source.stem / 'metadata.yaml').replace(source.parent / 'metadata.yaml')
    finally:
        shutil.rmtree(staging, ignore_errors=True)
    return {'repaired': True, 'damage': why, 'recovered': sum(counts.values()), 'topics': counts, 'valid_bytes': end,
            'dropped_bytes': size - end, 'damaged': str(damaged), 'reason': reason}
