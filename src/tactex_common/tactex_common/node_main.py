"""The Jazzy ``main()`` form shared by every tactex node."""

import signal
import sys

import rclpy
from rclpy._rclpy_pybind11 import RCLError
from rclpy.executors import ExternalShutdownException
from rclpy.experimental.events_executor import EventsExecutor
from rclpy.signals import SignalHandlerOptions

from tactex_common.parameters import refuse_undeclared_overrides

# How often an idle node looks at its stop flag [s]: the latency of a stop by SIGINT/SIGTERM.
_STOP_POLL_PERIOD = 0.05


def run_node(node_class, args=None):
    """Init rclpy, spin one instance of ``node_class`` until SIGINT/SIGTERM or shutdown, then clean up.

    A signal only sets a stop flag that is checked between callbacks. rclpy's own handlers shut the context
    down and raise ``KeyboardInterrupt`` wherever the interpreter happens to be: in the middle of a
    callback, whose next publish then fails (the node exits with an error instead of stopping), or after
    the executor took a message and before its callback ran (the recorder would lose it).

    A node that cannot start (bad parameter, missing file) raises ``ValueError`` or ``FileNotFoundError``
    from its constructor; that is reported in one line and the process exits with status 2, as are a
    parameter file rcl cannot parse and a parameter the node does not declare.

    The executor is rclpy's events executor (C++ dispatch): in a 30 s exploration it cut the recorder's CPU
    time from 4 s to 1 s and the VMC and tactile nodes' by half: CPU left to the lockstep chain on 2 cores.
    """
    stop_requested = []
    for signum in (signal.SIGINT, signal.SIGTERM):  # before anything can take long: a stop during start-up too
        signal.signal(signum, lambda received, _frame: stop_requested.append(received))
    try:
        rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    except RCLError as error:  # e.g. a malformed --params-file
        print(f'{node_class.__name__}: {error}', file=sys.stderr)
        sys.exit(2)
    node = None
    try:
        try:
            node = node_class()
            refuse_undeclared_overrides(node)
        except (ValueError, FileNotFoundError) as error:  # only a start-up error; one while running is a bug
            print(f'{node_class.__name__}: {error}', file=sys.stderr)
            sys.exit(2)
        executor = EventsExecutor()
        executor.add_node(node)
        while not stop_requested and rclpy.ok():
            executor.spin_once(timeout_sec=_STOP_POLL_PERIOD)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
