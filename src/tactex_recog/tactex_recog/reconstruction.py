"""Surface reconstruction of a sparse oriented tactile point set: open3d screened Poisson (Kazhdan et al.).

Poisson interpolates the irregular contact density into a watertight surface, from which uniform-density
descriptors can be computed (paper section 5). Vertices of low octree density are extrapolation far from
any contact; a quantile of them is trimmed. open3d runs single-threaded here: with several threads its
Poisson solver is not reproducible.

Shape prior: a 60 s exploration leaves a third to a half of the surface untouched (mostly the underside), and
Poisson closes such a hole with a bulge that misses a box's flat bottom by a centimetre. When a superquadric
fit explains the contacts (inlier fraction at least ``prior_min_inliers``), oriented samples of it are added
where no contact lies within ``prior_gap``, at the contacts' spacing, and only within ``prior_hull_margin``
× extent outside the contacts' convex hull: a superquadric is symmetric, and far beyond the explored region
(below a cone's base) its mirror half is a guess. On 60 s explorations of 8-10 cm objects it brings the mean
Chamfer distance from about 3.6 mm down to about 2 mm (bench/results/recognition.md).
"""

from dataclasses import dataclass

import numpy as np
import open3d as o3d
from scipy.spatial import ConvexHull, QhullError, cKDTree
import trimesh

from tactex_common.bounds import MAX_COORDINATE, unit_rows
from tactex_recog.superquadric import SAMPLING_RESOLUTION, check_spread, sample_surface

MIN_POINTS = 20


@dataclass(frozen=True)
class PoissonConfig:
    """Octree ``depth``, bounding-box ``scale``, the fraction of lowest-density vertices removed, and the
    superquadric shape prior (see the module docstring; lengths in metres)."""

    depth: int = 6
    scale: float = 1.3
    density_quantile: float = 0.02
    shape_prior: bool = True
    prior_min_inliers: float = 0.95
    prior_gap: float = 0.008
    prior_hull_margin: float = 0.2
    prior_samples: int = 3000
    prior_seed: int = 0

    def validate(self):
        """Raise ValueError naming a bad setting."""
        if not 3 <= int(self.depth) <= 10:
            raise ValueError(f'Poisson depth must be in [3, 10], got {self.depth}')
        if not (np.isfinite(self.scale) and 1.0 <= self.scale <= 3.0):
            raise ValueError(f'Poisson scale must be in [1, 3], got {self.scale}')
        if not (np.isfinite(self.density_quantile) and 0.0 <= self.density_quantile < 0.5):
            raise ValueError(f'density quantile must be in [0, 0.5), got {self.density_quantile}')
        if not (np.isfinite(self.prior_min_inliers) and 0.0 <= self.prior_min_inliers <= 1.0):
            raise ValueError(f'prior_min_inliers must be in [0, 1], got {self.prior_min_inliers}')
        if not (np.isfinite(self.prior_gap) and self.prior_gap > 0.0):
            raise ValueError(f'prior_gap must be positive, got {self.prior_gap}')
        if not (np.isfinite(self.prior_hull_margin) and self.prior_hull_margin >= 0.0):
            raise ValueError(f'prior_hull_margin must be non-negative, got {self.prior_hull_margin}')
        if not 100 <= int(self.prior_samples) <= 100000:
            raise ValueError(f'prior_samples must be in [100, 100000], got {self.prior_samples}')


def check_oriented_points(points, normals, minimum, maximum=None):
    """Return (points, unit normals) as float arrays or raise ValueError saying what is wrong; at least
    ``minimum`` points and, when given, at most ``maximum``."""
    points, normals = np.asarray(points, dtype=float), np.asarray(normals, dtype=float)
    if points.ndim != 2 or points.shape[1] != 3 or normals.shape != points.shape:
        raise ValueError(f'points and normals must both be N×3, got {points.shape} and {normals.shape}')
    if len(points) < minimum:
        raise ValueError(f'need at least {minimum} points, got {len(points)}')
    if maximum is not None and len(points) > maximum:
        raise ValueError(f'at most {maximum} points per request (parameter max_points), got {len(points)}')
    if not (np.all(np.isfinite(points)) and np.all(np.isfinite(normals))):
        raise ValueError('points or normals contain NaN or infinite values')
    if np.max(np.abs(points)) > MAX_COORDINATE:  # open3d's Poisson crashes the process on coordinates near 1e38
        raise ValueError(f'point coordinates beyond {MAX_COORDINATE:g} m: not metres of a touched object')
    normals, length = unit_rows(normals)
    if np.any(length < 1e-9):
        raise ValueError('normals contain zero vectors')
    check_spread(points, minimum)
    return points, normals


def shape_prior_samples(points, fit, config=PoissonConfig()):
    """Oriented samples (M×3 points, M×3 normals) of the superquadric ``fit`` over the unexplored surface
    near the contacts ``points``; none when the fit does not explain the contacts (see the module docstring)."""
    empty = np.zeros((0, 3)), np.zeros((0, 3))
    if fit.inlier_fraction < config.prior_min_inliers:
        return empty
    try:
        hull = ConvexHull(points)
    except QhullError:  # flat or degenerate contact set: no volume to bound the prior by
        return empty
    mesh = fit.model.mesh(resolution=SAMPLING_RESOLUTION)
    samples, sample_normals = sample_surface(fit.model, int(config.prior_samples),
                                             np.random.default_rng(config.prior_seed), mesh)
    tree = cKDTree(points)
    outside = (samples @ hull.equations[:, :3].T + hull.equations[:, 3]).max(axis=1)
    extent = float(np.max(np.ptp(points, axis=0)))
    wanted = (tree.query(samples)[0] > config.prior_gap) & (outside < config.prior_hull_margin * extent)
    # As dense as the contacts: the prior fills holes, it must not outweigh what was touched.
    spacing = max(float(np.median(tree.query(points, 2)[0][:, 1])), 1e-3)
    area = mesh.area * wanted.sum() / len(samples)
    chosen = np.flatnonzero(wanted)[:int(area / spacing ** 2)]  # area-uniform samples: any subset is too
    return samples[chosen], sample_normals[chosen]


def poisson_surface(points, normals, config=PoissonConfig(), prior=None):
    """Watertight-ish triangle mesh (trimesh) of the oriented set (outward normals), density-trimmed;
    completed by the superquadric ``prior`` (a SuperquadricFit of the same points) when given and enabled.

    Raises ValueError for too few or invalid points or a bad config, and when Poisson yields no surface.
    """
    config.validate()
    points, normals = check_oriented_points(points, normals, MIN_POINTS)
    if prior is not None and config.shape_prior:
        extra_points, extra_normals = shape_prior_samples(points, prior, config)
        points, normals = np.vstack([points, extra_points]), np.vstack([normals, extra_normals])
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
