"""Bag repair: damaged MCAP files (cut anywhere, or left by a SIGKILLed recorder) become readable bags again."""

import os
from pathlib import Path
import shutil
import signal
import subprocess
import sys
import time

from mcap.reader import make_reader
import numpy as np
import pytest
from rclpy.duration import Duration
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import String

from tactex_bringup.bag_io import BagWriter, build_typestore, read_messages_mcap, read_messages_rosbags, topic_counts
from tactex_bringup.bag_repair import BagRepairError, repair_bag
from tactex_common.domains import DomainLease, ros_environment
from tactex_interfaces.msg import TactileContactArray

NS = '/t'
LEASE = DomainLease()  # this module's own ROS domain while the test process runs
ROS_ENV = ros_environment(LEASE.domain_id)
TYPESTORE = build_typestore()
PAYLOAD = 'x' * 4000  # about 4 kB per message: a 1 MiB chunk holds some 260 of them


def contacts_cdr(i):
    """CDR bytes of a TactileContactArray (a project type) whose only reading has sensor_id ``i``."""
    t = TYPESTORE.types
    header = t['std_msgs/msg/Header'](stamp=t['builtin_interfaces/msg/Time'](sec=0, nanosec=0), frame_id='w')
    msg = t['tactex_interfaces/msg/TactileContactArray'](
        header=header, sensor=['tip'], sensor_id=np.array([i], dtype=np.uint16), in_contact=np.array([True]),
        position=np.zeros(3), normal=np.array([0.0, 0.0, 1.0]), force=np.array([0.5]))
    return bytes(TYPESTORE.serialize_cdr(msg, 'tactex_interfaces/msg/TactileContactArray'))


def string_cdr(i):
    """CDR bytes of a std_msgs/String ``m<i>`` padded to about 4 kB."""
    return bytes(TYPESTORE.serialize_cdr(TYPESTORE.types['std_msgs/msg/String'](data=f'm{i} {PAYLOAD}'),
                                         'std_msgs/msg/String'))


@pytest.fixture(scope='module')
def intact_bag(tmp_path_factory):
    """A closed bag of 1200 messages in several chunks; message i has log time i ns."""
    path = tmp_path_factory.mktemp('intact') / 'bag'
    with BagWriter(path, TYPESTORE) as writer:
        writer.add_topic('/t/chat', 'std_msgs/msg/String')
        writer.add_topic('/t/contacts', 'tactex_interfaces/msg/TactileContactArray')
        for i in range(1200):
            if i % 10 == 0:
                writer.write('/t/contacts', i, contacts_cdr(i))
            else:
                writer.write('/t/chat', i, string_cdr(i))
    return path


def damaged_copy(bag, tmp_path, size):
    """The bag's .mcap file alone, cut to ``size`` bytes, as a recorder killed at that point leaves it."""
    target = tmp_path / 'damaged'
    target.mkdir()
    source = next(bag.glob('*.mcap'))
    shutil.copy(source, target / source.name)
    os.truncate(target / source.name, size)
    return target / source.name


def log_times(path):
    return [t for _, _, t, _ in read_messages_rosbags(path, TYPESTORE)]


def test_intact_bag_is_left_alone(intact_bag):
    before = next(intact_bag.glob('*.mcap')).read_bytes()
    result = repair_bag(intact_bag)
    assert result['repaired'] is False
    assert next(intact_bag.glob('*.mcap')).read_bytes() == before
    assert not list(intact_bag.glob('*.damaged'))


def chunk_ends(bag):
    """(end offset of the chunk record, last log time in it) of every chunk, from the intact file's index."""
    with open(next(bag.glob('*.mcap')), 'rb') as stream:
        summary = make_reader(stream).get_summary()
    return [(c.chunk_start_offset + c.chunk_length, c.message_end_time) for c in summary.chunk_indexes]


@pytest.mark.parametrize('where', ['header', 'inside-chunk-2', 'after-chunk-2', 'inside-last-chunk', 'summary'])
def test_every_complete_chunk_is_recovered(intact_bag, tmp_path, where):
    ends = chunk_ends(intact_bag)
    assert len(ends) >= 4  # the fixture spans several chunks, else the cuts below test nothing
    size = next(intact_bag.glob('*.mcap')).stat().st_size
    cut = {'header': 30, 'inside-chunk-2': ends[1][0] - 1000, 'after-chunk-2': ends[1][0] + 5,
           'inside-last-chunk': ends[-1][0] - 10, 'summary': size - 100}[where]
    damaged = damaged_copy(intact_bag, tmp_path, cut)
    original = damaged.read_bytes()
    complete = [last for end, last in ends if end <= cut]
    expected = list(range(complete[-1] + 1)) if complete else []

    result = repair_bag(damaged.parent, TYPESTORE)

    assert result['repaired'] and result['recovered'] == len(expected)
    assert result['valid_bytes'] + result['dropped_bytes'] == cut
    assert Path(result['damaged']).read_bytes() == original  # the damaged file is kept as it was
    assert log_times(damaged.parent) == expected
    via_mcap = list(read_messages_mcap(damaged.parent))
    assert [t for _, _, t, _ in via_mcap] == expected
    if expected:  # the project type decodes from the schema kept in the repaired file
        contacts = [m for topic, _, _, m in via_mcap if topic == '/t/contacts']
        assert [m.sensor_id[0] for m in contacts] == [i for i in expected if i % 10 == 0]
        assert sum(topic_counts(damaged.parent).values()) == len(expected)


@pytest.mark.parametrize('garbage, reason', [
    (b'\x06' + (50).to_bytes(8, 'little') + b'\xff' * 50, 'does not parse'),  # a "chunk" that does not decode
    (b'\x06' + (2**60).to_bytes(8, 'little') + b'\xff' * 50, 'cut after 50 of'),  # an absurd length
], ids=['undecodable', 'absurd-length'])
def test_garbage_after_a_chunk_stops_there(intact_bag, tmp_path, garbage, reason):
    ends = chunk_ends(intact_bag)
    damaged = damaged_copy(intact_bag, tmp_path, ends[1][0])
    with open(damaged, 'ab') as stream:
        stream.write(garbage)
    result = repair_bag(damaged.parent, TYPESTORE)
    assert reason in result['reason']
    assert log_times(damaged.parent) == list(range(ends[1][1] + 1))


def test_an_earlier_damaged_file_is_never_overwritten(intact_bag, tmp_path):
    damaged = damaged_copy(intact_bag, tmp_path, chunk_ends(intact_bag)[0][0])
    damaged.with_name(damaged.name + '.damaged').write_bytes(b'earlier')
    with pytest.raises(BagRepairError, match='exists already'):
        repair_bag(damaged.parent, TYPESTORE)
    assert damaged.with_name(damaged.name + '.damaged').read_bytes() == b'earlier'
    assert not (damaged.parent / 'metadata.yaml').exists()


def test_not_a_bag_is_an_error_naming_it(tmp_path):
    with pytest.raises(BagRepairError, match=str(tmp_path / 'missing')):
        repair_bag(tmp_path / 'missing')
    with pytest.raises(BagRepairError, match='found 0'):
        repair_bag(tmp_path)
    (tmp_path / 'file.obj').write_text('')
    with pytest.raises(BagRepairError, match='file.obj: not a directory'):
        repair_bag(tmp_path / 'file.obj')


def bag_copy(bag, tmp_path):
    target = tmp_path / 'copy'
    shutil.copytree(bag, target)
    return target, next(target.glob('*.mcap'))


def test_a_garbage_metadata_yaml_is_damage_and_the_bag_is_rewritten_whole(intact_bag, tmp_path):
    for garbage in ('rosbag2_bagfile_information: [', 'hello', ''):
        bag, mcap = bag_copy(intact_bag, tmp_path)
        (bag / 'metadata.yaml').write_text(garbage)
        result = repair_bag(bag, TYPESTORE)
        assert result['repaired'] and result['damage'].startswith('metadata.yaml: '), garbage
        assert result['reason'] is None and log_times(bag) == list(range(1200))
        shutil.rmtree(bag)


def test_a_metadata_yaml_counting_other_messages_is_damage(intact_bag, tmp_path):
    bag, _ = bag_copy(intact_bag, tmp_path)
    metadata = bag / 'metadata.yaml'
    metadata.write_text(metadata.read_text().replace('message_count: 1080', 'message_count: 1081', 1))
    result = repair_bag(bag, TYPESTORE)
    assert result['repaired'] and result['damage'] == 'metadata.yaml counts 1201 messages, bag.mcap holds 1200'
    assert topic_counts(bag) == {'/t/chat': 1080, '/t/contacts': 120}


def test_a_metadata_yaml_whose_totals_are_wrong_is_damage(intact_bag, tmp_path):
    for total, where in ((0, 'for bag.mcap'), (1, 'in all')):  # its file's message_count, then the bag's
        bag, _ = bag_copy(intact_bag, tmp_path)
        metadata = bag / 'metadata.yaml'
        text = metadata.read_text()
        at = [i for i in range(len(text)) if text.startswith('message_count: 1200', i)][total]
        metadata.write_text(text[:at] + 'message_count: 5' + text[at + len('message_count: 1200'):])
        result = repair_bag(bag, TYPESTORE)
        assert result['repaired'] and result['damage'] == f'metadata.yaml counts 5 messages {where}, bag.mcap ' \
            'holds 1200', result
        assert topic_counts(bag) == {'/t/chat': 1080, '/t/contacts': 120}
        shutil.rmtree(bag)


def test_a_chunk_that_does_not_decode_is_damage_and_repair_says_where_it_stopped(intact_bag, tmp_path):
    bag, mcap = bag_copy(intact_bag, tmp_path)
    ends = chunk_ends(intact_bag)
    with open(mcap, 'r+b') as stream:  # the third chunk's compressed data, its framing intact
        stream.seek(ends[2][0] - 200)
        stream.write(b'\x8a' * 100)
    result = repair_bag(bag, TYPESTORE)
    assert result['repaired'] and result['damage'].startswith('bag.mcap: a chunk does not decode')
    assert result['reason'].startswith(f'record (opcode 0x06) at byte {result["valid_bytes"]} does not parse')
    assert log_times(bag) == list(range(ends[1][1] + 1))


@pytest.mark.parametrize('content', [b'', b'\x00' * 100, bytes(range(256)) * 40], ids=['empty', 'zeros', 'noise'])
def test_a_file_without_the_mcap_magic_is_refused_naming_it(intact_bag, tmp_path, content):
    bag, mcap = bag_copy(intact_bag, tmp_path)
    mcap.write_bytes(content)
    metadata = (bag / 'metadata.yaml').read_bytes()
    with pytest.raises(BagRepairError, match=f'^{mcap}: not an MCAP file'):
        repair_bag(bag, TYPESTORE)
    assert mcap.read_bytes() == content and (bag / 'metadata.yaml').read_bytes() == metadata
    assert sorted(path.name for path in bag.iterdir()) == ['bag.mcap', 'metadata.yaml']  # no staging left


def _repair_command(directory):
    """(exit code, console text, stderr) of ``tactex bag repair DIR`` through its handler."""
    import argparse
    import contextlib
    import io

    from rich.console import Console

    from tactex_bringup.cli_tools import register
    parser = argparse.ArgumentParser()
    register(parser.add_subparsers(dest='command', required=True))
    args = parser.parse_args(['bag', 'repair', str(directory)])
    console, errors = Console(record=True, width=100), io.StringIO()
    with contextlib.redirect_stderr(errors):
        code = args.handler(args, console)
    return code, console.export_text(), errors.getvalue()


def test_the_repair_command_says_why_and_where_reading_stopped_or_refuses_in_one_line(intact_bag, tmp_path):
    bag, mcap = bag_copy(intact_bag, tmp_path)
    (bag / 'metadata.yaml').write_text('hello')
    with open(mcap, 'r+b') as stream:  # garbage after the second chunk
        stream.seek(chunk_ends(intact_bag)[1][0])
        stream.write(b'\x06' + (50).to_bytes(8, 'little') + b'\xff' * 50)
    code, text, _ = _repair_command(bag)
    assert code == 0
    assert f'{bag}: damaged: metadata.yaml: ' in text
    assert f'from the first {chunk_ends(intact_bag)[1][0]} bytes (record (opcode 0x06) at byte' in text
    mcap.with_name('bag.mcap.damaged').unlink()
    mcap.write_bytes(b'not mcap')
    code, text, errors = _repair_command(bag)
    assert code == 2 and not text and errors == f'tactex: error: {mcap}: not an MCAP file (no MCAP magic at its ' \
        'start); nothing to recover\n'


# ---- a real recorder process, SIGKILLed while it records ------------------------------------------------------


@pytest.mark.timeout(120)
def test_sigkilled_recorder_bag_is_recovered(node, tmp_path):
    """Publish N messages, all acknowledged by the recorder, SIGKILL it, repair.

    Measure: the messages the recorder acknowledged before the kill (reliable QoS: acked means received).
    The recorder writes through rosbags, which keeps the current chunk (up to 1 MiB uncompressed) in
    memory until it is full, so a SIGKILL loses that chunk by construction; everything before it is on
    disk and must come back, in order.
    """
    n = 5000
    bag = tmp_path / 'bag'
    qos = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1000, reliability=ReliabilityPolicy.RELIABLE)
    chat = node.create_publisher(String, f'{NS}/chat', qos)
    contacts = node.create_publisher(TactileContactArray, f'{NS}/contacts', qos)
    recorder = subprocess.Popen([sys.executable, '-m', 'tactex_bringup.recorder_node', '--ros-args',
                                 '-p', f'bag_path:={bag}', '-p', f'topic_prefixes:=[{NS}]', '-r', f'__ns:={NS}'],
                                env=ROS_ENV, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 30
        while not (chat.get_subscription_count() and contacts.get_subscription_count()):
            assert time.monotonic() < deadline, 'the recorder did not subscribe'
            time.sleep(0.05)
        for start in range(0, n, 100):  # in batches, so no queue (depth 1000) overflows
            for i in range(start, start + 100):
                if i % 10 == 0:
                    contacts.publish(TactileContactArray(sensor=['tip'], sensor_id=[i], in_contact=[False],
                                                         position=[0.0] * 3, normal=[0.0] * 3, force=[0.0]))
                else:
                    chat.publish(String(data=f'm{i} {PAYLOAD}'))
            assert chat.wait_for_all_acked(Duration(seconds=10))
            # Acked means in the recorder's reader queue (keep last 1000); paced so that its executor can
            # keep up.
            time.sleep(0.1)
        # Fast DDS acknowledges a sparse writer only at its next periodic heartbeat (3 s): wait once
        assert contacts.wait_for_all_acked(Duration(seconds=10))
        recorder.send_signal(signal.SIGKILL)
        recorder.wait(timeout=10)
    finally:
        if recorder.poll() is None:
            recorder.kill()
            recorder.wait()
        node.destroy_publisher(chat)
        node.destroy_publisher(contacts)
    assert not (bag / 'metadata.yaml').exists()  # the recorder had no chance to close the bag

    result = repair_bag(bag)

    chat_ids = [int(msg.data.split()[0][1:]) for topic, _, _, msg in read_messages_rosbags(bag)
                if topic == f'{NS}/chat']
    contact_ids = [msg.sensor_id[0] for topic, _, _, msg in read_messages_rosbags(bag)
                   if topic == f'{NS}/contacts']
    # In order and without duplicates on each topic (topics interleave freely). Gaps inside a chunk are the
    # recorder's (its keep-last-1000 queue overflowing on a loaded machine), never the repair's, which drops
    # whole chunks only; the cut tests above check the exact prefix.
    for ids, published in ((chat_ids, [i for i in range(n) if i % 10]), (contact_ids, list(range(0, n, 10)))):
        assert ids == sorted(set(ids)) and set(ids) <= set(published)
    recovered = len(chat_ids) + len(contact_ids)
    assert recovered == result['recovered'] == len(list(read_messages_mcap(bag)))
    assert max(chat_ids) >= n - 2**20 // len(PAYLOAD) - 100  # only the chunk held in memory is lost at the end
    assert recovered >= 0.9 * n
    print(f'recovered {recovered} of {n} acknowledged messages ({100 * recovered / n:.1f} %)')
