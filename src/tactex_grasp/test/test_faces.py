"""Region growing on synthetic oriented point sets."""

import tracemalloc

import numpy as np

from tactex_grasp.faces import FaceParameters, fit_planes, grow_faces, plane_basis


def test_plane_basis_is_orthonormal_and_right_handed():
    for normal in (np.array([0.0, 0.0, 1.0]), np.array([1.0, 0.0, 0.0]), np.array([0.3, -0.5, 0.81])):
        normal = normal / np.linalg.norm(normal)
        u, v = plane_basis(normal)
        frame = np.stack([u, v, normal])
        assert np.allclose(frame @ frame.T, np.eye(3), atol=1e-12)
        assert np.allclose(np.cross(u, v), normal)


def test_fitted_plane_follows_the_sensed_orientation():
    rng = np.random.default_rng(1)
    points = np.c_[rng.uniform(-0.02, 0.02, (50, 2)), np.full(50, 0.1)]
    centres, normals = fit_planes(points, np.tile([0.0, 0.0, -1.0], (50, 1)), [np.arange(50)])
    assert np.allclose(normals[0], [0.0, 0.0, -1.0], atol=1e-9)
    assert np.isclose(centres[0, 2], 0.1)


def test_box_gives_its_six_faces_with_their_areas(sample_box):
    extents = np.array([0.10, 0.07, 0.05])
    points, normals = sample_box(extents, 3000)
    faces = grow_faces(points, normals, FaceParameters(), outline_radius=0.0)
    big = [f for f in faces if len(f.members) > 100]
    assert len(big) == 6
    expected = {tuple(np.sign(n) * (np.abs(n) > 0.5)): a for n, a in (
        ((1, 0, 0), extents[1] * extents[2]), ((-1, 0, 0), extents[1] * extents[2]),
        ((0, 1, 0), extents[0] * extents[2]), ((0, -1, 0), extents[0] * extents[2]),
        ((0, 0, 1), extents[0] * extents[1]), ((0, 0, -1), extents[0] * extents[1]))}
    for face in big:
        key = tuple(np.round(face.normal).astype(int))
        assert key in expected
        # Hull of samples is a little inside the true face.
        assert 0.85 * expected[key] < face.area <= expected[key] * 1.02
        assert np.all(np.abs((points[face.members] - face.centre) @ face.normal) < 0.004)


def test_every_point_is_in_at_most_one_face_and_runs_are_deterministic(sample_box):
    points, normals = sample_box((0.08, 0.06, 0.04), 1500, seed=3)
    first = grow_faces(points, normals)
    second = grow_faces(points, normals)
    members = np.concatenate([f.members for f in first])
    assert len(members) == len(set(members.tolist()))
    assert [f.members.tolist() for f in first] == [f.members.tolist() for f in second]


def test_curved_surface_splits_into_near_planar_faces():
    angles = np.linspace(0, 2 * np.pi, 400, endpoint=False)
    heights = np.linspace(-0.04, 0.04, 12)
    a, h = np.meshgrid(angles, heights)
    normals = np.c_[np.cos(a.ravel()), np.sin(a.ravel()), np.zeros(a.size)]
    points = 0.035 * normals + np.c_[np.zeros((a.size, 2)), h.ravel()]
    params = FaceParameters(max_angle=0.35)
    faces = grow_faces(points, normals, params)
    assert len(faces) >= 6
    for face in faces:
        assert np.all(normals[face.members] @ face.normal >= np.cos(params.max_angle) - 1e-9)


def test_exact_repeats_join_no_face_and_cost_no_square_memory(sample_box):
    points, normals = sample_box((0.09, 0.06, 0.05), 1500, seed=4)
    repeated = np.vstack([points, points[:1].repeat(3000, axis=0)])
    normals_repeated = np.vstack([normals, normals[:1].repeat(3000, axis=0)])
    tracemalloc.start()
    faces = grow_faces(repeated, normals_repeated)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    # 3000 repeats of one point all linked to the same few would pad the neighbour array to 4500 x 3000 entries.
    assert peak < 20e6
    expected = grow_faces(points, normals)
    assert [face.members.tolist() for face in faces] == [face.members.tolist() for face in expected]
