import math

import numpy as np
import pytest
import trimesh

from tactex_bringup.evaluation import (
    MIN_SAMPLE_COUNT,
    coverage,
    coverage_curve,
    mean_distance_to_surface,
    scene_from_summary,
    summarize_metrics,
    surface_samples,
)
from tactex_sim.objects import resolve_object

SPHERE_RADIUS = 0.04


@pytest.fixture(scope='module')
def sphere() -> trimesh.Trimesh:
    return trimesh.creation.icosphere(subdivisions=4, radius=SPHERE_RADIUS)


@pytest.fixture(scope='module')
def sphere_samples(sphere) -> np.ndarray:
    return surface_samples(sphere)


def test_samples_are_many_on_the_surface_and_deterministic(sphere):
    samples = surface_samples(sphere, seed=3)
    assert samples.shape == (20000, 3)
    assert len(samples) >= MIN_SAMPLE_COUNT
    _, distances, _ = trimesh.proximity.closest_point(sphere, samples[:500])
    assert distances.max() < 1e-9
    np.testing.assert_array_equal(surface_samples(sphere, seed=3), samples)
    assert not np.array_equal(surface_samples(sphere, seed=4), samples)


def test_too_few_samples_are_refused(sphere):
    with pytest.raises(ValueError, match='at least'):
        surface_samples(sphere, count=MIN_SAMPLE_COUNT - 1)


def test_samples_are_uniform_by_area():
    extents = np.array([0.10, 0.07, 0.05])
    box = trimesh.creation.box(extents=extents)
    total_area = box.area
    samples = surface_samples(box)
    # A sample lies on the face whose axis coordinate is at the half extent.
    on_face_axis = np.argmax(np.abs(samples) / (extents / 2.0), axis=1)
    for axis in range(3):
        for sign in (-1.0, 1.0):
            on_face = (on_face_axis == axis) & (np.sign(samples[:, axis]) == sign)
            area_share = np.prod(np.delete(extents, axis)) / total_area
            assert np.mean(on_face) == pytest.approx(area_share, abs=0.01)


def test_coverage_of_the_samples_themselves_is_complete(sphere_samples):
    assert coverage(sphere_samples, sphere_samples, 1e-6) == 1.0


def test_coverage_of_one_hemisphere_is_half(sphere, sphere_samples):
    points = surface_samples(sphere, seed=1)
    upper_points = points[points[:, 2] > 0.0]
    assert coverage(upper_points, sphere_samples, 0.002) == pytest.approx(0.5, abs=0.03)


def test_coverage_grows_with_radius(sphere, sphere_samples):
    sparse_points = surface_samples(sphere, seed=2)[:200]
    small, large = (coverage(sparse_points, sphere_samples, radius) for radius in (0.003, 0.010))
    assert 0.0 < small < large <= 1.0


def test_coverage_without_points_is_zero(sphere_samples):
    assert coverage(np.zeros((0, 3)), sphere_samples, 0.005) == 0.0
    assert coverage([], sphere_samples, 0.005) == 0.0


def test_coverage_refuses_a_non_positive_radius(sphere_samples):
    with pytest.raises(ValueError, match='radius'):
        coverage(sphere_samples, sphere_samples, 0.0)


def test_coverage_curve_matches_coverage_at_each_time(sphere, sphere_samples):
    points = surface_samples(sphere, seed=5)[:3000]
    stamps = np.random.default_rng(0).uniform(0.0, 10.0, len(points))
    times = np.array([7.5, -1.0, 2.0, 10.0, 5.0])
    curve = coverage_curve(points, stamps, sphere_samples, 0.005, times)
    expected = [coverage(points[stamps <= time], sphere_samples, 0.005) for time in times]
    np.testing.assert_allclose(curve, expected, atol=1e-12)
    assert curve[1] == 0.0


def test_mean_distance_at_known_radial_offsets(sphere, sphere_samples):
    directions = sphere_samples[:3000] / SPHERE_RADIUS
    offsets = np.resize([0.004, -0.002, 0.010], len(directions))
    points = directions * (SPHERE_RADIUS + offsets)[:, None]
    # Facets of the icosphere lie up to ~0.03 mm inside the true sphere.
    expected = np.mean(np.abs(offsets))
    assert mean_distance_to_surface(points, sphere) == pytest.approx(expected, abs=5e-5)
    assert mean_distance_to_surface(sphere_samples[:1000], sphere) < 1e-9


def test_mean_distance_without_points_is_nan(sphere):
    assert math.isnan(mean_distance_to_surface(np.zeros((0, 3)), sphere))


def test_summary_of_a_scene_object(tmp_path):
    box = resolve_object('box', center=(0.0, 0.0, 0.25), cache_dir=str(tmp_path))
    mesh = box.world_mesh()
    contacts = surface_samples(mesh, seed=7)[:5000]
    on_top = contacts[:, 2] > mesh.bounds[1, 2] - 1e-9
    contacts[on_top, 2] += 0.003
    metrics = summarize_metrics(contacts, box)
    assert set(metrics) == {'coverage_5mm', 'coverage_10mm', 'chamfer_contacts_to_surface_mm'}
    assert 0.95 < metrics['coverage_5mm'] <= metrics['coverage_10mm'] <= 1.0
    top_share = 0.10 * 0.07 / mesh.area
    assert metrics['chamfer_contacts_to_surface_mm'] == pytest.approx(3.0 * top_share, abs=0.05)

    empty = summarize_metrics(np.zeros((0, 3)), box)
    assert empty['coverage_5mm'] == 0.0 and empty['coverage_10mm'] == 0.0
    assert math.isnan(empty['chamfer_contacts_to_surface_mm'])


def _box_summary(tmp_path):
    box = resolve_object('box', center=(0.0, 0.0, 0.25), cache_dir=str(tmp_path))
    return box, {'object': 'box', 'object_mesh': str(box.mesh_path), 'object_scale': 1.0,
                 'object_pose': {'position': list(box.position), 'orientation_xyzw': list(box.orientation)}}


def test_the_scene_of_a_summary_is_the_explored_object(tmp_path):
    box, summary = _box_summary(tmp_path)
    scene = scene_from_summary(summary)
    assert (scene.mesh_path, scene.position, scene.orientation) == (box.mesh_path, box.position, box.orientation)
    np.testing.assert_allclose(scene.extents, box.extents)


@pytest.mark.parametrize('change, named', [
    ({'object_pose': {'position': [0, 0, 0.25]}}, 'object_pose lacks orientation_xyzw'),
    ({'object_pose': {'orientation_xyzw': [0, 0, 0, 1]}}, 'object_pose lacks position'),
    ({'object_pose': {'position': [0, 0], 'orientation_xyzw': [0, 0, 0, 1]}}, 'object_pose.position must be 3'),
    ({'object_pose': {'position': [0, 0, 'x'], 'orientation_xyzw': [0, 0, 0, 1]}},
     'object_pose.position must be 3'),
    ({'object_pose': {'position': [0, 0, 0], 'orientation_xyzw': [0, 0, 0, True]}},
     'object_pose.orientation_xyzw must be 4'),
    ({'object_pose': {'position': [0, 0, 0], 'orientation_xyzw': [0, 0, 0, 0]}},
     'object_pose.orientation_xyzw must be a rotation quaternion'),
    ({'object_pose': [0, 0, 0.25]}, 'object_pose must be an object'),
    ({'object_scale': '1'}, 'object_scale must be a positive number'),
    ({'object_scale': -1.0}, 'object_scale must be a positive number'),
    ({'object_mesh': 3}, 'object_mesh must be the path of a mesh file'),
    ({'object_mesh': None}, 'object_mesh must be the path of a mesh file'),
])
def test_a_malformed_scene_in_a_summary_is_named_by_its_key(tmp_path, change, named):
    _, summary = _box_summary(tmp_path)
    with pytest.raises(ValueError, match=f'^bag/summary.json: {named}'):
        scene_from_summary({**summary, **change}, 'bag/summary.json')
    with pytest.raises(ValueError, match='^run summary lacks object_pose$'):
        scene_from_summary({key: value for key, value in summary.items() if key != 'object_pose'})
