"""The grasp node as a process: valid requests are answered, fuzzed malformed ones never crash it."""

import time

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings, strategies as st

pytest.importorskip('rclpy')
from sensor_msgs.msg import PointCloud2, PointField  # noqa: E402
from std_msgs.msg import Header  # noqa: E402

from tactex_common.conversions import cloud_to_msg  # noqa: E402
from tactex_common.testing import call, served_node  # noqa: E402
from tactex_interfaces.srv import GetGraspAffordances  # noqa: E402


def _box_cloud(count=2000, seed=0):
    import trimesh
    mesh = trimesh.creation.box((0.09, 0.06, 0.05))
    points, faces = trimesh.sample.sample_surface(mesh, count, seed=seed)
    return cloud_to_msg(points, mesh.face_normals[faces], np.zeros(count), np.zeros(count, dtype=int),
                        Header(frame_id='world'))


@pytest.fixture(scope='module')
def node_client():
    services = {'get_grasp_affordances': GetGraspAffordances}
    with served_node('tactex_grasp.grasp_node', services, client_name='grasp_test_client') as (
            process, executor, clients):
        yield process, executor, clients['get_grasp_affordances']


def _call(executor, client, request, timeout=30.0):
    return call(executor, client, request, timeout)


def test_valid_request_gets_ranked_affordances(node_client):
    process, executor, client = node_client
    response = _call(executor, client, GetGraspAffordances.Request(cloud=_box_cloud(), max_results=2))
    assert response.success, response.message
    assert 1 <= len(response.affordances) <= 2
    ranking = [a.score + a.centre_term for a in response.affordances]
    assert ranking == sorted(ranking, reverse=True)
    assert all(0.0 <= a.centre_term for a in response.affordances)
    best = response.affordances[0]
    assert best.score == pytest.approx(best.parallelism + best.face_size + best.mutual_visibility
                                       + best.face_distance + best.approach_filter)
    assert all(value > 0 for value in (best.parallelism, best.face_size, best.mutual_visibility,
                                       best.face_distance, best.approach_filter))
    assert best.width == pytest.approx(0.06, abs=0.004)
    assert len(best.boundary_a) >= 3 and response.point_count == 2000
    assert response.header.frame_id == 'world'


def test_a_set_whose_faces_would_form_too_many_pairs_is_refused_and_the_node_answers_on(node_client):
    process, executor, client = node_client
    # 16000 patches of 4 points 0.2 mm apart with random normals in a 10 cm cube: 16000 tiny faces, all in reach
    rng = np.random.default_rng(0)
    normals = rng.normal(size=(16000, 3))
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    u = np.cross(normals, [1.0, 0.0, 0.0])
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    v = np.cross(normals, u)
    corners = np.array([[0, 0], [1, 0], [0, 1], [1, 1]]) * 2e-4
    points = (rng.random((16000, 1, 3)) * 0.1 + corners[None, :, :1] * u[:, None] + corners[None, :, 1:] * v[:, None])
    cloud = cloud_to_msg(points.reshape(-1, 3), np.repeat(normals, 4, axis=0), np.zeros(64000),
                         np.zeros(64000, dtype=int), Header(frame_id='world'))
    response = _call(executor, client, GetGraspAffordances.Request(cloud=cloud), timeout=60.0)
    assert not response.success and response.message.startswith('refused: ') \
        and 'candidate pairs, more than the 500000' in response.message, response.message
    assert _call(executor, client, GetGraspAffordances.Request(cloud=_box_cloud())).success


def test_a_cloud_in_another_frame_is_refused_naming_both_frames(node_client):
    process, executor, client = node_client
    cloud = _box_cloud(300)
    cloud.header.frame_id = 'camera'
    response = _call(executor, client, GetGraspAffordances.Request(cloud=cloud))
    assert not response.success and "'camera'" in response.message and "'world'" in response.message
    cloud.header.frame_id = ''  # taken as the node's world_frame
    response = _call(executor, client, GetGraspAffordances.Request(cloud=cloud))
    assert response.success and response.header.frame_id == 'world', response.message


def test_named_failures(node_client):
    process, executor, client = node_client
    empty = _call(executor, client, GetGraspAffordances.Request())
    assert not empty.success and 'contact_cloud' in empty.message
    negative = _call(executor, client, GetGraspAffordances.Request(cloud=_box_cloud(200), max_results=-5))
    assert not negative.success and 'max_results' in negative.message
    override = _call(executor, client, GetGraspAffordances.Request(cloud=_box_cloud(200), override_names=['max_width'],
                                                               override_values=[-1.0]))
    assert not override.success and 'max_width' in override.message
    assert process.poll() is None


def test_empty_request_uses_the_latest_contact_cloud(node_client):
    process, executor, client = node_client
    from tactex_common.qos import LOCKSTEP
    node = executor.get_nodes()[0]
    publisher = node.create_publisher(PointCloud2, '/t/contact_cloud', LOCKSTEP)
    publisher.publish(_box_cloud(1500, seed=4))
    deadline = time.monotonic() + 20.0
    while True:
        response = _call(executor, client, GetGraspAffordances.Request())
        if response.success or time.monotonic() > deadline:
            break
        executor.spin_once(timeout_sec=0.2)
    assert response.success, response.message
    assert response.point_count == 1500 and response.affordances
    node.destroy_publisher(publisher)


def _fuzzed_cloud(data):
    kind = data.draw(st.sampled_from(['nan', 'few', 'garbage', 'short', 'fields', 'huge_width', 'zero_normals']))
    if kind in ('nan', 'few', 'zero_normals'):
        count = data.draw(st.integers(1, 60))
        values = data.draw(st.lists(st.floats(allow_nan=True, allow_infinity=True, width=32), min_size=6 * count,
                                    max_size=6 * count))
        array = np.array(values, dtype=float).reshape(count, 6)
        if kind == 'nan':
            array[data.draw(st.integers(0, count - 1)), 0] = np.nan
        if kind == 'zero_normals':
            array[:, 3:] = 0.0
        return cloud_to_msg(array[:, :3], array[:, 3:], np.zeros(count), np.zeros(count, dtype=int), Header())
    cloud = PointCloud2(header=Header(), height=1, is_bigendian=False, is_dense=True)
    cloud.fields = [PointField(name=n, offset=4 * i, datatype=PointField.FLOAT32, count=1)
                    for i, n in enumerate(['x', 'y', 'z', 'normal_x', 'normal_y', 'normal_z'])]
    cloud.point_step = data.draw(st.sampled_from([0, 4, 24, 32]))
    cloud.width = data.draw(st.integers(0, 2 ** 31 - 1)) if kind == 'huge_width' else data.draw(st.integers(1, 50))
    cloud.data = data.draw(st.binary(max_size=600))
    if kind == 'fields':
        cloud.fields = cloud.fields[:data.draw(st.integers(0, 5))]
    if kind == 'short':
        cloud.data = cloud.data[:10]
    return cloud


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture,
                                                                 HealthCheck.too_slow])
@given(data=st.data())
def test_fuzzed_requests_never_crash_the_node(node_client, data):
    process, executor, client = node_client
    request = GetGraspAffordances.Request(
        cloud=_fuzzed_cloud(data), max_results=data.draw(st.integers(-2 ** 31, 2 ** 31 - 1)))
    names = data.draw(st.lists(st.sampled_from(['max_width', 'min_width', 'neighbour_count', 'bogus', '']),
                               max_size=3))
    request.override_names = names
    request.override_values = data.draw(st.lists(st.floats(allow_nan=True, allow_infinity=True),
                                                 min_size=len(names), max_size=len(names) + 1))
    response = _call(executor, client, request)
    # Answered with a reason, and not by the node's last-resort handler (an exception it did not foresee).
    assert response.message and not response.message.startswith('internal error'), response.message
    assert process.poll() is None, 'the grasp node died'
