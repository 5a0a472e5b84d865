"""Fixtures shared by the tactex_bringup tests that talk to a recorder process over ROS."""

import pytest
import rclpy
from rclpy.signals import SignalHandlerOptions


@pytest.fixture(scope='module')
def node(request):
    """A node of the test process in the test module's ROS environment (``ROS_ENV``) and namespace (``NS``)."""
    module = request.module
    with pytest.MonkeyPatch.context() as patch:
        for name, value in module.ROS_ENV.items():
            patch.setenv(name, value)
        # No rclpy signal handlers in the test process, so Ctrl-C and SIGTERM still reach pytest.
        rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
        test_node = rclpy.create_node(f'{module.__name__.rsplit(".", 1)[-1]}_client', namespace=module.NS)
        yield test_node
        test_node.destroy_node()
        rclpy.try_shutdown()
