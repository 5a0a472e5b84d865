import numpy as np
import pytest

from tactex_recog.reconstruction import (PoissonConfig, chamfer_distance, check_oriented_points, poisson_surface,
                                         shape_prior_samples)
from tactex_recog.superquadric import fit_superquadric


def test_poisson_of_a_sampled_sphere_is_close_to_it(rng, synthetic):
    sphere = synthetic.shapes['sphere']()
    points, normals = synthetic.mesh_samples(sphere, 400, rng)
    surface = poisson_surface(points, normals)
    symmetric, _, _ = chamfer_distance(surface, sphere)
    assert symmetric < 0.002


def test_poisson_is_deterministic(rng, synthetic):
    points, normals = synthetic.mesh_samples(synthetic.shapes['box'](), 300, rng)
    first, second = poisson_surface(points, normals), poisson_surface(points, normals)
    np.testing.assert_array_equal(first.vertices, second.vertices)
    np.testing.assert_array_equal(first.faces, second.faces)


def test_density_trimming_removes_vertices(rng, synthetic):
    points, normals = synthetic.mesh_samples(synthetic.shapes['cylinder'](), 300, rng)
    full = poisson_surface(points, normals, PoissonConfig(density_quantile=0.0))
    trimmed = poisson_surface(points, normals, PoissonConfig(density_quantile=0.2))
    assert len(trimmed.vertices) < 0.9 * len(full.vertices)


def _top_and_sides(mesh, count, rng, synthetic):
    """Samples of ``mesh`` without its underside: what a hand reaching from above touches in 60 s."""
    points, normals = synthetic.mesh_samples(mesh, 3 * count, rng)
    keep = np.flatnonzero(normals[:, 2] > -0.5)[:count]
    return points[keep], normals[keep]


def test_superquadric_prior_closes_the_unexplored_underside_of_a_box(rng, synthetic):
    box = synthetic.shapes['box']()
    points, normals = _top_and_sides(box, 400, rng, synthetic)
    fit = fit_superquadric(points, normals)
    prior_points, _ = shape_prior_samples(points, fit)
    assert len(prior_points) > 50 and np.all(prior_points[:, 2] < points[:, 2].max())
    plain = chamfer_distance(poisson_surface(points, normals), box)[0]
    completed = chamfer_distance(poisson_surface(points, normals, prior=fit), box)[0]
    assert completed < 0.6 * plain and completed < 0.0035


def test_prior_is_not_used_when_the_superquadric_misses_the_contacts(rng, synthetic):
    points, normals = _top_and_sides(synthetic.shapes['box'](), 300, rng, synthetic)
    fit = fit_superquadric(points, normals)
    strict = PoissonConfig(prior_min_inliers=min(1.0, fit.inlier_fraction + 0.01))
    assert len(shape_prior_samples(points, fit, strict)[0]) == 0
    np.testing.assert_array_equal(poisson_surface(points, normals, strict, prior=fit).vertices,
                                  poisson_surface(points, normals, strict).vertices)


def test_poisson_rejects_bad_input(rng, synthetic):
    points, normals = synthetic.mesh_samples(synthetic.shapes['sphere'](), 100, rng)
    with pytest.raises(ValueError, match='at least'):
        poisson_surface(points[:5], normals[:5])
    bad = normals.copy()
    bad[0] = np.inf
    with pytest.raises(ValueError, match='NaN or infinite'):
        poisson_surface(points, bad)
    with pytest.raises(ValueError, match='depth'):
        poisson_surface(points, normals, PoissonConfig(depth=12))
    with pytest.raises(ValueError, match='quantile'):
        poisson_surface(points, normals, PoissonConfig(density_quantile=float('nan')))
    with pytest.raises(ValueError, match='prior_gap'):
        poisson_surface(points, normals, PoissonConfig(prior_gap=0.0))
    # One place repeated, or a spread of nanometres far out or of subnormal coordinates: open3d's Poisson
    # would kill the process on them, not raise.
    tiny = np.random.default_rng(3).uniform(-1.0, 1.0, (60, 3))
    for place in (999.0 + 1e-9 * tiny, 1e-40 * tiny):
        with pytest.raises(ValueError, match='less than 0.001 m'):
            poisson_surface(place, normals[:60])
    # Repeats count once: one or two places repeated are not a surface, nor are points on one line (each would
    # fit a superquadric with no error at all).
    for places in (np.zeros((60, 3)), np.repeat([[0.0, 0.0, 0.0], [0.001, 0.0, 0.0]], 30, axis=0)):
        with pytest.raises(ValueError, match=r'need at least 20 distinct points, got [12] \(60 with repeats\)'):
            poisson_surface(places, normals[:60])
    line = np.c_[np.linspace(0.0, 0.05, 60), 2.0 * np.linspace(0.0, 0.05, 60), np.zeros(60)]
    with pytest.raises(ValueError, match='points lie on a line'):
        poisson_surface(line, normals[:60])
    # Normals of any finite length are directions, also those whose squared length overflows.
    assert np.allclose(check_oriented_points(points, 1e200 * normals, 30)[1], normals / np.linalg.norm(
        normals, axis=1, keepdims=True))
    # Finite but far: open3d's Poisson would kill the process on float32's largest values.
    with pytest.raises(ValueError, match='beyond 1000 m'):
        poisson_surface(points + 3e38, normals)
    # A request's size is bounded where the service asks it to be (its max_points).
    assert len(check_oriented_points(points, normals, 30, maximum=len(points))[0]) == len(points)
    with pytest.raises(ValueError, match=f'at most 50 points per request .parameter max_points., got {len(points)}'):
        check_oriented_points(points, normals, 30, maximum=50)
