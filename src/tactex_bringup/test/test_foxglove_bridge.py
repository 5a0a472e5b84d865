"""Live view: FoxgloveMirror speaks the Foxglove WebSocket protocol, and the recorder serves it on foxglove_port.

The client is a minimal RFC 6455 one over a raw socket (no websocket package in the venv): HTTP upgrade with
the Foxglove subprotocols, unmasked server frames, masked client frames.
"""

import base64
import hashlib
import json
import os
import signal
import socket
import struct
import subprocess
import sys
import time

import pytest

from tactex_bringup.bag_io import build_typestore
from tactex_bringup.foxglove_bridge import FoxgloveMirror
from tactex_common.domains import DomainLease, ros_environment

SUBPROTOCOLS = ('foxglove.sdk.v1', 'foxglove.websocket.v1')
WS_GUID = '258EAFA5-E914-47DA-95CA-C5AB0DC85B11'
TIMEOUT = 10.0


def free_port():
    with socket.socket() as sock:
        sock.bind(('127.0.0.1', 0))
        return sock.getsockname()[1]


class FoxgloveClient:
    """Just enough of a WebSocket client for the Foxglove protocol's control and message-data frames."""

    def __init__(self, port):
        self.sock = socket.create_connection(('127.0.0.1', port), timeout=TIMEOUT)
        key = base64.b64encode(os.urandom(16)).decode()
        self.sock.sendall((f'GET / HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\nUpgrade: websocket\r\n'
                           f'Connection: Upgrade\r\nSec-WebSocket-Key: {key}\r\nSec-WebSocket-Version: 13\r\n'
                           f'Sec-WebSocket-Protocol: {", ".join(SUBPROTOCOLS)}\r\n\r\n').encode())
        self.buffer = b''
        while b'\r\n\r\n' not in self.buffer:
            self._receive()
        head, self.buffer = self.buffer.split(b'\r\n\r\n', 1)
        lines = head.decode().split('\r\n')
        assert lines[0].split()[1] == '101', lines[0]
        headers = {name.strip().lower(): value.strip() for name, value in (line.split(':', 1) for line in lines[1:])}
        accept = base64.b64encode(hashlib.sha1((key + WS_GUID).encode()).digest()).decode()
        assert headers['sec-websocket-accept'] == accept
        assert headers['sec-websocket-protocol'] in SUBPROTOCOLS

    def _receive(self):
        chunk = self.sock.recv(65536)
        if not chunk:
            raise ConnectionError('server closed the connection')
        self.buffer += chunk

    def _take(self, count):
        while len(self.buffer) < count:
            self._receive()
        data, self.buffer = self.buffer[:count], self.buffer[count:]
        return data

    def frame(self):
        """The next complete message as (opcode, payload); fragments are joined."""
        opcode, payload = None, b''
        while True:
            first, second = self._take(2)
            assert not second & 0x80, 'server frames are never masked'
            length = second & 0x7F
            if length == 126:
                length, = struct.unpack('!H', self._take(2))
            elif length == 127:
                length, = struct.unpack('!Q', self._take(8))
            data = self._take(length)
            if first & 0x0F == 0x8:
                raise ConnectionError(f'server sent close {data!r}')
            if first & 0x0F in (0x9, 0xA):  # ping / pong: not part of the message stream
                continue
            opcode = opcode if first & 0x0F == 0 else first & 0x0F
            payload += data
            if first & 0x80:
                return opcode, payload

    def json_op(self, op):
        """The next text message with this ``op``, skipping others (status, time ...)."""
        while True:
            opcode, payload = self.frame()
            if opcode == 0x1 and (message := json.loads(payload))['op'] == op:
                return message

    def send_json(self, message):
        payload = json.dumps(message).encode()
        assert len(payload) < 126
        mask = os.urandom(4)
        self.sock.sendall(bytes([0x81, 0x80 | len(payload)]) + mask
                          + bytes(b ^ mask[i % 4] for i, b in enumerate(payload)))

    def message_data(self):
        """The next binary message-data frame as (subscription id, log time ns, payload)."""
        while True:
            opcode, payload = self.frame()
            if opcode == 0x2 and payload[0] == 0x01:
                subscription, log_time = struct.unpack_from('<IQ', payload, 1)
                return subscription, log_time, payload[13:]

    def close(self):
        self.sock.close()


def wait_refused(port):
    """Wait until nothing listens on ``port`` any more (the SDK stops its listener asynchronously)."""
    deadline = time.monotonic() + TIMEOUT
    while True:
        try:
            socket.create_connection(('127.0.0.1', port), timeout=TIMEOUT).close()
        except ConnectionRefusedError:
            return
        except ConnectionResetError:
            pass  # a listener that is closing accepted and dropped the connection
        assert time.monotonic() < deadline, f'port {port} still accepts connections'
        time.sleep(0.05)


def channels_by_topic(client, topics):
    """Read advertise messages until every topic in ``topics`` was advertised."""
    channels = {}
    while not set(topics) <= set(channels):
        for channel in client.json_op('advertise')['channels']:
            channels[channel['topic']] = channel
    return channels


def joint_state(typestore, position):
    JointState = typestore.types['sensor_msgs/msg/JointState']
    Header = typestore.types['std_msgs/msg/Header']
    Time = typestore.types['builtin_interfaces/msg/Time']
    import numpy as np
    return JointState(header=Header(stamp=Time(sec=3, nanosec=40_000_000), frame_id='world'),
                      name=['wrist_x', 'index_pip'], position=np.array(position, dtype=np.float64),
                      velocity=np.zeros(2), effort=np.zeros(0))


def receive_logged(client, log, subscription):
    """Log until the subscription is active on the server (it is asynchronous), return the first delivery."""
    deadline = time.monotonic() + TIMEOUT
    client.sock.settimeout(0.2)
    try:
        while True:
            assert time.monotonic() < deadline, 'no message data after subscribing'
            log()
            try:
                received = client.message_data()
            except TimeoutError:
                continue
            assert received[0] == subscription
            return received
    finally:
        client.sock.settimeout(TIMEOUT)


@pytest.fixture(scope='module')
def typestore():
    return build_typestore()


def test_mirror_advertises_and_streams_cdr(typestore):
    msgtype = 'sensor_msgs/msg/JointState'
    definition, _ = typestore.generate_msgdef(msgtype, ros_version=2)
    assert 'MSG: std_msgs/Header' in definition  # the full definition, nested types included
    data = bytes(typestore.serialize_cdr(joint_state(typestore, [0.25, -1.5]), msgtype))
    port = free_port()
    mirror = FoxgloveMirror()
    assert mirror.start(port) == port == mirror.port
    try:
        mirror.add_topic('/tactex/joint_states', msgtype, definition)
        mirror.log('/tactex/joint_states', data, 1_000)  # no client yet: nothing to send, no error
        with pytest.raises(ValueError, match='added already'):
            mirror.add_topic('/tactex/joint_states', msgtype, definition)
        client = FoxgloveClient(port)
        try:
            info = client.json_op('serverInfo')
            assert info['name'] == 'tactex'
            channel = channels_by_topic(client, ['/tactex/joint_states'])['/tactex/joint_states']
            assert channel['encoding'] == 'cdr'
            assert channel['schemaName'] == msgtype
            assert channel['schemaEncoding'] == 'ros2msg'
            assert channel['schema'] == definition
            client.send_json({'op': 'subscribe', 'subscriptions': [{'id': 7, 'channelId': channel['id']}]})
            _, log_time, payload = receive_logged(
                client, lambda: mirror.log('/tactex/joint_states', data, 3_040_000_000), 7)
            assert log_time == 3_040_000_000
            assert payload == data
            decoded = typestore.deserialize_cdr(payload, msgtype)
            assert list(decoded.name) == ['wrist_x', 'index_pip'] and list(decoded.position) == [0.25, -1.5]
        finally:
            client.close()
    finally:
        mirror.close()
    mirror.close()  # idempotent
    mirror.log('/tactex/joint_states', data, 0)  # after close: ignored
    assert mirror.port is None
    wait_refused(port)


def test_mirror_port_in_use_names_the_port():
    with socket.socket() as blocker:
        blocker.bind(('127.0.0.1', 0))
        blocker.listen()
        port = blocker.getsockname()[1]
        mirror = FoxgloveMirror()
        with pytest.raises(OSError, match=f'127.0.0.1:{port}'):
            mirror.start(port)
        assert mirror.port is None
        mirror.close()


# --- the recorder process with foxglove_port ---------------------------------------------------------------

NS = '/fox'
LEASE = DomainLease()  # this module's own ROS domain while the test process runs
ROS_ENV = ros_environment(LEASE.domain_id)


def start_recorder(bag, port):
    return subprocess.Popen([sys.executable, '-m', 'tactex_bringup.recorder_node', '--ros-args',
                             '-p', f'bag_path:={bag}', '-p', f'foxglove_port:={port}',
                             '-p', f'topic_prefixes:=["{NS}"]', '-r', f'__ns:={NS}'],
                            env=ROS_ENV, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            text=True)


def finish(process, sig=signal.SIGINT):
    if process.poll() is None:
        process.send_signal(sig)
    try:
        output, _ = process.communicate(timeout=20)
    except subprocess.TimeoutExpired:
        process.kill()
        output, _ = process.communicate()
    return process.returncode, output


def test_recorder_port_in_use_exits_2_naming_the_port(tmp_path):
    with socket.socket() as blocker:
        blocker.bind(('127.0.0.1', 0))
        blocker.listen()
        port = blocker.getsockname()[1]
        recorder = start_recorder(tmp_path / 'bag', port)
        try:
            code, output = recorder.wait(timeout=30), recorder.stdout.read()
        finally:
            finish(recorder)
    assert code == 2, output
    errors = [line for line in output.splitlines() if 'foxglove_port' in line]
    assert len(errors) == 1 and str(port) in errors[0] and 'Traceback' not in output, output
    assert not (tmp_path / 'bag').exists()  # checked before the bag is created


def test_recorder_serves_recorded_topics_live(tmp_path, monkeypatch):
    import rclpy
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    from rclpy.signals import SignalHandlerOptions
    from std_msgs.msg import String

    from tactex_bringup.bag_io import read_messages_rosbags

    for name, value in ROS_ENV.items():
        monkeypatch.setenv(name, value)
    # No rclpy signal handlers in the test process, so Ctrl-C and SIGTERM still reach pytest.
    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
    port = free_port()
    sent = []

    def publish():
        sent.append(f'hello foxglove {len(sent)}')
        publisher.publish(String(data=sent[-1]))

    node = recorder = client = None
    try:
        node = rclpy.create_node('foxglove_test', namespace=NS)
        qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
        publisher = node.create_publisher(String, 'chatter', qos)
        recorder = start_recorder(tmp_path / 'bag', port)
        deadline = time.monotonic() + 30
        while publisher.get_subscription_count() == 0:  # the recorder subscribes once it discovered us
            assert recorder.poll() is None and time.monotonic() < deadline, finish(recorder)
            time.sleep(0.05)
        client = FoxgloveClient(port)
        channel = channels_by_topic(client, [f'{NS}/chatter'])[f'{NS}/chatter']
        assert (channel['encoding'], channel['schemaName'], channel['schemaEncoding']) == \
            ('cdr', 'std_msgs/msg/String', 'ros2msg')
        assert channel['schema'].strip() == 'string data'
        client.send_json({'op': 'subscribe', 'subscriptions': [{'id': 1, 'channelId': channel['id']}]})
        _, log_time, payload = receive_logged(client, publish, 1)
        text = build_typestore().deserialize_cdr(payload, 'std_msgs/msg/String').data
        assert text in sent
        client.close()
        client = None
        code, output = finish(recorder)
        assert code == 0, output
        wait_refused(port)  # the server stopped with the node
        recorded = {message.data: stamp for topic, _, stamp, message in read_messages_rosbags(tmp_path / 'bag')
                    if topic == f'{NS}/chatter'}
        assert recorded[text] == log_time  # the live view is stamped like the bag
    finally:
        if client is not None:
            client.close()
        if recorder is not None:
            finish(recorder)
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
