"""Shared fixtures: synthetic oriented point sets sampled from known shapes."""

import numpy as np
import pytest
import trimesh


def _sample_box(extents, count, seed=0, noise=0.0005, centre=(0.0, 0.0, 0.25)):
    """Area-uniform samples of a box surface with the outward face normals and Gaussian position noise."""
    mesh = trimesh.creation.box(extents)
    mesh.apply_translation(centre)
    points, faces = trimesh.sample.sample_surface(mesh, count, seed=seed)
    rng = np.random.default_rng(seed)
    return points + rng.normal(0.0, noise, points.shape), mesh.face_normals[faces]


@pytest.fixture
def sample_box():
    """The box sampler: sample_box(extents, count, seed=0, noise=0.0005) -> (points, normals)."""
    return _sample_box


@pytest.fixture(scope='session')
def pinch():
    from tactex_grasp.hand_model import PinchModel
    from tactex_sim.hand_description import default_urdf_path
    return PinchModel(default_urdf_path())
