"""A user's own nodes and the graph: a held graph in a chosen ROS domain, and the Python example."""

import json
import os
from pathlib import Path
import re
import signal
import subprocess
import sys
import time

import psutil
import pytest
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node

from tactex_bringup.bag_io import read_messages_rosbags
from tactex_common.domains import DomainLease
from tactex_interfaces.srv import GetGraspAffordances

REPO = Path(__file__).resolve().parents[1]
ENV = dict(os.environ, AMENT_PREFIX_PATH=sys.prefix, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')


def free_domain():
    """A domain no tactex run holds now (given back at once, for the run under test to take)."""
    with DomainLease() as lease:
        return lease.domain_id


def final_cloud_width(bag):
    """Points of the last contact_cloud the bag recorded."""
    return [msg for topic, _, _, msg in read_messages_rosbags(bag) if topic == '/tactex/contact_cloud'][-1].width


def ask_for_grasps(domain_id, namespace='/tactex', timeout=30.0):
    """Call get_grasp_affordances with an empty request (the latest contact_cloud) from a node in ``domain_id``."""
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=domain_id)
    node = Node('test_client', namespace=namespace, context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    try:
        client = node.create_client(GetGraspAffordances, 'get_grasp_affordances')
        assert client.wait_for_service(timeout_sec=timeout)
        future = client.call_async(GetGraspAffordances.Request())
        executor.spin_until_future_complete(future, timeout_sec=timeout)
        assert future.done()
        return future.result()
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown(context=context)


def start_held(tmp_path, domain_id):
    """Start `tactex explore --hold` of a short box run in ``domain_id``; return the CLI once the graph is held."""
    cli = subprocess.Popen([sys.executable, '-m', 'tactex_bringup.cli', 'explore', '--object', 'box',
                            '--sim-time', '4', '--seed', '2', '--bag', str(tmp_path / 'bag'), '--summary',
                            str(tmp_path / 'summary.json'), '--domain-id', str(domain_id), '--hold',
                            '--no-progress'], env=ENV, cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                           text=True, start_new_session=True)
    deadline, lines = time.monotonic() + 180, []
    while not any('graph up' in line for line in lines):
        line = cli.stdout.readline()
        if not line or time.monotonic() > deadline:
            cli.kill()
            pytest.fail(''.join(lines) + cli.communicate()[1])
        lines.append(line)
    assert f'ROS_DOMAIN_ID={domain_id}' in lines[-1] and '/tactex/get_grasp_affordances' in lines[-1]
    return cli


def _terminal_ctrl_c(cli):
    os.killpg(cli.pid, signal.SIGINT)  # what a terminal's Ctrl-C does: the whole foreground group


@pytest.mark.timeout(300)
@pytest.mark.parametrize('stop', [_terminal_ctrl_c, lambda cli: cli.send_signal(signal.SIGTERM)],
                         ids=['ctrl-c', 'sigterm'])
def test_a_held_graph_in_the_chosen_domain_answers_on_its_final_point_set_until_stopped(tmp_path, stop):
    domain_id = free_domain()
    cli = start_held(tmp_path, domain_id)
    try:
        time.sleep(2.0)  # held: the graph stays up after its exploration
        assert cli.poll() is None
        response = ask_for_grasps(domain_id)
        stop(cli)
        out, err = cli.communicate(timeout=60)
    finally:
        if cli.poll() is None:
            cli.kill()
    assert cli.returncode == 0, err
    assert 'graph stopped' in out
    summary = json.loads((tmp_path / 'summary.json').read_text())
    assert summary['termination'] == 'time_budget'
    assert response.success
    assert response.point_count == summary['contacts'] == final_cloud_width(tmp_path / 'bag') > 0


@pytest.mark.timeout(300)
def test_a_node_that_dies_while_held_stops_the_graph_and_the_summary_is_still_written(tmp_path):
    cli = start_held(tmp_path, free_domain())
    try:
        grasp = [p for p in psutil.Process(cli.pid).children() if 'tactex_grasp.grasp_node' in ' '.join(p.cmdline())]
        assert len(grasp) == 1
        grasp[0].kill()
        _, err = cli.communicate(timeout=60)
    finally:
        if cli.poll() is None:
            cli.kill()
    assert cli.returncode == 1 and "node 'grasp' was killed by SIGKILL" in err
    assert json.loads((tmp_path / 'summary.json').read_text())['contacts'] == final_cloud_width(tmp_path / 'bag')


def test_a_domain_another_run_holds_is_refused_naming_it(run_tactex, tmp_path):
    with DomainLease() as lease:
        result = run_tactex('explore', '--domain-id', str(lease.domain_id), '--sim-time', '1', '--bag',
                            str(tmp_path / 'bag'), '--no-progress', timeout=120)
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and f'ROS_DOMAIN_ID {lease.domain_id} is held by another tactex run' in lines[0]
    assert not (tmp_path / 'bag').exists()


def test_a_domain_id_out_of_range_is_a_usage_error(run_tactex):
    result = run_tactex('explore', '--domain-id', '150', timeout=60)
    assert result.returncode == 2 and '--domain-id' in result.stderr and '150' in result.stderr


@pytest.mark.timeout(300)
def test_the_python_example_explores_and_ranks_the_final_point_set_from_its_own_node(tmp_path):
    bag = tmp_path / 'bag'
    result = subprocess.run([sys.executable, 'examples/explore_and_grasp.py', '--object', 'box', '--sim-time', '4',
                             '--bag', str(bag)], env=ENV, cwd=REPO, capture_output=True, text=True, timeout=240)
    assert result.returncode == 0, result.stderr + result.stdout
    points = int(re.search(r'of (\d+) points', result.stdout).group(1))
    assert points == json.loads((bag / 'summary.json').read_text())['contacts'] == final_cloud_width(bag) > 0
