"""The Jazzy ``main()`` form shared by every tactex node."""

import signal
import sys

import rclpy
from rclpy._rclpy_pybind11 import RCLError
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.signals import SignalHandlerOptions

# How often a node that defers signals looks at its stop flag while idle [s].
_STOP_POLL_PERIOD = 0.05


def run_node(node_class, args=None, *, finish_callbacks_on_signal=False):
    """Init rclpy, spin one instance of ``node_class`` until shutdown, then clean up.

    A node that cannot start (bad parameter, missing file) raises ``ValueError`` or ``FileNotFoundError``
    from its constructor; that is reported in one line and the process exits with status 2, as is a
    parameter file rcl cannot parse.

    With ``finish_callbacks_on_signal`` SIGINT and SIGTERM only set a stop flag that is checked between
    callbacks. rclpy's own handlers raise ``KeyboardInterrupt`` wherever the interpreter happens to be, which
    may be after the executor took a message and before its callback ran: the message would be lost. The
    recorder must never lose one.
    """
    stop_requested = []
    try:
        if finish_callbacks_on_signal:
            rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
            for signum in (signal.SIGINT, signal.SIGTERM):
                signal.signal(signum, lambda *_: stop_requested.append(True))
        else:
            rclpy.init(args=args)
    except RCLError as error:  # e.g. a malformed --params-file
        print(f'{node_class.__name__}: {error}', file=sys.stderr)
        sys.exit(2)
    node = None
    try:
        node = node_class()
        executor = SingleThreadedExecutor()
        executor.add_node(node)
        if finish_callbacks_on_signal:
            while not stop_requested and rclpy.ok():
                executor.spin_once(timeout_sec=_STOP_POLL_PERIOD)
        else:
            executor.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except (ValueError, FileNotFoundError) as error:
        print(f'{node_class.__name__}: {error}', file=sys.stderr)
        sys.exit(2)
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
