"""Bag writing and reading without a ROS graph: std and tactex types, both readers, stored definitions."""

from collections import Counter
import re

import numpy as np
import pytest
from mcap.reader import make_reader

from rclpy.serialization import serialize_message
from std_msgs.msg import Header

from tactex_bringup.bag_io import (BagError, BagWriter, build_typestore, final_cloud, last_message, one_line,
                                   read_messages_mcap, read_messages_rosbags, require_final_cloud, topic_counts,
                                   topic_selected)
from tactex_common.conversions import cloud_to_msg

STRING = 'std_msgs/msg/String'
CONTACTS = 'tactex_interfaces/msg/TactileContactArray'
N = 25


@pytest.fixture(scope='module')
def typestore():
    return build_typestore()


def contacts_message(typestore, step):
    """A TactileContactArray with two sensors, stamped ``step`` ms."""
    types = typestore.types
    header = types['std_msgs/msg/Header'](
        stamp=types['builtin_interfaces/msg/Time'](sec=0, nanosec=step * 1_000_000), frame_id='world')
    return types[CONTACTS](header=header, sensor=['link_0', 'link_1'], sensor_id=np.array([0, 1], dtype=np.uint16),
                           in_contact=np.array([False, True]),
                           position=np.array([0.1 * step, 0.0, 0.0, 0.1 * step, 0.0, 1.0]),
                           normal=np.array([0.0, 0.0, 1.0] * 2), force=np.full(2, 0.5 * step))


@pytest.fixture
def bag(tmp_path, typestore):
    path = tmp_path / 'bag'
    with BagWriter(path, typestore) as writer:
        assert writer.add_topic('/t/chat', STRING)
        assert writer.add_topic('/t/contacts', CONTACTS)
        for step in range(N):
            stamp = 1_000_000_000 + step * 1_000_000
            writer.write('/t/chat', stamp, typestore.serialize_cdr(typestore.types[STRING](data=f'm{step}'), STRING))
            writer.write('/t/contacts', stamp, typestore.serialize_cdr(contacts_message(typestore, step), CONTACTS))
    return path


def test_both_readers_read_everything_back(bag, typestore):
    assert topic_counts(bag) == {'/t/chat': N, '/t/contacts': N}
    for messages in (list(read_messages_rosbags(bag, typestore)), list(read_messages_mcap(bag))):
        assert Counter(topic for topic, *_ in messages) == {'/t/chat': N, '/t/contacts': N}
        chat = [msg.data for topic, _, _, msg in messages if topic == '/t/chat']
        assert chat == [f'm{step}' for step in range(N)]
        last_topic, msgtype, stamp, last = messages[-1]
        assert (last_topic, msgtype, stamp) == ('/t/contacts', CONTACTS, 1_000_000_000 + (N - 1) * 1_000_000)
        assert list(last.sensor) == ['link_0', 'link_1']
        assert last.position[5] == 1.0 and last.force[1] == 0.5 * (N - 1)
        assert last.header.stamp.nanosec == (N - 1) * 1_000_000


def write_clouds(path, typestore, counts=(1, 3)):
    """A bag of contact_cloud messages of ``counts`` points each (points 0, 1, 2, ... in order, normals +z)."""
    with BagWriter(path, typestore) as writer:
        assert writer.add_topic('/t/contact_cloud', 'sensor_msgs/msg/PointCloud2')
        for count in counts:
            points = np.arange(3 * count, dtype=float).reshape(count, 3)
            msg = cloud_to_msg(points, np.tile([0.0, 0.0, 1.0], (count, 1)), np.full(count, 0.5), np.arange(count),
                               Header(frame_id='world'))
            writer.write('/t/contact_cloud', count, serialize_message(msg))
    return path


def test_the_final_cloud_is_the_last_contact_cloud_and_none_without_one(bag, tmp_path, typestore):
    assert final_cloud(bag) is None
    path = write_clouds(tmp_path / 'clouds', typestore)
    points, normals, stamps, sensor_ids = final_cloud(path)
    np.testing.assert_array_equal(points, np.arange(9.0).reshape(3, 3))
    assert normals[:, 2].tolist() == [1.0] * 3 and stamps.tolist() == [0.5] * 3 and sensor_ids.tolist() == [0, 1, 2]


def test_the_tools_cloud_refuses_what_is_no_bag_or_holds_no_cloud_naming_it(bag, tmp_path, typestore):
    for path, message in ((tmp_path / 'missing', f'not a bag directory: {tmp_path / "missing"}'),
                          (tmp_path, f'not a bag directory: {tmp_path}'),
                          (bag, f'bag {bag} holds no contact_cloud message')):
        with pytest.raises(BagError, match=f'^{re.escape(message)}$'):
            require_final_cloud(path)
    clouds = write_clouds(tmp_path / 'clouds', typestore)
    np.testing.assert_array_equal(require_final_cloud(clouds)[0], final_cloud(clouds)[0])


def overwrite(bag, start=0.1, stop=0.5):
    """Overwrite the fraction [start, stop) of the bag's .mcap file, as a failing disk might."""
    mcap = next(bag.glob('*.mcap'))
    data = bytearray(mcap.read_bytes())
    data[int(len(data) * start):int(len(data) * stop)] = b'\x8a' * (int(len(data) * stop) - int(len(data) * start))
    mcap.write_bytes(bytes(data))


def test_a_bag_with_damaged_chunks_is_one_bag_error_naming_it(bag, tmp_path, typestore):
    clouds = write_clouds(tmp_path / 'clouds', typestore, counts=range(1, 200))  # a few chunks
    for damaged in (bag, clouds):
        overwrite(damaged)
    for path, read in ((clouds, final_cloud), (bag, lambda path: last_message(path, 'chat', typestore)),
                       (bag, lambda path: list(read_messages_rosbags(path, typestore)))):
        with pytest.raises(BagError, match=f'bag {path} is not readable: .*Zstandard') as error:
            read(path)
        assert '\n' not in str(error.value)


def test_a_bag_with_a_broken_metadata_yaml_is_one_bag_error_naming_it(bag):
    (bag / 'metadata.yaml').write_text('rosbag2_bagfile_information:\n  version: [9\n  foo: : bar\n')
    with pytest.raises(BagError, match=f'bag {bag} is not readable: Could not load YAML') as error:
        final_cloud(bag)
    assert str(error.value).endswith("expected ',' or ']', but got ':' (line 3, column 6)")


def test_one_line_keeps_the_message_lines_and_the_last_position():
    assert one_line(ValueError('first\n  in "x", line 2, column 1:\n    text\n    ^\nthen\n  in "x", line 4, column 7:'
                               )) == 'first; then (line 4, column 7)'
    assert one_line(MemoryError()) == 'MemoryError'


def test_mcap_holds_full_custom_definitions_and_zstd_chunks(bag):
    with open(bag / 'bag.mcap', 'rb') as stream:
        summary = make_reader(stream).get_summary()
    schemas = {schema.name: schema for schema in summary.schemas.values()}
    schema = schemas[CONTACTS]
    assert schema.encoding == 'ros2msg'
    text = schema.data.decode()
    assert 'float64[] position' in text
    # rosbag2's ros2msg form names the embedded dependencies without '/msg/'.
    for dependency in ('std_msgs/Header', 'builtin_interfaces/Time'):
        assert f'MSG: {dependency}\n' in text
    assert {index.compression for index in summary.chunk_indexes} == {'zstd'}


def test_unknown_type_is_skipped_and_close_is_idempotent(tmp_path, typestore):
    writer = BagWriter(tmp_path / 'bag', typestore)
    assert not writer.add_topic('/t/x', 'no_such_msgs/msg/Thing')
    assert writer.add_topic('/t/chat', STRING, [{
        'history': 1, 'depth': 10, 'reliability': 1, 'durability': 1, 'deadline': {'sec': 0, 'nsec': 0},
        'lifespan': {'sec': 0, 'nsec': 0}, 'liveliness': 1, 'liveliness_lease_duration': {'sec': 0, 'nsec': 0},
        'avoid_ros_namespace_conventions': False}])
    writer.close()
    writer.close()
    assert topic_counts(tmp_path / 'bag') == {'/t/chat': 0}
    assert 'durability: transient_local' in (tmp_path / 'bag' / 'metadata.yaml').read_text()


def test_existing_bag_is_not_overwritten(bag, typestore):
    with pytest.raises(FileExistsError):
        BagWriter(bag, typestore)


def test_typestore_registers_msg_files_of_ament_prefixes(tmp_path):
    msg_dir = tmp_path / 'share' / 'demo_msgs' / 'msg'
    msg_dir.mkdir(parents=True)
    (msg_dir / 'Pair.msg').write_text('Item first\nItem second\n')
    (msg_dir / 'Item.msg').write_text('string name\nfloat64 value\n')
    (msg_dir / 'Broken.msg').write_text('int32[ x\n')
    (msg_dir / 'Dangling.msg').write_text('Missing thing\n')
    typestore = build_typestore([str(tmp_path)])
    assert {'demo_msgs/msg/Pair', 'demo_msgs/msg/Item'} <= typestore.fielddefs.keys()
    assert 'demo_msgs/msg/Broken' not in typestore.fielddefs
    assert 'std_msgs/msg/String' in typestore.fielddefs
    with BagWriter(tmp_path / 'bag', typestore) as writer:
        assert writer.add_topic('/pair', 'demo_msgs/msg/Pair')
        assert not writer.add_topic('/broken', 'demo_msgs/msg/Broken')
        assert not writer.add_topic('/dangling', 'demo_msgs/msg/Dangling')
    assert topic_counts(tmp_path / 'bag') == {'/pair': 0}


def test_typestore_knows_the_installed_interfaces_without_a_sourced_environment(monkeypatch):
    monkeypatch.delenv('AMENT_PREFIX_PATH', raising=False)
    assert 'tactex_interfaces/msg/RcpTargetArray' in build_typestore().fielddefs


@pytest.mark.parametrize('topic, prefixes, hidden, expected', [
    ('/clock', ['/'], False, True),
    ('/t/chat', ['/t'], False, True),
    ('/t', ['/t/'], False, True),
    ('/tf', ['/t'], False, False),
    ('/t/_action/status', ['/'], False, False),
    ('/t/_action/status', ['/'], True, True),
    ('/other/x', ['/t', '/u'], False, False),
])
def test_topic_selection(topic, prefixes, hidden, expected):
    assert topic_selected(topic, prefixes, hidden) is expected
