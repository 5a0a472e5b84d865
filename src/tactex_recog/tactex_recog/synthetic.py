"""Synthetic oriented point sets whose ground truth is known by construction (pure: numpy, scipy, trimesh).

The recognition tests and benchmarks draw their inputs here: superquadrics seen from one side, with noise and
outliers, and area-uniform samples of posed meshes (an idealised, complete exploration).
"""

import numpy as np
from scipy.spatial.transform import Rotation
import trimesh

from tactex_recog.superquadric import sample_surface, Superquadric


def random_superquadric(rng):
    """A superquadric of 2–5 cm half-sizes, exponents 0.3–1.2, random pose."""
    return Superquadric(tuple(rng.uniform(0.02, 0.05, 3)), tuple(rng.uniform(0.3, 1.2, 2)),
                        tuple(rng.uniform(-0.05, 0.05, 3)),
                        tuple(Rotation.random(random_state=int(rng.integers(2**31))).as_quat()))


def half_view(model, count, rng, noise=0.0005, outliers=0.0):
    """``count`` samples of the half of ``model`` facing a random direction, Gaussian ``noise`` [m] and a
    fraction of uniform ``outliers`` (with random normals). Returns (noisy points, normals, clean points)."""
    view = rng.normal(size=3)
    view /= np.linalg.norm(view)
    points, normals = sample_surface(model, 4 * count, rng)
    keep = np.flatnonzero(normals @ view > 0)[:count]
    clean, normals = points[keep], normals[keep].copy()
    noisy = clean + rng.normal(0.0, noise, clean.shape)
    bad = rng.choice(count, int(round(outliers * count)), replace=False)
    lower, upper = noisy.min(axis=0), noisy.max(axis=0)
    margin = 0.25 * (upper - lower)
    noisy[bad] = rng.uniform(lower - margin, upper + margin, (len(bad), 3))
    random_normals = rng.normal(size=(len(bad), 3))
    normals[bad] = random_normals / np.linalg.norm(random_normals, axis=1, keepdims=True)
    return noisy, normals, clean


def mesh_samples(mesh, count, rng, noise=0.0005):
    """Area-uniform noisy samples of a mesh with its face normals (an idealised, complete exploration)."""
    points, faces = trimesh.sample.sample_surface(mesh, count, seed=int(rng.integers(2**31)))
    return points + rng.normal(0.0, noise, points.shape), mesh.face_normals[faces]


def posed(mesh, rng):
    """A copy of ``mesh`` under a random rotation and translation."""
    matrix = np.eye(4)
    matrix[:3, :3] = Rotation.random(random_state=int(rng.integers(2**31))).as_matrix()
    matrix[:3, 3] = rng.uniform(-0.2, 0.2, 3)
    return mesh.copy().apply_transform(matrix)
