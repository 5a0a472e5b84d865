"""Synthetic oriented point sets shared by the tactex_recog tests (ground truth is known by construction)."""

from types import SimpleNamespace

import numpy as np
import pytest
import trimesh

from tactex_recog.synthetic import half_view, mesh_samples, posed, random_superquadric


SHAPES = {
    'sphere': lambda: trimesh.creation.icosphere(subdivisions=4, radius=0.04),
    'box': lambda: trimesh.creation.box(extents=(0.10, 0.07, 0.05)),
    'cylinder': lambda: trimesh.creation.cylinder(radius=0.035, height=0.10, sections=64),
}


@pytest.fixture
def rng():
    return np.random.default_rng(7)


@pytest.fixture(scope='session')
def synthetic():
    """The generators above (test modules cannot import conftest under --import-mode=importlib)."""
    return SimpleNamespace(random_superquadric=random_superquadric, half_view=half_view,
                           mesh_samples=mesh_samples, posed=posed, shapes=SHAPES)
