"""The nodes' shared main(): a start-up error is one line and exit 2; an error while running keeps its traceback."""

import os
import subprocess
import sys

import pytest

NODE = '''
import sys
from rclpy.node import Node
from tactex_common.node_main import run_node

class Failing(Node):
    def __init__(self):
        super().__init__('failing')
        if sys.argv[1] == 'start':
            raise ValueError("parameter 'mesh' names no file")
        self.create_timer(0.01, self._tick)

    def _tick(self):
        raise ValueError('a bug while running')

run_node(Failing, args=[])
'''


@pytest.fixture
def domain():
    from tactex_common.domains import DomainLease
    lease = DomainLease()
    yield lease.domain_id
    lease.release()


def _run(when, domain_id):
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain_id), ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    return subprocess.run([sys.executable, '-c', NODE, when], capture_output=True, text=True, timeout=60, env=env)


def test_a_start_up_error_is_one_line_naming_the_node_and_exit_2(domain):
    result = _run('start', domain)
    assert result.returncode == 2
    assert result.stderr.strip() == "Failing: parameter 'mesh' names no file"


def test_an_error_while_running_is_not_taken_for_a_start_up_error(domain):
    result = _run('running', domain)
    assert result.returncode not in (0, 2)
    assert 'Traceback' in result.stderr and 'a bug while running' in result.stderr
