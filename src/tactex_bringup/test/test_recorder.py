"""The recorder as a process: it records what this test publishes and leaves a readable bag on SIGINT/SIGTERM."""

import signal
import subprocess
import sys
import time
from collections import Counter
from types import SimpleNamespace

import pytest
from builtin_interfaces.msg import Time
from rclpy.duration import Duration
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import serialize_message
from rosgraph_msgs.msg import Clock
from std_msgs.msg import String

from tactex_bringup.bag_io import read_messages_mcap, read_messages_rosbags, topic_counts
from tactex_bringup.recorder_node import _clock_ns, Recorder
from tactex_common.domains import DomainLease, ros_environment
from tactex_interfaces.msg import TactileContactArray

N = 50
NS = '/t'
LEASE = DomainLease()  # this module's own ROS domain while the test process runs
ROS_ENV = ros_environment(LEASE.domain_id)


def start_recorder(*args):
    return subprocess.Popen([sys.executable, '-m', 'tactex_bringup.recorder_node', '--ros-args', *args,
                             '-r', f'__ns:={NS}'], env=ROS_ENV,
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)


def wait_for(condition, timeout, what):
    deadline = time.monotonic() + timeout
    while not condition():
        assert time.monotonic() < deadline, f'timed out waiting for {what}'
        time.sleep(0.05)


def stop(recorder, sig):
    recorder.send_signal(sig)
    try:
        output, _ = recorder.communicate(timeout=20)
    except subprocess.TimeoutExpired:
        recorder.kill()
        output, _ = recorder.communicate()
        pytest.fail(f'recorder did not exit on {sig.name}:\n{output}')
    return output


@pytest.mark.timeout(60)
@pytest.mark.parametrize('sig', [signal.SIGINT, signal.SIGTERM], ids=['sigint', 'sigterm'])
def test_recorder_finalises_bag_on_signal(node, tmp_path, sig):
    bag = tmp_path / 'bag'
    latched_qos = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL)
    # Published before the recorder exists: only a transient-local subscription gets it.
    latched = node.create_publisher(String, f'{NS}/latched', latched_qos)
    latched.publish(String(data='latched'))
    chat = node.create_publisher(String, f'{NS}/chat', 1000)
    contacts = node.create_publisher(TactileContactArray, f'{NS}/contacts', 1000)
    recorder = start_recorder('-p', f'bag_path:={bag}', '-p', f'topic_prefixes:=[{NS}]')
    try:
        wait_for(lambda: all(p.get_subscription_count() > 0 for p in (latched, chat, contacts)), 30,
                 'the recorder to subscribe')
        for i in range(N):
            chat.publish(String(data=f'm{i}'))
            contacts.publish(TactileContactArray(sensor=['tip'], sensor_id=[i], in_contact=[False], position=[0.0] * 3,
                                                 normal=[0.0] * 3, force=[0.1 * i]))
        # Acknowledged means in the recorder's queues; it writes whatever is queued when signalled.
        assert chat.wait_for_all_acked(Duration(seconds=10))
        assert contacts.wait_for_all_acked(Duration(seconds=10))
        output = stop(recorder, sig)
    finally:
        if recorder.poll() is None:
            recorder.kill()
            recorder.wait()
        for publisher in (latched, chat, contacts):
            node.destroy_publisher(publisher)
    assert recorder.returncode == 0, output
    assert f'recording {NS}/contacts [tactex_interfaces/msg/TactileContactArray]' in output

    expected = {f'{NS}/chat': N, f'{NS}/contacts': N, f'{NS}/latched': 1}
    assert {topic: count for topic, count in topic_counts(bag).items() if topic in expected} == expected
    for messages in (list(read_messages_rosbags(bag)), list(read_messages_mcap(bag))):
        assert {topic: count for topic, count in Counter(m[0] for m in messages).items()
                if topic in expected} == expected
        assert [m[3].data for m in messages if m[0] == f'{NS}/chat'] == [f'm{i}' for i in range(N)]
        assert [m[3].sensor_id[0] for m in messages if m[0] == f'{NS}/contacts'] == list(range(N))
        assert all(m[2] > 0 for m in messages)


@pytest.mark.timeout(60)
def test_recorder_refuses_existing_bag(tmp_path):
    recorder = start_recorder('-p', f'bag_path:={tmp_path}')
    output, _ = recorder.communicate(timeout=30)
    assert recorder.returncode == 2
    assert 'bag_path' in output and 'exists already' in output


def test_clock_time_is_read_from_the_serialised_message():
    data = serialize_message(Clock(clock=Time(sec=7, nanosec=123_456_789)))
    assert _clock_ns(data) == 7_123_456_789


class _Queue:
    """A subscription handle of raw messages (data, {'received_timestamp'}); ``on_take`` runs at the first take."""

    def __init__(self, messages, on_take=None):
        self.messages, self.on_take = messages, on_take
        self.handle, self.msg_type = self, None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return False

    def take_message(self, msg_type, raw):
        if self.on_take is not None:
            self.on_take, on_take = None, self.on_take
            on_take()
        return self.messages.pop(0) if self.messages else None


@pytest.mark.parametrize('prefixes', [f'[{NS}]', "['/']"], ids=['clock-not-recorded', 'clock-recorded'])
def test_a_message_that_arrives_while_others_are_taken_gets_the_clock_of_its_step(prefixes):
    """The sim publishes /clock of step 2, then its data; both arrive while the recorder takes another topic."""
    clock = [(serialize_message(Clock(clock=Time(sec=1))), {'received_timestamp': 10})]
    late_data = []
    clock_queue = _Queue(clock)

    def arrive():  # while the first topic is taken: step 2's /clock, then its message
        clock_queue.messages.append((serialize_message(Clock(clock=Time(sec=2))), {'received_timestamp': 30}))
        late_data.append((b'step 2', {'received_timestamp': 40}))

    recorded = prefixes == "['/']"
    topics = {'/clock': clock_queue} if recorded else {}  # first, as discovery sorts the topics
    topics |= {f'{NS}/a': _Queue([(b'step 1', {'received_timestamp': 20})], on_take=arrive),
               f'{NS}/b': _Queue(late_data)}
    written = []
    recorder = SimpleNamespace(_subscriptions_by_topic=topics, _clock_timing=None if recorded else clock_queue,
                               _sim_time=True, _sim_time_ns=0, _mirror=None,
                               _bag=SimpleNamespace(write=lambda topic, ns, raw: written.append((topic, ns, raw))))
    recorder._take_received = lambda: Recorder._take_received(recorder)
    Recorder._write_received(recorder)
    stamps = {raw: ns for topic, ns, raw in written if topic != '/clock'}
    assert stamps == {b'step 1': 1_000_000_000, b'step 2': 2_000_000_000}


@pytest.mark.timeout(60)
@pytest.mark.parametrize('prefixes', [f'[{NS}]', "['/']"], ids=['clock-not-recorded', 'clock-recorded'])
def test_recorder_stamps_with_sim_time(node, tmp_path, prefixes):
    bag = tmp_path / 'bag'
    clock = node.create_publisher(Clock, '/clock', 10)
    recorder = start_recorder('-p', f'bag_path:={bag}', '-p', f'topic_prefixes:={prefixes}', '-p', 'use_sim_time:=true')
    chat = None
    try:
        # One subscription times (and with '/' records) the messages; the node clock does not subscribe as well.
        wait_for(lambda: clock.get_subscription_count() >= 1, 30, "the recorder's /clock subscription")

        def ticking(condition):
            # The timing subscription is best effort and may miss a message: keep publishing.
            def check():
                clock.publish(Clock(clock=Time(sec=5, nanosec=250)))
                return condition()
            return check
        settled = time.monotonic() + 0.5
        wait_for(ticking(lambda: time.monotonic() > settled), 5, 'the recorder to take /clock')
        assert clock.get_subscription_count() == 1
        # The chat publisher appears only now, so the recorder has sim time before it subscribes to chat.
        chat = node.create_publisher(String, f'{NS}/chat', 1000)
        wait_for(ticking(lambda: chat.get_subscription_count() > 0), 30, 'the recorder to subscribe')
        for i in range(N):
            chat.publish(String(data=f'm{i}'))
        assert chat.wait_for_all_acked(Duration(seconds=10))
        output = stop(recorder, signal.SIGINT)
    finally:
        if recorder.poll() is None:
            recorder.kill()
            recorder.wait()
        for publisher in (clock, chat):
            if publisher is not None:
                node.destroy_publisher(publisher)
    assert recorder.returncode == 0, output
    messages = list(read_messages_rosbags(bag))
    assert [stamp for topic, _, stamp, _ in messages if topic == f'{NS}/chat'] == [5_000_000_250] * N
    clock_stamps = {stamp for topic, _, stamp, _ in messages if topic == '/clock'}
    assert clock_stamps == (set() if prefixes == f'[{NS}]' else {5_000_000_250})


def test_a_clock_before_the_epoch_does_not_move_the_log_time_and_is_still_recorded():
    """A negative log time would fail the bag's write and its close: the bag would stay unfinalised."""
    warnings = []
    topics = {'/clock': _Queue([(serialize_message(Clock(clock=Time(sec=1))), {'received_timestamp': 10}),
                                (serialize_message(Clock(clock=Time(sec=-1))), {'received_timestamp': 20})]),
              f'{NS}/a': _Queue([(b'after it', {'received_timestamp': 30})])}
    written = []
    logger = SimpleNamespace(warn=lambda text, **_: warnings.append(text))
    recorder = SimpleNamespace(_subscriptions_by_topic=topics, _clock_timing=None, _sim_time=True, _sim_time_ns=0,
                               _mirror=None, get_logger=lambda: logger,
                               _bag=SimpleNamespace(write=lambda topic, ns, raw: written.append((topic, ns, raw))))
    recorder._take_received = lambda: Recorder._take_received(recorder)
    Recorder._write_received(recorder)
    assert [(topic, ns) for topic, ns, _ in written] == [('/clock', 1_000_000_000), ('/clock', 1_000_000_000),
                                                         (f'{NS}/a', 1_000_000_000)]
    assert warnings and '-1.000 s' in warnings[0]
