"""Replay of a bag into a live graph: its messages (raw CDR) and a /clock from their log times.

The selection, renaming and pacing are pure functions (no rclpy), unit-tested without ROS; only
:func:`replay_bag` creates a node and publishers, importing rclpy when it is called.
"""

from dataclasses import dataclass
import importlib
import os
from pathlib import Path
import re
import time

from rosbags.rosbag2 import Reader
from rosbags.rosbag2.errors import ReaderError

# Per-process infrastructure: republishing them would mix another graph's logs and parameter events into this
# one; /clock is generated from the log times instead.
NOT_REPLAYED = ('/clock', '/rosout', '/parameter_events')
CLOCK = '/clock'
_NAMESPACE = re.compile(r'/?([A-Za-z][A-Za-z0-9_]*(/[A-Za-z][A-Za-z0-9_]*)*)?')


class ReplayError(ValueError):
    """The bag or the request cannot be replayed; the message names the input and why."""


@dataclass(frozen=True)
class Event:
    """One thing to publish: a /clock tick (``topic`` CLOCK, no data) or a message, due ``due`` s after the start."""

    due: float
    log_time: int
    topic: str
    data: bytes | None = None


def bag_namespace(topics):
    """The namespace shared by the bag's own topics (all but NOT_REPLAYED), e.g. ``/tactex``; ``/`` if none."""
    spaces = [topic.split('/')[1:-1] for topic in topics if topic not in NOT_REPLAYED]
    if not spaces:
        return '/'
    return '/' + '/'.join(os.path.commonprefix(spaces))


def topic_map(topics, selected=None, namespace=None):
    """``{bag topic: topic to publish on}`` of the replayed topics.

    ``selected`` names topics absolutely (``/tactex/contacts``) or relative to the bag's namespace
    (``contacts``); None replays every topic but NOT_REPLAYED. ``namespace`` moves the bag's namespace to
    another one (``/tactex/contacts`` -> ``/replay/contacts``); topics outside it keep their names.
    Raises ReplayError naming a selected topic the bag does not have.
    """
    if namespace is not None and not _NAMESPACE.fullmatch(namespace):
        raise ReplayError(f'--namespace {namespace!r} is not a ROS namespace (e.g. /replay)')
    source = bag_namespace(topics).rstrip('/')
    if selected is None:
        chosen = [topic for topic in topics if topic not in NOT_REPLAYED]
    else:
        chosen = []
        for name in selected:
            topic = name if name.startswith('/') else f'{source}/{name}'
            if topic not in topics:
                raise ReplayError(f'topic {name} is not in the bag (it has {", ".join(sorted(topics))})')
            chosen.append(topic)
    if namespace is None:
        return {topic: topic for topic in chosen}
    target = '/' + namespace.strip('/') if namespace.strip('/') else ''
    return {topic: (target + topic[len(source):] if topic.startswith(source + '/') else topic)
            for topic in chosen}


def plan(messages, topics, rate):
    """Turn ``(topic, log_time_ns, data)`` messages (in log time order) into Events of one pass.

    Only topics in ``topics`` ({bag topic: target}) are kept, renamed. A /clock tick precedes the first
    message of every new log time, so a subscriber's sim time has reached a message's time when it
    arrives. ``due`` is the log time since the first message divided by ``rate``; rate 0 means all at 0.
    """
    if rate < 0:
        raise ReplayError(f'--rate must be >= 0, got {rate}')
    first = last = None
    for topic, log_time, data in messages:
        if topic not in topics:
            continue
        if first is None:
            first = log_time
        due = (log_time - first) / 1e9 / rate if rate > 0 else 0.0
        if log_time != last:
            yield Event(due, log_time, CLOCK)
            last = log_time
        yield Event(due, log_time, topics[topic], data)


def run_paced(events, publish, now=time.monotonic, sleep=time.sleep):
    """Call ``publish(event)`` for each event, not before ``start + event.due`` on the ``now`` clock.

    A late event is published at once (no catching up by skipping); returns the number published.
    """
    start = now()
    count = 0
    for event in events:
        wait = start + event.due - now()
        if wait > 0:
            sleep(wait)
        publish(event)
        count += 1
    return count


def read_bag(path):
    """``({topic: msgtype}, messages())`` of a closed bag, where messages() yields ``(topic, log_time, cdr)``.

    Raises ReplayError naming the path when it is not a readable bag (a damaged one needs ``tactex bag repair``).
    """
    path = Path(path)
    if not (path / 'metadata.yaml').is_file():
        hint = ' (a damaged bag: run `tactex bag repair` first)' if any(path.glob('*.mcap')) else ''
        raise ReplayError(f'{path}: no metadata.yaml, not a rosbag2 bag{hint}')
    try:
        with Reader(path) as reader:
            types = {c.topic: c.msgtype for c in reader.connections}
    except ReaderError as error:
        raise ReplayError(f'{path}: {error}') from None

    def messages():
        try:
            with Reader(path) as reader:
                for connection, log_time, data in reader.messages():
                    yield connection.topic, log_time, bytes(data)
        except Exception as error:  # rosbags raises many kinds for damaged chunks  # noqa: BLE001
            raise ReplayError(f'{path}: cannot read its messages ({error})') from None
    return types, messages


def message_class(msgtype):
    """The Python class of ``pkg/msg/Name``; ReplayError when that package is not installed."""
    package, _, name = msgtype.rpartition('/')
    try:
        return getattr(importlib.import_module(package.replace('/', '.')), name)
    except (ImportError, AttributeError, ValueError):
        raise ReplayError(f'message type {msgtype} is not installed; cannot publish it') from None


def replay_bag(path, rate=1.0, namespace=None, topics=None, loop=False, log=print, ack_timeout=5.0,
               discovery_timeout=5.0):
    """Republish the bag at ``path`` with LOCKSTEP QoS and its own /clock until done (or forever with ``loop``).

    Before the first message it waits up to ``discovery_timeout`` s until every topic has a subscriber, so a
    live graph discovered late still gets the start of the bag. Each pass starts the clock again at the
    bag's first log time, as ``ros2 bag play --loop`` does. At the end it waits up to ``ack_timeout`` s for
    reliable subscribers to acknowledge, so the last messages are not lost. Returns the number of messages
    published (without /clock ticks).
    """
    types, messages = read_bag(path)
    mapping = topic_map(types, topics, namespace)
    classes = {topic: message_class(types[topic]) for topic in mapping}
    import rclpy
    from rclpy.duration import Duration
    from rclpy.signals import SignalHandlerOptions
    from rosgraph_msgs.msg import Clock
    from tactex_common.qos import LOCKSTEP

    context = rclpy.Context()
    # No rclpy signal handler: Ctrl-C stays a KeyboardInterrupt for the caller (the CLI exits 130).
    rclpy.init(context=context, signal_handler_options=SignalHandlerOptions.NO)
    node = rclpy.create_node('replay', context=context)
    try:
        clock = node.create_publisher(Clock, CLOCK, LOCKSTEP)
        publishers = {target: node.create_publisher(classes[topic], target, LOCKSTEP)
                      for topic, target in mapping.items()}
        published = 0

        def publish(event):
            nonlocal published
            if event.data is None:
                sec, nanosec = divmod(event.log_time, 10**9)
                msg = Clock()
                msg.clock.sec, msg.clock.nanosec = sec, nanosec
                clock.publish(msg)
            else:
                publishers[event.topic].publish(event.data)  # exact CDR bytes from the bag
                published += 1

        deadline = time.monotonic() + discovery_timeout
        while time.monotonic() < deadline and any(p.get_subscription_count() == 0 for p in publishers.values()):
            time.sleep(0.05)
        log(f'replaying {len(mapping)} topics of {path} at rate {rate or "max"}'
            + (f' into {namespace}' if namespace else ''))
        while True:
            run_paced(plan(messages(), mapping, rate), publish)
            if not loop:
                break
        for publisher in (clock, *publishers.values()):
            publisher.wait_for_all_acked(Duration(seconds=ack_timeout))
        log(f'replayed {published} messages')
        return published
    finally:
        node.destroy_node()
        rclpy.try_shutdown(context=context)
