"""The real multi-process graph: explore briefly, then read the bag back with both readers."""

import json
import os
from pathlib import Path
import re
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from tactex_bringup.bag_io import read_messages_mcap, read_messages_rosbags
from tactex_common.conversions import cloud_from_msg
from tactex_field.field_node import SOURCES_DTYPE

GRAPH_TOPICS = {'/clock', '/tactex/joint_states', '/tactex/raw_contacts', '/tactex/contacts', '/tactex/contact_cloud',
                '/tactex/rcp_states', '/tactex/rcp_targets', '/tactex/joint_commands', '/tactex/field_sources',
                '/tactex/field_markers', '/tactex/exploration_status'}


def final_cloud(messages):
    """Points of the last contact_cloud in a bag's message stream."""
    clouds = [msg for topic, _, _, msg in messages if topic == '/tactex/contact_cloud']
    return clouds[-1]


@pytest.fixture(scope='module')
def short_run(tmp_path_factory, run_tactex):
    out = tmp_path_factory.mktemp('explore')
    result = run_tactex('explore', '--object', 'box', '--sim-time', '4', '--seed', '3', '--bag', str(out / 'bag'),
                    '--summary', str(out / 'summary.json'), '--no-progress')
    assert result.returncode == 0, result.stderr + result.stdout
    return out, json.loads((out / 'summary.json').read_text())


def test_summary_has_every_field(short_run):
    _, summary = short_run
    for key in ('object', 'seed', 'sim_time_s', 'wall_time_s', 'real_time_factor', 'contacts', 'coverage_5mm',
                'coverage_10mm', 'chamfer_contacts_to_surface_mm', 'bag', 'topics', 'object_mesh', 'object_scale',
                'object_pose'):
        assert key in summary
    assert summary['sim_time_s'] == pytest.approx(4.0)
    assert summary['contacts'] > 0
    assert 0.0 < summary['coverage_5mm'] <= summary['coverage_10mm'] <= 1.0
    assert summary['chamfer_contacts_to_surface_mm'] < 3.0  # contacts lie on the true surface
    assert Path(summary['object_mesh']).is_file()
    cpu = summary['cpu_ms_per_step']  # every node's CPU time during the exploration, per control step
    assert set(cpu) >= {'sim', 'tactile', 'field', 'vmc', 'recorder'} and min(cpu.values()) >= 0.0
    assert all(cpu[node] > 0 for node in ('sim', 'tactile', 'field', 'vmc'))  # the lockstep chain works each step


def test_bag_reads_back_with_rosbags_and_mcap(short_run):
    out, summary = short_run
    bag = out / 'bag'
    via_rosbags = list(read_messages_rosbags(bag))
    via_mcap = list(read_messages_mcap(bag))
    assert len(via_rosbags) == len(via_mcap) > 0
    topics = {topic for topic, *_ in via_rosbags}
    assert GRAPH_TOPICS <= topics
    assert {topic for topic, *_ in via_mcap} == topics
    for topic in GRAPH_TOPICS:
        assert summary['topics'][topic] > 0
    # custom types decode through both readers with their full definitions
    rosbags_contacts = [m for t, _, _, m in via_rosbags if t == '/tactex/contacts']
    mcap_contacts = [m for t, _, _, m in via_mcap if t == '/tactex/contacts']
    assert len(rosbags_contacts) == len(mcap_contacts) == summary['steps'] + 1
    assert list(rosbags_contacts[-1].sensor) == list(mcap_contacts[-1].sensor) != []
    # the last cloud in the bag is the set the summary scored
    cloud = final_cloud(via_rosbags)
    assert cloud.width == summary['contacts'] and summary['final_cloud_received'] is True
    # the field's last sources: attractive (positive charge) and, as the hand touched the box, repulsive
    sources = [m for t, _, _, m in via_rosbags if t == '/tactex/field_sources'][-1]
    charges = np.frombuffer(bytes(sources.data), dtype=SOURCES_DTYPE)['charge']
    assert summary['contacts'] > 0 and np.any(charges > 0) and np.any(charges < 0)


def test_the_recorded_commands_replay_the_run_exactly(short_run):
    from tactex_bringup.physics_replay import replay_physics
    out, summary = short_run
    replay = replay_physics(out / 'bag')  # from the parameter files the bag keeps in logs/
    assert replay['steps'] == summary['steps'] and replay['max_state_error'] == 0.0
    assert replay['compared_states'] == replay['steps']  # every replayed step met its recorded state
    assert replay['physics_ms_per_step'] > 0 and replay['real_time_factor'] > 0


def test_missing_object_file_is_one_line_and_exit_2(run_tactex):
    result = run_tactex('explore', '--object', '/nonexistent.obj', '--no-progress', timeout=60)
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and '/nonexistent.obj' in lines[0]


def test_bad_arguments_exit_2(run_tactex):
    result = run_tactex('explore', '--sim-time', '-3', timeout=60)
    assert result.returncode == 2 and 'sim-time' in result.stderr


def _wait_until_exploring(domain_id, timeout):
    """Whether an exploration_status of the exploring state arrives in ``domain_id`` within ``timeout`` s."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from tactex_common.qos import LOCKSTEP
    from tactex_interfaces.msg import ExplorationStatus
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=domain_id)
    try:
        node = rclpy.create_node('ctrl_c_watcher', context=context)
        states = []
        node.create_subscription(ExplorationStatus, '/tactex/exploration_status', lambda m: states.append(m.state),
                                 LOCKSTEP)
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(node)
        deadline = time.monotonic() + timeout
        while ExplorationStatus.EXPLORING not in states and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.2)
        executor.shutdown()
        node.destroy_node()
        return ExplorationStatus.EXPLORING in states
    finally:
        rclpy.try_shutdown(context=context)


@pytest.mark.parametrize('stop, code', [
    (lambda cli: os.killpg(cli.pid, signal.SIGINT), 130),  # what a terminal's Ctrl-C does: the whole foreground group
    (lambda cli: cli.send_signal(signal.SIGTERM), 143),    # a supervisor stopping the CLI alone
], ids=['ctrl-c', 'sigterm'])
def test_a_stop_signal_stops_every_process_and_finalises_the_bag(tmp_path, processes_of_session, monkeypatch, stop,
                                                                 code):
    from tactex_common.domains import DomainLease
    lease = DomainLease()  # a free domain for the run, so this test can watch it
    domain_id = lease.domain_id
    lease.release()
    bag = tmp_path / 'bag'
    env = dict(os.environ, AMENT_PREFIX_PATH=sys.prefix, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    monkeypatch.setenv('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    cli = subprocess.Popen([sys.executable, '-m', 'tactex_bringup.cli', 'explore', '--object', 'sphere',
                            '--sim-time', '600', '--bag', str(bag), '--no-progress', '--domain-id', str(domain_id)],
                           env=env, start_new_session=True, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    exploring = _wait_until_exploring(domain_id, timeout=90.0)
    time.sleep(1.0)  # let the exploration run
    stop(cli)
    _, stderr = cli.communicate(timeout=60)
    assert exploring, f'the exploration never started: {stderr}'
    assert cli.returncode == code, stderr
    time.sleep(0.5)
    assert processes_of_session(cli.pid) == []
    messages = list(read_messages_rosbags(bag))
    assert len(messages) == len(list(read_messages_mcap(bag))) > 0
    # Interrupted while exploring, not while starting up: the bag holds the loop's steps.
    assert any(topic == '/tactex/rcp_targets' for topic, _, _, _ in messages)
    assert (bag / 'logs' / 'field.log').is_file()  # the run was closed: its logs are kept in the bag


def test_sigterm_to_the_exploration_benchmark_stops_its_running_exploration_and_finalises_its_bag(
        tmp_path, processes_of_session):
    env = dict(os.environ, AMENT_PREFIX_PATH=sys.prefix, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    cli = subprocess.Popen([sys.executable, '-m', 'tactex_bringup.cli', 'bench', 'exploration', '--objects', 'sphere',
                            '--strategies', 'dpf', '--seeds', '1', '2', '--sim-time', '600', '--jobs', '1', '--out',
                            str(tmp_path / 'results')],
                           env=env, start_new_session=True, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    bag = tmp_path / 'runs' / 'sphere-dpf-seed1'
    deadline = time.monotonic() + 90
    while not list(bag.glob('*.mcap')) and time.monotonic() < deadline:  # the recorder has begun the bag
        time.sleep(0.2)
    time.sleep(3.0)  # let the exploration run
    cli.send_signal(signal.SIGTERM)
    _, stderr = cli.communicate(timeout=60)  # not the 600 s of sim time the run was asked for
    assert cli.returncode == 143, stderr
    assert 'terminated' in stderr
    time.sleep(0.5)
    assert processes_of_session(cli.pid) == []
    assert len(list(read_messages_rosbags(bag))) > 0  # finalised: rosbags reads it from its metadata
    assert (bag / 'logs' / 'field.log').is_file()
    assert not (tmp_path / 'runs' / 'sphere-dpf-seed2').exists()  # the queued run never started
    assert not (tmp_path / 'results' / 'exploration.json').exists()


@pytest.mark.slow
def test_receiver_acceptance_and_determinism(tmp_path, run_tactex):
    """Issue 2 acceptance: 60 s on the receiver, seed 1, twice."""
    clouds = []
    for attempt in range(2):
        result = run_tactex('explore', '--object', 'receiver', '--sim-time', '60', '--seed', '1', '--bag',
                            str(tmp_path / f'bag{attempt}'), '--summary', str(tmp_path / f's{attempt}.json'),
                            '--no-progress', timeout=900)
        assert result.returncode == 0, result.stderr
        summary = json.loads((tmp_path / f's{attempt}.json').read_text())
        assert summary['contacts'] >= 300
        assert summary['coverage_10mm'] >= 0.5
        # real_time_factor depends on the machine's load: `make bench` measures it, not this test
        clouds.append(cloud_from_msg(final_cloud(read_messages_rosbags(tmp_path / f'bag{attempt}'))))
    for first, second in zip(*clouds):
        np.testing.assert_array_equal(first, second)


def test_a_goal_the_field_refuses_stops_the_cli_with_the_reason(tmp_path, run_tactex):
    # a field allowed 100 grid sources: the box's estimate needs more
    params = tmp_path / 'params.yaml'
    params.write_text('/**/field:\n  ros__parameters:\n    max_grid_sources: 100\n')
    result = run_tactex('explore', '--object', 'box', '--sim-time', '1', '--bag', str(tmp_path / 'bag'),
                        '--params-file', str(params), '--no-progress', timeout=120)
    assert result.returncode == 1, result.stdout + result.stderr
    assert 'refused the Explore goal' in result.stderr and 'max_grid_sources 100' in result.stderr
    assert (tmp_path / 'bag' / 'metadata.yaml').is_file()  # the bag is still finalised


def test_an_exploration_ends_on_its_coverage_target_as_a_success(tmp_path, run_tactex):
    params = tmp_path / 'params.yaml'
    params.write_text('/**/field:\n  ros__parameters:\n    coverage_target: 0.05\n')
    result = run_tactex('explore', '--object', 'box', '--sim-time', '30', '--seed', '3', '--params-file', str(params),
                        '--summary', str(tmp_path / 'summary.json'), '--bag', str(tmp_path / 'bag'), '--no-progress',
                        timeout=300)
    assert result.returncode == 0, result.stdout + result.stderr
    summary = json.loads((tmp_path / 'summary.json').read_text())
    assert summary['termination'] == 'coverage_target' and summary['sim_time_s'] < 30.0
    assert summary['coverage_estimate'] >= 0.05


_DECLARED = '''
import importlib, sys
import rclpy
from rclpy.node import Node
name, module, *ros_args = sys.argv[1:]
rclpy.init(args=['--ros-args', '-r', f'__node:={name}', *ros_args])
classes = [c for c in vars(importlib.import_module(module)).values()
           if isinstance(c, type) and issubclass(c, Node) and c.__module__ == module]
node = classes[0]()
print(' '.join(node.list_parameters([], 0).names))
node.destroy_node()
'''


def _readme_parameter_table():
    """{node: set of parameter names} of the README's Parameters table (``a.{b, c}`` stands for a.b and a.c)."""
    text = (Path(__file__).resolve().parents[1] / 'README.md').read_text()
    table = text[text.index('## Parameters'):text.index('## Benchmarks')]
    rows = {}
    for node, names in re.findall(r'^\| (\w+) \| `([^`]*)`', table, re.MULTILINE):
        names = re.sub(r'(\w+)\.\{([^}]*)\}', lambda m: ', '.join(f'{m[1]}.{n.strip()}' for n in m[2].split(',')),
                       names)
        rows[node] = {name.strip() for name in names.split(',')}
    return rows


def test_the_readme_parameter_table_lists_what_each_node_declares(short_run, tmp_path):
    from tactex_bringup.orchestrator import NODES
    from tactex_common.domains import DomainLease, ros_environment
    out, _ = short_run
    logs = out / 'bag' / 'logs'
    table = _readme_parameter_table()
    assert set(dict(NODES)) <= set(table)
    with DomainLease() as lease:  # the nodes are only built, never spun: a domain of their own all the same
        env = dict(ros_environment(lease.domain_id), AMENT_PREFIX_PATH=sys.prefix)
        for name, module in NODES:
            args = ['--params-file', str(logs / 'params.yaml'), '--params-file', str(logs / 'run_params.yaml')]
            if name == 'recorder':
                args += ['-p', f'bag_path:={tmp_path / name}']  # a bag it may create
            result = subprocess.run([sys.executable, '-c', _DECLARED, name, module, *args], capture_output=True,
                                    text=True, timeout=120, env=env)
            assert result.returncode == 0, result.stderr
            names = result.stdout.strip().splitlines()[-1]  # after what a node prints itself (PyBullet's argv[0]=)
            declared = set(names.split()) - {'use_sim_time', 'start_type_description_service'}  # rclpy's own
            assert declared == table[name], (name, declared ^ table[name])
