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

from tactex_bringup.bag_io import reading

# Per-process infrastructure: republishing them would mix another graph's logs and parameter events into this
# one; /clock is generated from the log times instead.
NOT_REPLAYED = ('/clock', '/rosout', '/parameter_events')
CLOCK = '/clock'
# Speed factors beside 0 (as fast as possible): a slower one would stretch a minute of bag beyond 16 hours (a far
# slower one overflows time.sleep), a faster one is as fast as possible anyway.
MIN_RATE, MAX_RATE = 1e-3, 1e3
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


def check_rate(rate):
    """Return ``rate`` when it is 0 or in [MIN_RATE, MAX_RATE]; ReplayError naming --rate otherwise."""
    if not (rate == 0 or MIN_RATE <= rate <= MAX_RATE):
        raise ReplayError(f'--rate must be 0 (as fast as possible) or in [{MIN_RATE:g}, {MAX_RATE:g}], got {rate}')
    return rate


def bag_namespace(topics):
    """The namespace shared by the bag's own topics (all but NOT_REPLAYED), e.g. ``/tactex``; ``/`` if none."""
    spaces = [topic.split('/')[1:-1] for topic in topics if topic not in NOT_REPLAYED]
    if not spaces:
        return '/'
    return '/' + '/'.join(os.path.commonprefix(spaces))


def topic_map(topics, selected=None, namespace=None):
    """``{bag topic: topic to publish on}`` of the replayed topics.

    ``selected`` names topics absolutely (``/tactex/contacts``) or relative to the bag's namespace
    (``contacts``); None replays every topic but NOT_REPLAYED. ``namespace`` moves the bag's namespace, which
    holds every replayed topic, to another one (``/tactex/contacts`` -> ``/replay/contacts``).
    Raises ReplayError naming a selected topic that is in NOT_REPLAYED or not in the bag.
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
            if topic in NOT_REPLAYED:
                raise ReplayError(f'topic {topic} is never replayed ({", ".join(NOT_REPLAYED)} are not; the '
                                  '/clock published is made from the log times)')
            if topic not in topics:
                raise ReplayError(f'topic {name} is not in the bag (it has {", ".join(sorted(topics))})')
            chosen.append(topic)
    if namespace is None:
        return {topic: topic for topic in chosen}
    target = '/' + namespace.strip('/') if namespace.strip('/') else ''
    return {topic: target + topic[len(source):] for topic in chosen}


def plan(messages, topics, rate):
    """Turn ``(topic, log_time_ns, data)`` messages (in log time order) into Events of one pass.

    Only topics in ``topics`` ({bag topic: target}) are kept, renamed. A /clock tick precedes the first
    message of every new log time, so a subscriber's sim time has reached a message's time when it
    arrives. ``due`` is the log time since the first message divided by ``rate``; rate 0 means all at 0.
    """
    check_rate(rate)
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
    """``({topic: msgtype}, {topic: message count}, messages)`` of a closed bag, where ``messages(topics)`` yields
    ``(topic, log_time, cdr)`` of those topics alone, in log order.

    Raises ReplayError naming the path when it is no rosbag2 bag (a damaged one needs ``tactex bag repair``) and
    BagError naming it when its metadata or messages cannot be read.
    """
    path = Path(path)
    if not (path / 'metadata.yaml').is_file():
        hint = ' (a damaged bag: run `tactex bag repair` first)' if any(path.glob('*.mcap')) else ''
        raise ReplayError(f'{path}: no metadata.yaml, not a rosbag2 bag{hint}')
    with reading(path), Reader(path) as reader:
        types = {c.topic: c.msgtype for c in reader.connections}
        counts = dict.fromkeys(types, 0)
        for connection in reader.connections:
            counts[connection.topic] += connection.msgcount

    def messages(topics):
        with reading(path), Reader(path) as reader:
            connections = [c for c in reader.connections if c.topic in topics]
            if not connections:
                return  # rosbags reads every topic when given no connections
            for connection, log_time, data in reader.messages(connections=connections):
                yield connection.topic, log_time, bytes(data)
    return types, counts, messages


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
    check_rate(rate)
    types, counts, messages = read_bag(path)
    mapping = topic_map(types, topics, namespace)
    if not sum(counts[topic] for topic in mapping):
        raise ReplayError(f'{path}: no message on {", ".join(mapping) or "any topic to replay"}; nothing to replay')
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
            sent = run_paced(plan(messages(mapping), mapping, rate), publish)
            if not (loop and sent):  # a pass that sent nothing (metadata.yaml counts what the file lacks) would spin
                break
        for publisher in (clock, *publishers.values()):
            publisher.wait_for_all_acked(Duration(seconds=ack_timeout))
        log(f'replayed {published} messages')
        return published
    finally:
        node.destroy_node()
        rclpy.try_shutdown(context=context)
