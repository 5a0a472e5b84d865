"""The Jazzy ``main()`` form shared by every tactex node."""

import sys

import rclpy
from rclpy._rclpy_pybind11 import RCLError
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor


def run_node(node_class, args=None):
    """Init rclpy, spin one instance of ``node_class`` until shutdown, then clean up.

    A node that cannot start (bad parameter, missing file) raises ``ValueError`` or ``FileNotFoundError``
    from its constructor; that is reported in one line and the process exits with status 2, as is a
    parameter file rcl cannot parse.
    """
    try:
        rclpy.init(args=args)
    except RCLError as error:  # e.g. a malformed --params-file
        print(f'{node_class.__name__}: {error}', file=sys.stderr)
        sys.exit(2)
    node = None
    try:
        node = node_class()
        executor = SingleThreadedExecutor()
        executor.add_node(node)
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
