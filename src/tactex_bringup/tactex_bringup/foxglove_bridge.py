"""Live view: mirror serialized ROS 2 messages to a Foxglove WebSocket server (foxglove-sdk), without rclpy.

Each mirrored topic becomes a Foxglove channel of the same name with ``cdr`` message encoding and a ``ros2msg``
schema holding the full message definition (the text rosbag2 writes into a bag), so the Foxglove app decodes the
exact wire bytes itself. Connect with Open connection -> Foxglove WebSocket -> ``ws://localhost:PORT``.
"""


class FoxgloveMirror:
    """A Foxglove WebSocket server plus one CDR channel per added topic.

    The channels live in a private ``foxglove.Context``, so several mirrors (or other foxglove users in the
    same process) never share topics or sinks. Messages are only sent to connected clients that subscribed to
    the channel; without clients :meth:`log` costs almost nothing. Not latched: a client sees what is logged
    after it subscribed.
    """

    def __init__(self, name='tactex'):
        self._name = name
        self._context = None
        self._server = None
        self._channels = {}

    @property
    def port(self):
        """The port the server listens on (the chosen one when started with port 0); None when not serving."""
        return self._server.port if self._server is not None else None

    def start(self, port, host='127.0.0.1'):
        """Serve on ``host:port`` (port 0 picks a free one); raise ``OSError`` naming the port if that fails."""
        if self._server is not None:
            raise RuntimeError(f'Foxglove server already serving on port {self.port}')
        import foxglove  # here, so a recorder without live view does not load the SDK
        self._context = foxglove.Context()
        try:
            self._server = foxglove.start_server(name=self._name, host=host, port=port, context=self._context)
        except RuntimeError as error:  # the SDK's FoxgloveError, e.g. "Failed to bind port: Address in use"
            self._context = None
            raise OSError(f'cannot serve the Foxglove WebSocket on {host}:{port}: {error}') from None
        return self.port

    def add_topic(self, topic, msgtype, definition):
        """Advertise ``topic`` of ``msgtype`` (``pkg/msg/Name``) whose full ``ros2msg`` definition is given."""
        if self._server is None:
            raise RuntimeError('FoxgloveMirror.add_topic before start()')
        if topic in self._channels:
            raise ValueError(f'topic {topic} was added already')
        import foxglove
        schema = foxglove.Schema(name=msgtype, encoding='ros2msg', data=definition.encode())
        self._channels[topic] = foxglove.Channel(topic, schema=schema, message_encoding='cdr',
                                                 context=self._context)

    def log(self, topic, data, time_ns):
        """Send one serialized CDR message (exact wire bytes) of an added topic, stamped ``time_ns``.

        After :meth:`close` this does nothing (messages drained at shutdown may still arrive).
        """
        if self._server is None:
            return
        self._channels[topic].log(bytes(data), log_time=int(time_ns))

    def close(self):
        """Unadvertise every channel and stop the server (its listener closes moments later); idempotent."""
        server, self._server = self._server, None
        channels, self._channels = self._channels, {}
        try:
            for channel in channels.values():
                channel.close()
        finally:
            if server is not None:
                server.stop()
            self._context = None
