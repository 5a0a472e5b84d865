"""Replay: pure selection and pacing, and a real replay of a bag into a subscriber of this process."""

import argparse
import os
import shutil
import subprocess
import sys
import threading
import time

import numpy as np
import pytest
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.signals import SignalHandlerOptions
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState

from tactex_bringup.bag_io import BagError, BagWriter, build_typestore
from tactex_bringup.cli_tools import register
from tactex_bringup.replay import (CLOCK, MAX_RATE, MIN_RATE, NOT_REPLAYED, Event, ReplayError, bag_namespace,
                                   check_rate, plan, read_bag, replay_bag, run_paced, topic_map)
from tactex_common.domains import DomainLease, ros_environment
from tactex_common.qos import LOCKSTEP
from tactex_interfaces.msg import TactileContactArray

TOPICS = ['/clock', '/rosout', '/parameter_events', '/tactex/contacts', '/tactex/joint_states', '/other/x']
LEASE = DomainLease()  # this module's own ROS domain while the test process runs
ROS_ENV = ros_environment(LEASE.domain_id)


# ---- pure ---------------------------------------------------------------------------------------------------

def test_bag_namespace_is_the_common_namespace_of_the_graph_topics():
    assert bag_namespace(['/clock', '/rosout', '/tactex/contacts', '/tactex/joint_states']) == '/tactex'
    assert bag_namespace(['/a/b/c', '/a/b/d', '/a/e']) == '/a'
    assert bag_namespace(TOPICS) == '/'
    assert bag_namespace(['/clock']) == '/'


def test_topic_map_selects_and_renames():
    graph = ['/clock', '/rosout', '/tactex/contacts', '/tactex/joint_states']
    assert topic_map(graph) == {'/tactex/contacts': '/tactex/contacts', '/tactex/joint_states': '/tactex/joint_states'}
    assert topic_map(graph, ['contacts'], '/replay') == {'/tactex/contacts': '/replay/contacts'}
    assert topic_map(graph, ['/tactex/joint_states', 'contacts'], '/r/x') == \
        {'/tactex/joint_states': '/r/x/joint_states', '/tactex/contacts': '/r/x/contacts'}
    assert topic_map(['/clock', '/a'], None, '/ns') == {'/a': '/ns/a'}  # a bag at the root moves whole
    with pytest.raises(ReplayError, match='nope'):
        topic_map(graph, ['nope'])
    with pytest.raises(ReplayError, match='namespace'):
        topic_map(graph, None, '/bad name')


MESSAGES = [('/tactex/a', 0, b'a0'), ('/tactex/b', 0, b'b0'), ('/tactex/skip', 20_000_000, b's'),
            ('/tactex/a', 40_000_000, b'a1'), ('/tactex/a', 80_000_000, b'a2')]


def test_plan_ticks_the_clock_before_each_new_log_time_and_paces_by_rate():
    events = list(plan(MESSAGES, {'/tactex/a': '/r/a', '/tactex/b': '/r/b'}, rate=2.0))
    assert [(e.topic, e.log_time, e.data) for e in events] == [
        (CLOCK, 0, None), ('/r/a', 0, b'a0'), ('/r/b', 0, b'b0'),
        (CLOCK, 40_000_000, None), ('/r/a', 40_000_000, b'a1'), (CLOCK, 80_000_000, None), ('/r/a', 80_000_000, b'a2')]
    assert [e.due for e in events] == pytest.approx([0, 0, 0, 0.02, 0.02, 0.04, 0.04])  # half the bag's spans
    assert {e.due for e in plan(MESSAGES, {'/tactex/a': '/tactex/a'}, rate=0)} == {0.0}
    with pytest.raises(ReplayError, match='rate'):
        list(plan(MESSAGES, {}, rate=-1))


def test_the_never_replayed_topics_are_refused_when_selected():
    graph = ['/clock', '/rosout', '/parameter_events', '/tactex/contacts']
    for name in NOT_REPLAYED:
        with pytest.raises(ReplayError, match=f'topic {name} is never replayed'):
            topic_map(graph, ['contacts', name])
    with pytest.raises(ReplayError, match='topic /clock is never replayed'):
        topic_map(['/clock', '/x'], ['clock'])  # relative to a bag at the root: the same topic


def test_a_rate_is_zero_or_a_sane_speed_factor(capsys):
    assert [check_rate(rate) for rate in (0, MIN_RATE, 1.0, MAX_RATE)] == [0, MIN_RATE, 1.0, MAX_RATE]
    for rate in (1e-300, MIN_RATE / 2, MAX_RATE * 2, float('nan'), float('inf'), -1.0):
        with pytest.raises(ReplayError, match='--rate'):
            check_rate(rate)
    with pytest.raises(ReplayError, match='--rate'):
        list(plan(MESSAGES, {'/tactex/a': '/tactex/a'}, rate=1e-300))  # its dues would overflow the sleep
    for text in ('1e-300', 'x', '-1'):
        with pytest.raises(SystemExit) as exit_info:
            _handler_main(['replay', 'some/bag', '--rate', text])
        assert exit_info.value.code == 2 and 'argument --rate' in capsys.readouterr().err


def test_run_paced_waits_until_each_event_is_due():
    clock = {'t': 100.0}
    published = []

    def sleep(seconds):
        clock['t'] += seconds

    def publish(event):
        published.append((event.topic, clock['t']))
        clock['t'] += 0.5 if event.topic == 'slow' else 0.0   # publishing this one takes half a second

    events = [Event(0.0, 0, 'a'), Event(1.0, 1, 'slow'), Event(1.2, 2, 'late'), Event(3.0, 3, 'b')]
    assert run_paced(events, publish, now=lambda: clock['t'], sleep=sleep) == 4
    assert published == [('a', 100.0), ('slow', 101.0), ('late', 101.5), ('b', 103.0)]  # late: at once


# ---- a real replay ------------------------------------------------------------------------------------------

def _handler_main(argv):
    """The replay handler behind the same argparse wiring the lead adds to cli.py."""
    parser = argparse.ArgumentParser(prog='tactex')
    register(parser.add_subparsers(dest='command', required=True))
    args = parser.parse_args(argv)
    from rich.console import Console
    return args.handler(args, Console())


def run_cli(*argv, timeout=60):
    code = f'import sys; from test_replay import _handler_main; sys.exit(_handler_main({list(argv)!r}))'
    return subprocess.run([sys.executable, '-c', code], capture_output=True, text=True, timeout=timeout,
                          env={**ROS_ENV, 'PYTHONPATH': os.path.dirname(__file__)})


@pytest.fixture(scope='module')
def short_bag(tmp_path_factory):
    """25 steps of 40 ms: contacts and joint_states each step, plus /clock and /rosout (not replayed)."""
    store = build_typestore()
    t = store.types
    path = tmp_path_factory.mktemp('replay') / 'bag'
    with BagWriter(path, store) as writer:
        for topic, msgtype in (('/clock', 'rosgraph_msgs/msg/Clock'), ('/tactex/contacts',
                               'tactex_interfaces/msg/TactileContactArray'),
                               ('/tactex/joint_states', 'sensor_msgs/msg/JointState')):
            writer.add_topic(topic, msgtype)
        for k in range(25):
            ns = k * 40_000_000
            stamp = t['builtin_interfaces/msg/Time'](sec=0, nanosec=ns)
            header = t['std_msgs/msg/Header'](stamp=stamp, frame_id=f'step{k}')
            writer.write('/clock', ns, bytes(store.serialize_cdr(t['rosgraph_msgs/msg/Clock'](clock=stamp),
                                                                 'rosgraph_msgs/msg/Clock')))
            writer.write('/tactex/joint_states', ns, bytes(store.serialize_cdr(t['sensor_msgs/msg/JointState'](
                header=header, name=['j'], position=np.array([float(k)]), velocity=np.zeros(0), effort=np.zeros(0)),
                'sensor_msgs/msg/JointState')))
            contacts = t['tactex_interfaces/msg/TactileContactArray']
            writer.write('/tactex/contacts', ns, bytes(store.serialize_cdr(contacts(
                header=header, sensor=[], sensor_id=np.zeros(0, dtype=np.uint16), in_contact=np.zeros(0, dtype=bool),
                position=np.zeros(0), normal=np.zeros(0), force=np.zeros(0)),
                'tactex_interfaces/msg/TactileContactArray')))
    return path


@pytest.fixture()
def listener():
    """A node of this process subscribed (LOCKSTEP QoS) to the replayed topics; yields what it received."""
    context = rclpy.Context()
    with pytest.MonkeyPatch.context() as patch:
        for name, value in ROS_ENV.items():
            patch.setenv(name, value)
        rclpy.init(context=context, signal_handler_options=SignalHandlerOptions.NO)
    node = rclpy.create_node('listener', context=context)
    received = []
    for cls, topic in ((Clock, '/clock'), (TactileContactArray, '/replayed/contacts'),
                       (JointState, '/replayed/joint_states')):
        node.create_subscription(cls, topic, lambda msg, topic=topic: received.append((topic, msg)), LOCKSTEP)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    thread = threading.Thread(target=executor.spin, daemon=True)
    thread.start()
    yield received
    executor.shutdown()
    node.destroy_node()
    rclpy.try_shutdown(context=context)
    thread.join(timeout=5)


@pytest.mark.timeout(120)
def test_replay_republishes_in_order_with_its_own_clock(short_bag, listener):
    began = time.monotonic()
    result = run_cli('replay', str(short_bag), '--rate', '2', '--namespace', '/replayed')
    assert result.returncode == 0, result.stderr
    assert 'replayed 50 messages' in result.stdout
    deadline = time.monotonic() + 10
    while len(listener) < 75 and time.monotonic() < deadline:
        time.sleep(0.05)
    stamps = {topic: [msg.header.stamp.nanosec for t, msg in listener if t == topic]
              for topic in ('/replayed/contacts', '/replayed/joint_states')}
    steps = [k * 40_000_000 for k in range(25)]
    assert stamps == {'/replayed/contacts': steps, '/replayed/joint_states': steps}
    assert [msg.position[0] for t, msg in listener if t == '/replayed/joint_states'] == [float(k) for k in range(25)]
    clock = [msg.clock.sec * 10**9 + msg.clock.nanosec for t, msg in listener if t == '/clock']
    assert clock == steps  # one tick per log time, in order (the bag's own /clock is not replayed)
    assert time.monotonic() - began >= 0.96 / 2  # 0.96 s of bag at rate 2


def test_replay_errors_are_one_line_naming_the_input(short_bag, tmp_path):
    damaged = tmp_path / 'damaged'  # intact metadata, records overwritten
    shutil.copytree(short_bag, damaged)
    mcap = next(damaged.glob('*.mcap'))
    data = bytearray(mcap.read_bytes())
    data[len(data) // 10:len(data) // 2] = b'\x8a' * (len(data) // 2 - len(data) // 10)
    mcap.write_bytes(bytes(data))
    for argv, name in ((['replay', str(tmp_path / 'none')], str(tmp_path / 'none')),
                       (['replay', str(short_bag), '--topics', 'missing'], 'missing'),
                       (['replay', str(damaged), '--rate', '0'], str(damaged))):
        result = run_cli(*argv)
        assert result.returncode == 2
        lines = result.stderr.strip().splitlines()
        assert len(lines) == 1 and name in lines[0]


def test_bag_repair_command_reports_intact_and_errors(short_bag, tmp_path):
    result = run_cli('bag', 'repair', str(short_bag))
    assert result.returncode == 0 and 'intact' in result.stdout
    result = run_cli('bag', 'repair', str(tmp_path / 'none'))
    assert result.returncode == 2 and str(tmp_path / 'none') in result.stderr.strip()
    assert len(result.stderr.strip().splitlines()) == 1


@pytest.fixture(scope='module')
def bag_with_a_silent_topic(tmp_path_factory):
    """Three messages on /tactex/talk, none on /tactex/silent."""
    store = build_typestore()
    path = tmp_path_factory.mktemp('silent') / 'bag'
    with BagWriter(path, store) as writer:
        writer.add_topic('/tactex/talk', 'std_msgs/msg/String')
        writer.add_topic('/tactex/silent', 'std_msgs/msg/String')
        for k in range(3):
            writer.write('/tactex/talk', k, bytes(store.serialize_cdr(store.types['std_msgs/msg/String'](data=f'{k}'),
                                                                    'std_msgs/msg/String')))
    return path


def test_only_the_selected_topics_are_read(bag_with_a_silent_topic):
    types, counts, messages = read_bag(bag_with_a_silent_topic)
    assert types == {'/tactex/talk': 'std_msgs/msg/String', '/tactex/silent': 'std_msgs/msg/String'}
    assert counts == {'/tactex/talk': 3, '/tactex/silent': 0}
    assert [(topic, t) for topic, t, _ in messages({'/tactex/talk'})] == [('/tactex/talk', k) for k in range(3)]
    assert list(messages({'/tactex/silent'})) == []
    assert list(messages(set())) == []  # not every topic, as rosbags reads when given no connections


def test_a_selection_without_messages_is_refused_naming_its_topics(bag_with_a_silent_topic, capsys):
    with pytest.raises(ReplayError, match='no message on /tactex/silent'):
        replay_bag(bag_with_a_silent_topic, topics=['silent'], loop=True)  # it would spin, publishing nothing
    assert _handler_main(['replay', str(bag_with_a_silent_topic), '--topics', 'silent', '--loop']) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and '/tactex/silent' in lines[0]


def test_a_broken_metadata_yaml_is_one_line_naming_the_bag(short_bag, tmp_path, capsys):
    broken = tmp_path / 'broken'
    shutil.copytree(short_bag, broken)
    (broken / 'metadata.yaml').write_text('rosbag2_bagfile_information:\n  version: [9\n  foo: : bar\n')
    with pytest.raises(BagError, match='line 3, column 6') as error:
        read_bag(broken)
    assert str(broken) in str(error.value) and '\n' not in str(error.value)
    assert _handler_main(['replay', str(broken)]) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and str(broken) in lines[0] and 'metadata.yaml' in lines[0]
