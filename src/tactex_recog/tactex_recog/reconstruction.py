"""Surface reconstruction of a sparse oriented tactile point set: open3d screened Poisson (Kazhdan et al.).

Poisson interpolates the irregular contact density into a watertight surface, from which uniform-density
descriptors can be computed (paper section 5). Vertices of low octree density are extrapolation far from
any contact; a quantile of them is trimmed. open3d runs single-threaded here: with several threads its
Poisson solver is not reproducible.
"""

from dataclasses import dataclass

import numpy as np
import open3d as o3d
import trimesh

MIN_POINTS = 20


@dataclass(frozen=True)
class PoissonConfig:
    """Octree ``depth``, bounding-box ``scale`` and the fraction of lowest-density vertices removed."""

    depth: int = 6
    scale: float = 1.3
    density_quantile: float = 0.02

    def validate(self):
        """Raise ValueError naming a bad setting."""
        if not 3 <= int(self.depth) <= 10:
            raise ValueError(f'Poisson depth must be in [3, 10], got {self.depth}')
        if not (np.isfinite(self.scale) and 1.0 <= self.scale <= 3.0):
            raise ValueError(f'Poisson scale must be in [1, 3], got {self.scale}')
        if not (np.isfinite(self.density_quantile) and 0.0 <= self.density_quantile < 0.5):
            raise ValueError(f'density quantile must be in [0, 0.5), got {self.density_quantile}')


def check_oriented_points(points, normals, minimum):
    """Return (points, unit normals) as float arrays or raise ValueError saying what is wrong."""
    points, normals = np.asarray(points, dtype=float), np.asarray(normals, dtype=float)
    if points.ndim != 2 or points.shape[1] != 3 or normals.shape != points.shape:
        raise ValueError(f'points and normals must both be N×3, got {points.shape} and {normals.shape}')
    if len(points) < minimum:
        raise ValueError(f'need at least {minimum} points, got {len(points)}')
    if not (np.all(np.isfinite(points)) and np.all(np.isfinite(normals))):
        raise ValueError('points or normals contain NaN or infinite values')
    length = np.linalg.norm(normals, axis=1, keepdims=True)
    if np.any(length < 1e-9):
        raise ValueError('normals contain zero vectors')
    return points, normals / length


def poisson_surface(points, normals, config=PoissonConfig()):
    """Watertight-ish triangle mesh (trimesh) of the oriented set (outward normals), density-trimmed.

    Raises ValueError for too few or invalid points or a bad config, and when Poisson yields no surface.
    """
    config.validate()
    points, normals = check_oriented_points(points, normals, MIN_POINTS)
    cloud = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(points))
    cloud.normals = o3d.utility.Vector3dVector(normals)
    with o3d.utility.VerbosityContextManager(o3d.utility.VerbosityLevel.Error):
        mesh, densities = o3d.geometry.TriangleMesh.create_from_point_cloud_poisson(
            cloud, depth=int(config.depth), scale=float(config.scale), linear_fit=False, n_threads=1)
    densities = np.asarray(densities)
    if len(densities) == 0:
        raise ValueError('Poisson reconstruction produced no surface')
    if config.density_quantile > 0.0:
        mesh.remove_vertices_by_mask(densities < np.quantile(densities, config.density_quantile))
    # The implicit function's zero set can leave small detached shells far from the contacts.
    clusters, _, areas = mesh.cluster_connected_triangles()
    if len(areas):
        mesh.remove_triangles_by_mask(np.asarray(clusters) != int(np.argmax(np.asarray(areas))))
        mesh.remove_unreferenced_vertices()
    result = trimesh.Trimesh(np.asarray(mesh.vertices), np.asarray(mesh.triangles), process=True)
    if len(result.faces) == 0:
        raise ValueError('Poisson reconstruction produced no surface')
    return result


def chamfer_distance(mesh_a, mesh_b, count=20000, seed=0):
    """Symmetric mean surface-to-surface distance [m] of area-uniform samples (a metric, not used to recognise).

    Returns (symmetric mean, mean a→b, mean b→a).
    """
    from scipy.spatial import cKDTree
    a, _ = trimesh.sample.sample_surface(mesh_a, count, seed=seed)
    b, _ = trimesh.sample.sample_surface(mesh_b, count, seed=seed + 1)
    a_to_b = float(cKDTree(b).query(a)[0].mean())
    b_to_a = float(cKDTree(a).query(b)[0].mean())
    return 0.5 * (a_to_b + b_to_a), a_to_b, b_to_a
