"""Bag recorder node: subscribes to every selected topic as it appears and writes the raw CDR to an MCAP bag.

The subscriptions belong to a hidden node that no executor spins, and a timer takes what they received every
``write_period``: an executor wakes up for every message, about 0.3 ms of CPU each on the 2-core machine, seven
per control step of a run (README, Lockstep).

With ``foxglove_port`` set it also mirrors every recorded message to a Foxglove WebSocket server (live view).
"""

import importlib
import signal

from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message
from rosgraph_msgs.msg import Clock as ClockMessage

from tactex_bringup.bag_io import BagWriter, build_typestore, topic_selected
from tactex_bringup.foxglove_bridge import FoxgloveMirror
from tactex_common.conversions import ns_from_time
from tactex_common.node_main import run_node
from tactex_common.parameters import declare

DEPTH = 1000      # messages a subscription holds between two takes (and at shutdown)
CLOCK_TOPIC = '/clock'
READER_NAME = '_recorder_reader'   # the hidden node of the subscriptions


def _message_class(msgtype):
    """Import the Python class of ``pkg/msg/Name``; None when it is not installed."""
    package, _, name = msgtype.rpartition('/')
    try:
        return getattr(importlib.import_module(package.replace('/', '.')), name)
    except (ImportError, AttributeError, ValueError):
        return None


def _subscription_qos(publishers):
    """QoS that matches every publisher: reliable unless all are best effort, transient local if all are."""
    best_effort = all(p.qos_profile.reliability == ReliabilityPolicy.BEST_EFFORT for p in publishers)
    latched = all(p.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL for p in publishers)
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST, depth=DEPTH,
        reliability=ReliabilityPolicy.BEST_EFFORT if best_effort else ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE)


def _offered_qos(publishers):
    """The publishers' QoS profiles in rosbag2's offered_qos_profiles form (rmw enum values)."""
    def span(duration):
        sec, nsec = divmod(duration.nanoseconds, 10**9)
        return {'sec': sec, 'nsec': nsec}
    return [{'history': q.history.value, 'depth': q.depth, 'reliability': q.reliability.value,
             'durability': q.durability.value, 'deadline': span(q.deadline), 'lifespan': span(q.lifespan),
             'liveliness': q.liveliness.value, 'liveliness_lease_duration': span(q.liveliness_lease_duration),
             'avoid_ros_namespace_conventions': q.avoid_ros_namespace_conventions}
            for q in (p.qos_profile for p in publishers)]


class Recorder(Node):
    """Records the selected topics of the graph into a new bag until shutdown."""

    def __init__(self):
        super().__init__('recorder')
        self._bag = None
        self._mirror = None
        bag_path = declare(self, 'bag_path', '', 'Bag directory to create; must not exist yet')
        period = declare(self, 'discovery_period', 0.1, 'Topic discovery period, wall clock [s]',
                         minimum=0.01, maximum=60.0)
        self._include_hidden = declare(self, 'include_hidden_topics', False,
                                       'Also record hidden topics (a name token starting with _)')
        self._prefixes = declare(self, 'topic_prefixes', ['/'],
                                 "Record topics under any of these absolute namespaces; '/' records all")
        foxglove_port = declare(self, 'foxglove_port', 0,
                                'Also serve the recorded topics live on this Foxglove WebSocket port '
                                '(127.0.0.1); 0 = off', minimum=0, maximum=65535)
        if not bag_path:
            raise ValueError("parameter 'bag_path' is required")
        if not self._prefixes or any(not prefix.startswith('/') for prefix in self._prefixes):
            raise ValueError(f"parameter 'topic_prefixes' = {self._prefixes!r}: each must start with '/'")
        write_period = declare(self, 'write_period', 0.05,
                               'How often the received messages are taken and written, wall clock [s]',
                               minimum=0.005, maximum=1.0)
        self._subscriptions_by_topic = {}
        self._skipped = set()
        self._sim_time = bool(self.get_parameter('use_sim_time').value)
        # The messages are stamped from the reader's own /clock (_write_received), not the node clock, whose /clock
        # subscription would wake this process once more every step: 0.3 ms of CPU per control step (session 26,
        # three alternating pairs). rclpy has no public call to stop it; the time source is Node's own attribute.
        self._time_source.detach_node()
        self._sim_time_ns = 0   # sim time of the last /clock received; 0 before the first, as a node clock has
        self._typestore = build_typestore()
        if foxglove_port:
            # Before the bag, so a port in use leaves no bag directory behind.
            mirror = FoxgloveMirror(name='tactex recorder')
            try:
                mirror.start(foxglove_port)
            except OSError as error:
                raise ValueError(f"parameter 'foxglove_port': {error}") from None
            self._mirror = mirror
        try:
            self._bag = BagWriter(bag_path, typestore=self._typestore)
        except FileExistsError as error:
            raise ValueError(f"parameter 'bag_path': {error}") from None
        finally:
            if self._bag is None:
                self._close_mirror()  # the constructor fails, so destroy_node will not run
        self._reader = Node(READER_NAME, context=self.context, namespace=self.get_namespace(),
                            use_global_arguments=False, enable_rosout=False, start_parameter_services=False)
        # With sim time and /clock not recorded, a subscription of its own times the messages.
        self._clock_timing = None
        if self._sim_time and not topic_selected(CLOCK_TOPIC, self._prefixes, self._include_hidden):
            self._clock_timing = self._reader.create_subscription(
                ClockMessage, CLOCK_TOPIC, _ignore,
                QoSProfile(depth=DEPTH, reliability=ReliabilityPolicy.BEST_EFFORT), raw=True)
        # Steady clock: with use_sim_time a ROS-time timer would only fire when /clock ticks.
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(period, self._discover, clock=steady)
        self.create_timer(write_period, self._write_received, clock=steady)
        self.get_logger().info(f'recording into {bag_path}')
        if self._mirror is not None:
            self.get_logger().info(f'serving Foxglove WebSocket on ws://localhost:{self._mirror.port}')

    def _discover(self):
        for topic, types in self.get_topic_names_and_types():
            if topic in self._subscriptions_by_topic or topic in self._skipped \
                    or not topic_selected(topic, self._prefixes, self._include_hidden):
                continue
            publishers = self.get_publishers_info_by_topic(topic)
            if not publishers:
                continue  # subscribe once a publisher exists, so its QoS can be matched
            self._start_recording(topic, types, publishers)

    def _start_recording(self, topic, types, publishers):
        msgtype = types[0]
        msg_class = _message_class(msgtype)
        if len(types) > 1 or msg_class is None \
                or not self._bag.add_topic(topic, msgtype, _offered_qos(publishers)):
            self._skipped.add(topic)
            reason = f'it has several types {types}' if len(types) > 1 else f'type {msgtype} is unknown'
            self.get_logger().warning(f'not recording {topic}: {reason}')
            return
        if self._mirror is not None:
            definition, _ = self._typestore.generate_msgdef(msgtype, ros_version=2)  # the bag knows it
            self._mirror.add_topic(topic, msgtype, definition)
        qos = _subscription_qos(publishers)
        self._subscriptions_by_topic[topic] = self._reader.create_subscription(
            msg_class, topic, _ignore, qos, raw=True)
        self.get_logger().info(f'recording {topic} [{msgtype}] {qos.reliability.name.lower()} '
                               f'{qos.durability.name.lower()}')

    def _write_received(self):
        """Write every message received since the last call in the order they arrived; return how many.

        Each is stamped as `ros2 bag record --use-sim-time` does: with use_sim_time the sim time of the last
        /clock received before it (a /clock before the epoch does not count), else its reception time (system
        clock).
        """
        received = self._take_received()
        for received_ns, topic, data, record in received:
            if topic == CLOCK_TOPIC and self._sim_time:
                clock_ns = _clock_ns(data)
                if clock_ns >= 0:
                    self._sim_time_ns = clock_ns
                else:  # before the epoch: no log time a bag can hold (the clock message itself is still kept)
                    self.get_logger().warn(f'a /clock of {clock_ns * 1e-9:.3f} s: its messages keep the last '
                                           'time', throttle_duration_sec=2.0)
            if not record:
                continue
            time_ns = self._sim_time_ns if self._sim_time else received_ns
            self._bag.write(topic, time_ns, data)
            if self._mirror is not None:
                self._mirror.log(topic, data, time_ns)
        return sum(record for *_, record in received)

    def _take_received(self):
        """(reception time [ns], topic, raw message, whether it is recorded) of everything the subscriptions
        hold, in the order of reception."""
        sources = [(topic, subscription, True) for topic, subscription in self._subscriptions_by_topic.items()
                   if topic != CLOCK_TOPIC]
        # /clock is taken last: a message that arrives while the others are taken then finds the /clock of its
        # step (the sim publishes it first) among the taken ones, instead of being stamped with the step before.
        clock = self._subscriptions_by_topic.get(CLOCK_TOPIC)
        if clock is not None:
            sources.append((CLOCK_TOPIC, clock, True))
        elif self._clock_timing is not None:
            sources.append((CLOCK_TOPIC, self._clock_timing, False))
        received = []
        for topic, subscription, record in sources:
            with subscription.handle:
                while (taken := subscription.handle.take_message(subscription.msg_type, True)) is not None:
                    data, info = taken
                    received.append((info['received_timestamp'], topic, data, record))
        received.sort(key=lambda entry: entry[0])
        return received

    def _close_mirror(self):
        mirror, self._mirror = self._mirror, None
        if mirror is not None:
            mirror.close()

    def destroy_node(self):
        """Finalise the bag (summary, metadata.yaml), stop the Foxglove server, then destroy the node."""
        try:
            summary = self._close_bag()
        finally:
            self._close_mirror()
        self._reader.destroy_node()
        super().destroy_node()
        # Logged after destruction, when the node's /rosout publisher is gone: after a signal its
        # context is shut down and publishing the log to /rosout would fail.
        if summary:
            self.get_logger().info(summary)

    def _close_bag(self):
        """Drain the queues into the bag and close it; return the summary line (None without a bag)."""
        summary = None
        if self._bag is not None:
            # A second Ctrl-C (a terminal signals the whole process group, then the orchestrator stops its
            # children) must not interrupt writing the summary and metadata.yaml.
            signal.signal(signal.SIGINT, signal.SIG_IGN)
            signal.signal(signal.SIGTERM, signal.SIG_IGN)
            try:
                drained = self._write_received()
            finally:
                counts = self._bag.message_counts()
                self._bag.close()
            summary = (f'closed {self._bag.path}: {sum(counts.values())} messages on {len(counts)} topics '
                       f'({drained} taken from the queues at shutdown)')
            self._bag = None
        return summary


def _ignore(_message):
    """The callback of a subscription that is only ever taken from, never spun."""


def _clock_ns(data):
    """The time [ns] in a serialised rosgraph_msgs/Clock."""
    return ns_from_time(deserialize_message(data, ClockMessage).clock)


def main(args=None):
    """Run the recorder until shutdown (SIGINT or SIGTERM), then close the bag."""
    run_node(Recorder, args)


if __name__ == '__main__':
    main()
