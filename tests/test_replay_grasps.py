"""`tactex replay` of a bag into a grasp node ranks exactly as the bag's final point set does.

The final contact_cloud of a bag is the set the live grasp node held when the exploration ended, and
`tactex grasps BAG` sends exactly that set; replaying the bag into a fresh grasp node and asking for the
latest set must give the same faces and the same ranking.
"""

import json
import subprocess
import sys
import tempfile
import time

import numpy as np
import pytest
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node

from tactex_common.domains import DomainLease, ros_environment
from tactex_common.testing import call
from tactex_grasp.grasp_msgs import affordance_dict
from tactex_interfaces.srv import GetGraspAffordances

LEASE = DomainLease()  # this module's own ROS domain while the test process runs


@pytest.mark.slow
@pytest.mark.timeout(900)
def test_replayed_bag_gives_the_ranking_of_its_final_point_set(tmp_path, run_tactex):
    bag = tmp_path / 'bag'
    # a run whose final set yields affordances
    explored = run_tactex('explore', '--object', 'box', '--strategy', 'dpf', '--sim-time', '60', '--seed', '1',
                          '--bag', str(bag), '--no-progress')
    assert explored.returncode == 0, explored.stderr
    offline = run_tactex('grasps', str(bag), '--top', '5', '--json', str(tmp_path / 'offline.json'))
    assert offline.returncode == 0, offline.stderr + offline.stdout
    expected = json.loads((tmp_path / 'offline.json').read_text())
    assert expected, 'the run must give affordances for the ranking to be compared'

    env = ros_environment(LEASE.domain_id)
    log = tempfile.TemporaryFile()
    grasp = subprocess.Popen([sys.executable, '-m', 'tactex_grasp.grasp_node', '--ros-args', '-r', '__ns:=/tactex'],
                             env=env, stdout=log, stderr=subprocess.STDOUT)
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=LEASE.domain_id)
    node = Node('replay_check', context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    try:
        client = node.create_client(GetGraspAffordances, '/tactex/get_grasp_affordances')
        deadline = time.monotonic() + 60
        while not client.service_is_ready() and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.1)
        assert client.service_is_ready()
        replay = subprocess.run([sys.executable, '-m', 'tactex_bringup.cli', 'replay', str(bag), '--rate', '0'],
                                env=env, capture_output=True, text=True, timeout=300)
        assert replay.returncode == 0, replay.stderr
        response = call(executor, client, GetGraspAffordances.Request(max_results=5), 120)  # empty: the latest cloud
        assert response.success, response.message
        # same faces of the same points ("N affordances from F faces of P points in T ms", T aside) ...
        assert response.message.split(' in ')[0] in ' '.join(offline.stdout.split())
        # ... and the same ranking, affordance by affordance
        replayed = [affordance_dict(msg, rank) for rank, msg in enumerate(response.affordances, start=1)]
        assert [r['rank'] for r in replayed] == [r['rank'] for r in expected]
        for mine, recorded in zip(replayed, expected):
            assert mine['faces'] == recorded['faces']
            assert mine['score'] == pytest.approx(recorded['score'], abs=1e-9)
            np.testing.assert_allclose(mine['grasp_points'], recorded['grasp_points'], atol=1e-9)
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown(context=context)
        grasp.terminate()
        grasp.wait(timeout=20)
