import numpy as np
import pytest

from tactex_recog.superquadric import MIN_POINTS, Superquadric, fit_superquadric, locally_supported, sample_surface


def test_samples_lie_on_the_surface_and_normals_point_out(rng, synthetic):
    model = synthetic.random_superquadric(rng)
    points, normals = sample_surface(model, 500, rng)
    np.testing.assert_allclose(model.inside_outside(points), 1.0, atol=1e-9)
    assert np.all(model.radial_distance(points) < 1e-9)
    outward = model.inside_outside(points + 1e-4 * normals)
    assert np.all(outward > 1.0)


def test_radial_distance_of_a_sphere_is_the_distance_to_it():
    sphere = Superquadric((0.03, 0.03, 0.03), (1.0, 1.0), (0.1, 0.0, 0.2), (0.0, 0.0, 0.0, 1.0))
    points = np.array([[0.1, 0.0, 0.25], [0.1, 0.01, 0.2], [0.18, 0.0, 0.2]])
    np.testing.assert_allclose(sphere.radial_distance(points), [0.02, 0.02, 0.05], atol=1e-12)


@pytest.mark.parametrize('count,outliers,limit', [(300, 0.0, 0.0006), (300, 0.2, 0.0006), (30, 0.2, 0.0015)])
def test_fit_recovers_half_views(count, outliers, limit, synthetic):
    rng = np.random.default_rng(3)
    errors = []
    for trial in range(6):
        model = synthetic.random_superquadric(rng)
        points, normals, clean = synthetic.half_view(model, count, rng, outliers=outliers)
        fit = fit_superquadric(points, normals, seed=trial)
        errors.append(fit.model.radial_distance(clean).mean())
    assert np.mean(errors) < limit


def test_local_support_separates_gross_outliers_from_the_surface(synthetic):
    rng = np.random.default_rng(4)
    kept_inliers, kept_outliers = [], []
    for _ in range(5):
        points, normals, clean = synthetic.half_view(synthetic.random_superquadric(rng), 200, rng, outliers=0.2)
        outlier = np.linalg.norm(points - clean, axis=1) > 0.003
        supported = locally_supported(points, normals)
        kept_inliers.append(supported[~outlier].mean())
        kept_outliers.append(supported[outlier].mean())
    assert np.mean(kept_inliers) > 0.97 and np.mean(kept_outliers) < 0.15


def test_fit_without_normals_finds_a_sphere(rng):
    sphere = Superquadric((0.04, 0.04, 0.04), (1.0, 1.0), (0.0, 0.0, 0.25), (0.0, 0.0, 0.0, 1.0))
    points, _ = sample_surface(sphere, 200, rng)
    fit = fit_superquadric(points + rng.normal(0, 0.0005, points.shape), seed=1)
    np.testing.assert_allclose(fit.model.sizes, 0.04, atol=0.002)
    np.testing.assert_allclose(fit.model.center, sphere.center, atol=0.002)
    assert fit.error < 0.001 and fit.inlier_fraction > 0.95


def test_fit_is_deterministic(rng, synthetic):
    points, normals, _ = synthetic.half_view(synthetic.random_superquadric(rng), 100, rng)
    first = fit_superquadric(points, normals, seed=5)
    second = fit_superquadric(points, normals, seed=5)
    np.testing.assert_array_equal(first.model.vector(), second.model.vector())


def test_fit_rejects_bad_input(rng, synthetic):
    points, normals, _ = synthetic.half_view(synthetic.random_superquadric(rng), 50, rng)
    with pytest.raises(ValueError, match='at least'):
        fit_superquadric(points[:MIN_POINTS - 1])
    bad = points.copy()
    bad[3, 1] = np.nan
    with pytest.raises(ValueError, match='NaN'):
        fit_superquadric(bad)
    with pytest.raises(ValueError, match='same shape'):
        fit_superquadric(points, normals[:-1])
    with pytest.raises(ValueError, match='zero'):
        fit_superquadric(points, np.zeros_like(normals))
    # a line of points, or a few places repeated, would fit with no error at all
    with pytest.raises(ValueError, match='line'):
        fit_superquadric(np.outer(np.linspace(0.0, 0.05, 40), [1.0, 2.0, 0.0]))
    with pytest.raises(ValueError, match='distinct'):
        fit_superquadric(np.repeat(points[:2], 20, axis=0))


def test_mesh_is_closed_and_matches_the_model(rng, synthetic):
    model = synthetic.random_superquadric(rng)
    mesh = model.mesh(resolution=64)
    assert mesh.is_watertight
    assert np.max(model.radial_distance(mesh.vertices)) < 1e-9
