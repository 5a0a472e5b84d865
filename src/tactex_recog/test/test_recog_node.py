"""The recognition node as a process: each service answers a valid request and names a bad one."""

import time

import numpy as np
import pytest
import trimesh

pytest.importorskip('rclpy')
from sensor_msgs.msg import PointCloud2  # noqa: E402
from std_msgs.msg import Header  # noqa: E402

from tactex_common.conversions import cloud_to_msg  # noqa: E402
from tactex_common.qos import LOCKSTEP  # noqa: E402
from tactex_common.testing import call, served_node  # noqa: E402
from tactex_interfaces.srv import FitSuperquadric, Recognize, ReconstructSurface  # noqa: E402
from tactex_recog.recognition import ModelDatabase, tactile_model  # noqa: E402

SHAPES = {'sphere': lambda: trimesh.creation.icosphere(subdivisions=4, radius=0.04),
          'box': lambda: trimesh.creation.box(extents=(0.10, 0.07, 0.05))}


def _samples(label, count, seed):
    mesh = SHAPES[label]()
    mesh.apply_translation((0.0, 0.0, 0.25))
    points, faces = trimesh.sample.sample_surface(mesh, count, seed=seed)
    return points, mesh.face_normals[faces]


def _cloud(label, count=300, seed=0):
    points, normals = _samples(label, count, seed)
    # contact_cloud convention: outward object normals.
    return cloud_to_msg(points, normals, np.zeros(count), np.zeros(count, dtype=int), Header(frame_id='world'))


@pytest.fixture(scope='module')
def graph(tmp_path_factory):
    database = ModelDatabase()
    for label in SHAPES:
        for seed in (1, 2):
            database.add(label, tactile_model(*_samples(label, 300, seed)).descriptor)
    db_path = tmp_path_factory.mktemp('recog') / 'db.json'
    database.save(db_path)
    services = {'fit_superquadric': FitSuperquadric, 'reconstruct_surface': ReconstructSurface,
                'recognize': Recognize}
    with served_node('tactex_recog.recog_node', services, ros_args=('-p', f'database_path:={db_path}'),
                     client_name='recog_test_client') as (process, executor, clients):
        node = executor.get_nodes()[0]
        publisher = node.create_publisher(PointCloud2, '/t/contact_cloud', LOCKSTEP)
        yield executor, clients, publisher, process
        node.destroy_publisher(publisher)


def _call(executor, client, request, timeout=60.0):
    return call(executor, client, request, timeout)


def test_empty_request_before_any_contact_cloud_fails_clearly(graph):
    executor, clients, _, _ = graph
    response = _call(executor, clients['recognize'], Recognize.Request())
    assert not response.success and 'no contact_cloud' in response.message


def test_fit_superquadric(graph):
    executor, clients, _, process = graph
    response = _call(executor, clients['fit_superquadric'],
                     FitSuperquadric.Request(cloud=_cloud('sphere'), use_normals=True))
    assert response.success, response.message
    for size in (response.sizes.x, response.sizes.y, response.sizes.z):
        assert size == pytest.approx(0.04, abs=0.002)
    assert response.pose.position.z == pytest.approx(0.25, abs=0.002)
    assert response.point_count == 300 and response.fit_error < 0.001
    assert response.header.frame_id == 'world'  # the pose's frame: the cloud's
    few = _call(executor, clients['fit_superquadric'], FitSuperquadric.Request(cloud=_cloud('sphere', count=12)))
    assert not few.success and 'at least' in few.message
    assert process.poll() is None


def test_reconstruct_surface(graph):
    executor, clients, _, _ = graph
    response = _call(executor, clients['reconstruct_surface'], ReconstructSurface.Request(cloud=_cloud('box')))
    assert response.success, response.message
    vertices = np.array([[v.x, v.y, v.z] for v in response.mesh.vertices])
    assert len(response.mesh.triangles) > 100
    np.testing.assert_allclose(vertices.min(axis=0), (-0.05, -0.035, 0.225), atol=0.006)
    assert response.header.frame_id == 'world'
    bad = _call(executor, clients['reconstruct_surface'], ReconstructSurface.Request(cloud=_cloud('box'), depth=20))
    assert not bad.success and 'depth' in bad.message
    nan = _call(executor, clients['reconstruct_surface'],
                ReconstructSurface.Request(cloud=_cloud('box'), density_quantile=float('nan')))
    assert not nan.success and 'finite' in nan.message


def test_recognize_from_request_and_from_latest_contact_cloud(graph):
    executor, clients, publisher, _ = graph
    response = _call(executor, clients['recognize'], Recognize.Request(cloud=_cloud('box', seed=5)))
    assert response.success, response.message
    assert response.label == 'box' and 0.5 < response.confidence <= 1.0
    assert response.alternative_labels == ['sphere']
    points, normals = _samples('sphere', 300, 6)
    points[0, 0] = np.nan
    broken = cloud_to_msg(points, -normals, np.zeros(300), np.zeros(300, dtype=int), Header(frame_id='world'))
    nan = _call(executor, clients['recognize'], Recognize.Request(cloud=broken))
    assert not nan.success and 'NaN' in nan.message
    publisher.publish(_cloud('sphere', seed=7))
    deadline = time.monotonic() + 20.0
    while True:
        latest = _call(executor, clients['recognize'], Recognize.Request())
        if latest.success or time.monotonic() > deadline:
            break
        executor.spin_once(timeout_sec=0.2)
    assert latest.success, latest.message
    assert latest.label == 'sphere'
