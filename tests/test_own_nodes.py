"""A user's own nodes and the graph: a held graph in a chosen ROS domain, and the Python example."""

import json
import os
from pathlib import Path
import queue
import re
import signal
import subprocess
import sys
import threading
import time

import numpy as np
import psutil
import pytest
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
import trimesh

from tactex_bringup.bag_io import read_messages_rosbags
from tactex_common.conversions import ns_from_time
from tactex_common.domains import DomainLease, DomainTaken, MAX_DOMAIN_ID
from tactex_common.testing import call
from tactex_interfaces.srv import GetGraspAffordances, Recognize
from tactex_recog.recognition import ModelDatabase, tactile_model

REPO = Path(__file__).resolve().parents[1]
ENV = dict(os.environ, AMENT_PREFIX_PATH=sys.prefix, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
SIM_TIME = 4.0


def free_domain():
    """A domain no tactex run holds now, given back at once for the run under test to take: from the top of the
    range, as every other lease takes the lowest free one."""
    for domain_id in range(MAX_DOMAIN_ID, 11, -1):
        try:
            with DomainLease(first=domain_id, last=domain_id):
                return domain_id
        except DomainTaken:
            continue
    pytest.fail('no free ROS domain')


def bag_contents(bag):
    """(points of the last contact_cloud, the last /clock time [s]) the bag recorded."""
    clouds, clock = [], 0.0
    for topic, _, _, msg in read_messages_rosbags(bag):
        if topic == '/tactex/contact_cloud':
            clouds.append(msg)
        elif topic == '/clock':
            clock = max(clock, ns_from_time(msg.clock) / 1e9)
    return clouds[-1].width, clock


@pytest.fixture(scope='module')
def model_database(tmp_path_factory):
    """A recognition database of a synthetic box and sphere (at the built-in objects' place)."""
    database = ModelDatabase()
    for label, mesh in (('box', trimesh.creation.box(extents=(0.10, 0.07, 0.05))),
                        ('sphere', trimesh.creation.icosphere(subdivisions=4, radius=0.04))):
        mesh.apply_translation((0.0, 0.0, 0.25))
        points, faces = trimesh.sample.sample_surface(mesh, 300, seed=1)
        database.add(label, tactile_model(np.asarray(points), mesh.face_normals[faces]).descriptor)
    path = tmp_path_factory.mktemp('recog') / 'db.json'
    database.save(path)
    return path


def ask(domain_id, service_type, name, namespace='/tactex', timeout=30.0):
    """Call service ``name`` with an empty request (the latest contact_cloud) from a node in ``domain_id``."""
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=domain_id)
    node = Node('test_client', namespace=namespace, context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    try:
        client = node.create_client(service_type, name)
        assert client.wait_for_service(timeout_sec=timeout)
        return call(executor, client, service_type.Request(), timeout)
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown(context=context)


class HeldRun:
    """`tactex explore --hold` of a short box run in its own session; ``stop()`` kills what is left of it."""

    def __init__(self, tmp_path, domain_id, *options, timeout=180.0):
        self.bag, self.summary_path = tmp_path / 'bag', tmp_path / 'summary.json'
        self.started = time.monotonic()
        self.cli = subprocess.Popen([sys.executable, '-m', 'tactex_bringup.cli', 'explore', '--object', 'box',
                                     '--sim-time', str(SIM_TIME), '--seed', '2', '--bag', str(self.bag),
                                     '--summary', str(self.summary_path), '--domain-id', str(domain_id), '--hold',
                                     '--no-progress', *options], env=ENV, cwd=REPO, stdout=subprocess.PIPE,
                                    stderr=subprocess.PIPE, text=True, start_new_session=True)
        self.lines = queue.Queue()
        threading.Thread(target=self._read, daemon=True).start()
        self.output = []
        try:
            while not any('graph up' in line for line in self.output):
                self.output.append(self.lines.get(timeout=max(0.1, self.started + timeout - time.monotonic())))
        except queue.Empty:
            self.kill()
            pytest.fail('no "graph up" line:\n' + ''.join(self.output) + self.cli.stderr.read())
        except BaseException:  # a graph left held would run for ever
            self.kill()
            raise
        self.held = time.monotonic()

    def _read(self):
        for line in self.cli.stdout:
            self.lines.put(line)

    def finish(self, timeout=60.0):
        """Wait for the CLI's exit; return (its code, the rest of its stdout, its stderr)."""
        self.cli.wait(timeout=timeout)
        self.exited = time.monotonic()
        rest = []
        while not self.lines.empty():
            rest.append(self.lines.get())
        return self.cli.returncode, ''.join(rest), self.cli.stderr.read()

    def kill(self):
        """SIGKILL the CLI's process group (its nodes' too) if anything of it is still alive."""
        try:
            os.killpg(self.cli.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        self.cli.wait()


@pytest.mark.timeout(300)
@pytest.mark.parametrize('stop', [
    lambda cli: os.killpg(cli.pid, signal.SIGINT),   # a terminal's Ctrl-C: the whole foreground group
    lambda cli: cli.send_signal(signal.SIGTERM),     # a supervisor stopping the CLI
    lambda cli: os.killpg(cli.pid, signal.SIGTERM),  # ... or its whole group
], ids=['ctrl-c', 'sigterm', 'sigterm-to-group'])
def test_a_held_graph_in_the_chosen_domain_answers_on_its_final_point_set_until_stopped(
        tmp_path, stop, processes_of_session, model_database):
    domain_id = free_domain()
    run = HeldRun(tmp_path, domain_id, '--recog-db', str(model_database))
    assert f'ROS_DOMAIN_ID={domain_id}' in run.output[-1] and '/tactex/get_grasp_affordances' in run.output[-1]
    try:
        # the bag is final when the hold begins: the recorder has gone, the rest stays up
        assert (run.bag / 'metadata.yaml').is_file()
        assert not any('recorder_node' in ' '.join(node.cmdline()) for node in psutil.Process(run.cli.pid).children())
        time.sleep(2.0)  # held: the graph stays up after its exploration
        assert run.cli.poll() is None
        response = ask(domain_id, GetGraspAffordances, 'get_grasp_affordances')
        recognized = ask(domain_id, Recognize, 'recognize')
        stop(run.cli)
        stopped = time.monotonic()
        code, out, err = run.finish()
        time.sleep(0.5)
        left = processes_of_session(run.cli.pid)
    finally:
        run.kill()
    assert code == 0, err
    assert 'graph stopped' in out and left == []
    summary = json.loads(run.summary_path.read_text())
    assert summary['termination'] == 'time_budget'
    # start to stop without the time held (at least the 2 s above): up to the "graph up" line, then the stop
    assert summary['total_wall_time_s'] < (run.held - run.started) + (run.exited - stopped) + 1.0
    points, last_clock = bag_contents(run.bag)
    assert response.success and recognized.success, recognized.message
    assert response.point_count == recognized.point_count == summary['contacts'] == points > 0
    assert last_clock <= SIM_TIME + 0.05  # the bag ends with the exploration (its last step or the next)


@pytest.mark.timeout(300)
def test_a_node_that_dies_while_held_stops_the_graph_and_the_summary_is_still_written(tmp_path):
    run = HeldRun(tmp_path, free_domain())
    assert '/tactex/recognize (no --recog-db)' in run.output[-1]
    try:
        grasp = [node for node in psutil.Process(run.cli.pid).children()
                 if 'tactex_grasp.grasp_node' in ' '.join(node.cmdline())]
        assert len(grasp) == 1
        grasp[0].kill()
        code, _, err = run.finish()
    finally:
        run.kill()
    assert code == 1 and "node 'grasp' was killed by SIGKILL" in err
    assert json.loads(run.summary_path.read_text())['contacts'] == bag_contents(run.bag)[0] > 0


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


def test_a_model_database_that_is_not_one_is_refused_naming_it(run_tactex, tmp_path):
    (tmp_path / 'db.json').write_text('{"format": "something else"}')
    for path in (tmp_path / 'missing.json', tmp_path / 'db.json'):
        result = run_tactex('explore', '--recog-db', str(path), '--bag', str(tmp_path / 'bag'), timeout=60)
        lines = result.stderr.strip().splitlines()
        assert result.returncode == 2 and len(lines) == 1 and str(path) in lines[0], result.stderr
    assert not (tmp_path / 'bag').exists()


@pytest.mark.timeout(300)
def test_the_python_example_explores_and_ranks_the_final_point_set_from_its_own_node(tmp_path):
    bag = tmp_path / 'bag'
    result = subprocess.run([sys.executable, 'examples/explore_and_grasp.py', '--object', 'box', '--sim-time', '4',
                             '--bag', str(bag)], env=ENV, cwd=REPO, capture_output=True, text=True, timeout=240)
    assert result.returncode == 0, result.stderr + result.stdout
    answer = re.search(r'grasp service: \d+ affordances from \d+ faces of (\d+) points', result.stdout)
    assert answer, result.stdout
    assert int(answer.group(1)) == json.loads((bag / 'summary.json').read_text())['contacts'] == bag_contents(bag)[0]
