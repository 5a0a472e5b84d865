"""Test support shared by the packages' tests: one tactex node as its own process, served to a client node.

The node runs in a ROS domain leased for the test (this host only, ``DomainLease``) with its output in a
file, not a pipe (a node logging into a full pipe would block); the client node lives in a context of its
own, so it does not disturb a test process that uses rclpy otherwise.
"""

import contextlib
import subprocess
import sys
import tempfile
import time

import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node

from tactex_common.domains import DomainLease, ros_environment
from tactex_common.resend import resend_until_answered


@contextlib.contextmanager
def served_node(module, services, namespace='/t', ros_args=(), client_name='test_client',
                ready_timeout=60.0, exit_timeout=30.0):
    """Run ``python -m module`` under ``namespace`` and yield ``(process, executor, clients)`` once every
    service of ``services`` ({name: srv type}, relative to the namespace) answers; ``clients`` is keyed by name
    and its node is the executor's only node.

    Raises RuntimeError (with the node's output) when the node exits early and TimeoutError when a service
    does not appear within ``ready_timeout`` s. On exit the node is terminated and, if a request still being
    computed keeps it busy for ``exit_timeout`` s, killed, so no node outlives its test.
    """
    with DomainLease() as lease:  # released however the block ends
        env = ros_environment(lease.domain_id)
        log = tempfile.TemporaryFile()
        process = subprocess.Popen([sys.executable, '-m', module, '--ros-args', '-r', f'__ns:={namespace}',
                                    *ros_args], env=env, stdout=log, stderr=subprocess.STDOUT)
        context = rclpy.Context()
        rclpy.init(context=context, domain_id=lease.domain_id)
        node = Node(client_name, context=context)
        clients = {name: node.create_client(kind, f'{namespace}/{name}') for name, kind in services.items()}
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(node)
        try:
            deadline = time.monotonic() + ready_timeout
            for name, client in clients.items():
                while not client.wait_for_service(timeout_sec=0.5):
                    if process.poll() is not None:
                        log.seek(0)
                        raise RuntimeError(f'{module} exited with code {process.returncode}:\n'
                                           f'{log.read().decode(errors="replace")}')
                    if time.monotonic() > deadline:
                        raise TimeoutError(f'service {namespace}/{name} did not appear within {ready_timeout} s')
            yield process, executor, clients
        finally:
            executor.shutdown()
            node.destroy_node()
            rclpy.try_shutdown(context=context)
            process.terminate()
            try:
                process.wait(timeout=exit_timeout)
            except subprocess.TimeoutExpired:
                process.kill()
                process.wait()
            log.close()


def call(executor, client, request, timeout, resend_after=10.0):
    """Send ``request`` and spin ``executor`` until the response, sending it again every ``resend_after`` s
    (the first answer of a fresh node can be lost, resend.py); raise TimeoutError after ``timeout`` s."""
    def spin(period):
        executor.spin_once(timeout_sec=period)

    return resend_until_answered(lambda: client.call_async(request), spin, resend_after, timeout, client.srv_name)
