import numpy as np
import pytest

from tactex_recog.reconstruction import PoissonConfig, chamfer_distance, poisson_surface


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
