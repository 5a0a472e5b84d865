"""Superquadric recovery from a sparse oriented point set (paper section 5, after Solina & Bajcsy, Jaklič).

The fit is hybrid as in the paper: a global search (scipy ``differential_evolution`` standing in for the
genetic algorithm) inside bounds taken from the point set finds the basin of the minimum, then
``least_squares`` with a robust loss refines it. The residual is the radial Euclidean distance of each point
to the surface (Jaklič et al.), which unlike the raw inside–outside value F does not favour large models;
when normals are given, the angle between each measured normal and the model's normal (the gradient of F)
is added, which pins the hidden side of a half-view point set.

Parameter vector ``x`` (11 values): sizes a1 a2 a3 [m], exponents ε1 ε2, centre tx ty tz [m], rotation
vector rx ry rz [rad] (local-to-world).
"""

from dataclasses import dataclass

import numpy as np
import trimesh
from scipy.optimize import differential_evolution, least_squares
from scipy.spatial import cKDTree
from scipy.spatial.transform import Rotation

from tactex_common.bounds import unit_rows

EPSILON_BOUNDS = (0.1, 1.9)
MIN_POINTS = 11  # one more than the parameters, or least squares is under-determined
# A touched surface spans at least this much [m] along its longest direction and across it: one place repeated,
# or points on one line, fit any superquadric with zero error, and open3d's Poisson kills the process on a set
# spanning nearly nothing instead of raising.
MIN_SPREAD = 1e-3
_NORMAL_WEIGHT = 0.002  # metres of radial error that one radian of normal error counts as


@dataclass(frozen=True)
class Superquadric:
    """A superquadric: sizes a1..a3 [m], shape exponents ε1 (z profile) and ε2 (xy section), pose."""

    sizes: tuple
    epsilons: tuple
    center: tuple
    rotation: tuple  # quaternion xyzw, local to world

    @classmethod
    def from_vector(cls, x):
        """Build from the 11-value parameter vector used by the optimiser."""
        x = np.asarray(x, dtype=float)
        return cls(tuple(x[0:3]), tuple(x[3:5]), tuple(x[5:8]), tuple(Rotation.from_rotvec(x[8:11]).as_quat()))

    def vector(self):
        """The 11-value parameter vector (sizes, exponents, centre, rotation vector)."""
        return np.concatenate([self.sizes, self.epsilons, self.center,
                               Rotation.from_quat(self.rotation).as_rotvec()])

    def to_local(self, points):
        """World points (N×3) in the superquadric frame."""
        matrix = Rotation.from_quat(self.rotation).as_matrix()
        return (np.asarray(points, dtype=float) - self.center) @ matrix

    def inside_outside(self, points):
        """F(p): < 1 inside, 1 on the surface, > 1 outside."""
        return _inside_outside(self.to_local(points), np.asarray(self.sizes), *self.epsilons)

    def radial_distance(self, points):
        """Distance of each point to the surface along the ray from the centre [m]."""
        return _radial_distance(self.to_local(points), np.asarray(self.sizes), *self.epsilons)

    def normals(self, points):
        """Unit outward model normals (normalised gradient of F) at world points."""
        local = self.to_local(points)
        gradient = _gradient(local, np.asarray(self.sizes), *self.epsilons)
        gradient /= np.maximum(np.linalg.norm(gradient, axis=1, keepdims=True), 1e-300)
        return gradient @ Rotation.from_quat(self.rotation).as_matrix().T

    def mesh(self, resolution=48):
        """Closed triangle mesh of the surface (parametric η × ω grid), in world coordinates."""
        eta = np.linspace(-np.pi / 2, np.pi / 2, resolution + 1)
        omega = np.linspace(-np.pi, np.pi, 2 * resolution, endpoint=False)
        eta, omega = np.meshgrid(eta, omega, indexing='ij')
        e1, e2 = self.epsilons
        a1, a2, a3 = self.sizes
        local = np.stack([a1 * _signed_power(np.cos(eta), e1) * _signed_power(np.cos(omega), e2),
                          a2 * _signed_power(np.cos(eta), e1) * _signed_power(np.sin(omega), e2),
                          a3 * _signed_power(np.sin(eta), e1)], axis=-1)
        rows, cols = eta.shape
        vertices = local.reshape(-1, 3)
        index = np.arange(rows * cols).reshape(rows, cols)
        nxt = np.roll(index, -1, axis=1)
        quads = np.stack([index[:-1], index[1:], nxt[1:], nxt[:-1]], axis=-1).reshape(-1, 4)
        faces = np.concatenate([quads[:, [0, 2, 1]], quads[:, [0, 3, 2]]])
        mesh = trimesh.Trimesh(vertices, faces, process=True)  # merges the pole vertices
        mesh.update_faces(mesh.nondegenerate_faces())
        mesh.remove_unreferenced_vertices()
        matrix = np.eye(4)
        matrix[:3, :3] = Rotation.from_quat(self.rotation).as_matrix()
        matrix[:3, 3] = self.center
        mesh.apply_transform(matrix)
        trimesh.repair.fix_normals(mesh)
        return mesh


@dataclass(frozen=True)
class SuperquadricFit:
    """Result of :func:`fit_superquadric`: the model, mean radial error of the inliers [m], inlier fraction."""

    model: Superquadric
    error: float
    inlier_fraction: float


def _signed_power(value, exponent):
    return np.sign(value) * np.abs(value) ** exponent


def _inside_outside(local, sizes, e1, e2):
    q = np.abs(local) / sizes
    xy = q[..., 0] ** (2.0 / e2) + q[..., 1] ** (2.0 / e2)
    return xy ** (e2 / e1) + q[..., 2] ** (2.0 / e1)


def _radial_distance(local, sizes, e1, e2):
    f = np.maximum(_inside_outside(local, sizes, e1, e2), 1e-300)
    return np.linalg.norm(local, axis=-1) * np.abs(1.0 - f ** (-e1 / 2.0))


def _gradient(local, sizes, e1, e2):
    q = np.maximum(np.abs(local) / sizes, 1e-12)
    sign = np.sign(local)
    xy = q[:, 0] ** (2.0 / e2) + q[:, 1] ** (2.0 / e2)
    common = (2.0 / e1) * xy ** (e2 / e1 - 1.0)
    return np.stack([common * q[:, 0] ** (2.0 / e2 - 1.0) * sign[:, 0] / sizes[0],
                     common * q[:, 1] ** (2.0 / e2 - 1.0) * sign[:, 1] / sizes[1],
                     (2.0 / e1) * q[:, 2] ** (2.0 / e1 - 1.0) * sign[:, 2] / sizes[2]], axis=1)


def _batch_residuals(x, points, normals):
    """Residuals (M×K) of M parameter vectors (M×11): radial distances, then weighted normal errors."""
    matrices = Rotation.from_rotvec(x[:, 8:11]).as_matrix()                       # M×3×3, local to world
    local = (points[None] - x[:, None, 5:8]) @ matrices
    sizes = x[:, None, 0:3]
    e1, e2 = x[:, None, 3], x[:, None, 4]
    q = np.maximum(np.abs(local) / sizes, 1e-12)
    qx, qy, qz = q[..., 0] ** (2.0 / e2), q[..., 1] ** (2.0 / e2), q[..., 2] ** (2.0 / e1)
    xy = qx + qy
    f = np.maximum(xy ** (e2 / e1) + qz, 1e-300)
    radial = np.linalg.norm(local, axis=-1) * np.abs(1.0 - f ** (-e1 / 2.0))
    if normals is None:
        return radial
    # Gradient of F up to the common factor 2/e1 (it is normalised): q**(2/e) / (local coordinate).
    common = xy ** (e2 / e1 - 1.0)
    safe = np.where(np.abs(local) < 1e-12, 1e-12, local)
    gradient = np.stack([common * qx / safe[..., 0], common * qy / safe[..., 1], qz / safe[..., 2]], axis=-1)
    gradient /= np.maximum(np.linalg.norm(gradient, axis=-1, keepdims=True), 1e-300)
    local_normals = normals[None] @ matrices
    return np.concatenate([radial, _NORMAL_WEIGHT * np.linalg.norm(gradient - local_normals, axis=-1)], axis=1)


def _population_cost(population, points, normals, cap):
    """Truncated mean residual of every candidate column of ``population`` (11×M), evaluated at once."""
    return np.minimum(_batch_residuals(population.T, points, normals), cap).mean(axis=1)


def _residuals(x, points, normals):
    return _batch_residuals(x[None], points, normals)[0]


_TYPICAL = np.array([0.01] * 3 + [0.1] * 2 + [0.01] * 3 + [0.1] * 3)


def _jacobian(x, points, normals, fold=False):
    """Forward-difference Jacobian with all 11 perturbations evaluated in one batch (of the residuals of
    the folded parameters with ``fold``)."""
    steps = 1.5e-8 * np.maximum(np.abs(x), _TYPICAL)
    batch = np.vstack([x, x + np.diag(steps)])
    values = _batch_residuals(_fold(batch) if fold else batch, points, normals)
    return ((values[1:] - values[0]) / steps[:, None]).T


def locally_supported(points, normals, neighbours=6, min_support=0.5, tilt=0.35, agreement=0.6, noise=0.001):
    """Mask of the points that lie on a surface with their neighbours.

    Neighbour q supports point p when q lies near p's tangent plane (offset below ``tilt`` × distance +
    ``noise`` [m]) and their normals agree (cosine above ``agreement``); p is kept when at least
    ``min_support`` of its ``neighbours`` nearest do. A gross outlier, placed and oriented at random,
    rarely is (synthetic half views, 20 % outliers: 3-8 % of them kept, under 1 % of the inliers dropped
    from 100 points up).
    """
    count = min(neighbours, len(points) - 1)
    distance, index = cKDTree(points).query(points, count + 1)
    distance, index = distance[:, 1:], index[:, 1:]
    offset = np.abs(np.einsum('ijk,ik->ij', points[index] - points[:, None], normals))
    agree = np.einsum('ijk,ik->ij', normals[index], normals) > agreement
    return ((offset < tilt * distance + noise) & agree).mean(axis=1) >= min_support


def _fold(x):
    """Parameter vector(s) (..., 11) with sizes made positive and exponents clipped into EPSILON_BOUNDS."""
    x = np.array(x, dtype=float)
    x[..., 0:3] = np.maximum(np.abs(x[..., 0:3]), 1e-4)
    x[..., 3:5] = np.clip(x[..., 3:5], *EPSILON_BOUNDS)
    return x


def _folded_residuals(x, points, normals):
    return _residuals(_fold(x), points, normals)


def _folded_jacobian(x, points, normals):
    return _jacobian(x, points, normals, fold=True)


def search_bounds(points):
    """Bounds of the global search, from the point set: sizes up to the extent, centre within the box grown by
    half the extent (a half view hides the centre behind the surface), any rotation."""
    lower, upper = points.min(axis=0), points.max(axis=0)
    extent = float(np.max(upper - lower))
    size_bounds = [(0.02 * extent, 1.0 * extent)] * 3
    center_bounds = [(lo - 0.5 * extent, hi + 0.5 * extent) for lo, hi in zip(lower, upper)]
    return size_bounds + [EPSILON_BOUNDS] * 2 + center_bounds + [(-np.pi, np.pi)] * 3


def _normal_center(points, normals):
    """Least-squares meeting point of the lines along the (inward) normals: the centre of a convex shape."""
    projector = np.eye(3)[None] - normals[:, :, None] * normals[:, None, :]
    matrix, vector = projector.sum(axis=0), np.einsum('nij,nj->i', projector, points)
    if np.linalg.cond(matrix) > 1e6:
        return points.mean(axis=0)
    return np.linalg.solve(matrix, vector)


def _initial_guesses(points, normals, bounds):
    """Moment-based guesses, each of the three axes taken as z, with round (ε = 1) and boxy (ε = 0.3)
    exponents: PCA axes of the points about their centroid; with normals, PCA axes about the normals'
    meeting point and the eigenvectors of the normals' scatter (for a box they are its face normals)."""
    center_bounds = ([b[0] for b in bounds[5:8]], [b[1] for b in bounds[5:8]])
    if normals is None:
        frames = [(points.mean(axis=0), None)]
    else:
        center = np.clip(_normal_center(points, normals), *center_bounds)
        frames = [(center, None), (center, np.linalg.eigh(normals.T @ normals)[1])]
    guesses = []
    for center, axes in frames:
        if axes is None:
            axes = np.linalg.svd(points - center, full_matrices=False)[2].T
        for shift in range(3):
            frame = np.roll(axes, shift, axis=1)
            if np.linalg.det(frame) < 0:
                frame[:, 2] *= -1.0
            sizes = np.clip(np.abs((points - center) @ frame).max(axis=0), bounds[0][0], bounds[0][1])
            rotvec = Rotation.from_matrix(frame).as_rotvec()
            for epsilon in (1.0, 0.3):
                guesses.append(np.concatenate([sizes, [epsilon, epsilon], center, rotvec]))
    return guesses


def check_spread(points, minimum):
    """Raise ValueError unless the N×3 ``points`` hold at least ``minimum`` distinct points spanning MIN_SPREAD
    along their principal direction and across it: a surface, not one place or one line."""
    distinct = np.unique(points, axis=0)
    if len(distinct) < minimum:
        raise ValueError(f'need at least {minimum} distinct points, got {len(distinct)} ({len(points)} with repeats)')
    centred = distinct - distinct.mean(axis=0)
    spans = np.ptp(centred @ np.linalg.svd(centred, full_matrices=False)[2][:2].T, axis=0)
    if not spans[0] >= MIN_SPREAD:
        raise ValueError(f'points span {spans[0]:.3g} m, less than {MIN_SPREAD:g} m: no surface of a touched object')
    if not spans[1] >= MIN_SPREAD:
        raise ValueError(f'points lie on a line: {spans[1]:.3g} m across it, less than {MIN_SPREAD:g} m')


def fit_superquadric(points, normals=None, *, seed=0, outlier_scale=None, max_generations=6, popsize=6,
                     local_starts=3, max_refinements=40):
    """Fit a superquadric to ``points`` (N×3 [m]), optionally using outward unit ``normals`` (N×3).

    ``outlier_scale`` [m] is the soft threshold of the robust loss (default 1.5 % of the point set's
    extent). ``local_starts`` moment guesses (the lowest-cost ones) join the evolution's best as starts of
    short local descents. Deterministic for a given ``seed``. Raises ValueError for too few or non-finite
    points. Returns a :class:`SuperquadricFit`; its ``error`` is the mean radial distance of the inliers and
    ``inlier_fraction`` their share: the points closer to the model than three robust standard deviations of
    the radial distances (3 × 1.4826 × their median), that threshold clipped to [0.2, 3] × outlier_scale.
    """
    points = np.asarray(points, dtype=float)
    if points.ndim != 2 or points.shape[1] != 3:
        raise ValueError(f'points must be N×3, got shape {points.shape}')
    if len(points) < MIN_POINTS:
        raise ValueError(f'a superquadric fit needs at least {MIN_POINTS} points, got {len(points)}')
    if not np.all(np.isfinite(points)):
        raise ValueError('points contain NaN or infinite values')
    if normals is not None:
        normals = np.asarray(normals, dtype=float)
        if normals.shape != points.shape or not np.all(np.isfinite(normals)):
            raise ValueError('normals must be finite and of the same shape as points')
        normals, length = unit_rows(normals)
        if np.any(length < 1e-9):
            raise ValueError('normals contain zero vectors')
    check_spread(points, MIN_POINTS)
    extent = float(np.max(np.ptp(points, axis=0)))
    scale = outlier_scale if outlier_scale is not None else 0.015 * extent

    # The global stage starts from the points their neighbours vouch for; the refinement sees every point.
    trusted = locally_supported(points, normals) if normals is not None else np.ones(len(points), bool)
    if trusted.sum() < MIN_POINTS:
        trusted[:] = True
    bounds = search_bounds(points)
    rng = np.random.default_rng(seed)
    guesses = _initial_guesses(points[trusted], None if normals is None else normals[trusted], bounds)
    lower, upper = np.array([b[0] for b in bounds]), np.array([b[1] for b in bounds])
    population = lower + rng.random((popsize * len(bounds), len(bounds))) * (upper - lower)
    population[:len(guesses)] = np.clip(guesses, lower, upper)
    # The search sees at most 80 points: enough to locate the basin, and it keeps the fit fast.
    subset = rng.choice(np.flatnonzero(trusted), size=min(int(trusted.sum()), 80), replace=False)
    sample = (points[subset], None if normals is None else normals[subset])
    cap = 4.0 * scale
    search = differential_evolution(
        _population_cost, bounds, args=sample + (cap,), init=population, maxiter=max_generations, tol=1e-4,
        mutation=(0.5, 1.0), recombination=0.9, rng=np.random.default_rng(seed), polish=False,
        vectorized=True, updating='deferred')

    # The rotation vector is valid anywhere; wide bounds keep the local stages off the search box's edge.
    lower[8:], upper[8:] = -2 * np.pi, 2 * np.pi
    # Short local descents on the trusted sample from the search's best and the best moment guesses: boxy
    # shapes have narrow basins that the evolution alone often misses (measured on synthetic half views).
    # MINPACK's Levenberg-Marquardt costs a third of the bounded trust-region solver per step; it runs
    # unbounded on the folded parameters (sizes > 0, exponents within EPSILON_BOUNDS).
    guesses = np.clip(guesses, lower, upper)
    best_guesses = guesses[np.argsort(_population_cost(guesses.T, *sample, cap))[:local_starts]]
    descents = [least_squares(_folded_residuals, x0, jac=_folded_jacobian, args=sample, method='lm',
                              x_scale='jac', max_nfev=8) for x0 in [search.x, *best_guesses]]
    ends = [np.clip(_fold(descent.x), lower, upper) for descent in descents]
    start = min(ends, key=lambda x: _population_cost(x[:, None], *sample, cap)[0])

    # Cauchy loss on every point (it all but ignores gross outliers), then a soft-L1 refit on the inliers it
    # finds, whose threshold follows the residual spread (MAD) rather than a guess of the noise.
    arguments = dict(jac=_jacobian, bounds=(lower, upper), x_scale='jac', max_nfev=max_refinements)
    refined = least_squares(_residuals, start, args=(points, normals), loss='cauchy', f_scale=scale,
                            **arguments)
    radial = Superquadric.from_vector(refined.x).radial_distance(points)
    threshold = float(np.clip(3.0 * 1.4826 * np.median(radial), 0.2 * scale, 3.0 * scale))
    inliers = radial < threshold
    if inliers.sum() >= MIN_POINTS:
        refined = least_squares(_residuals, refined.x,
                                args=(points[inliers], None if normals is None else normals[inliers]),
                                loss='soft_l1', f_scale=threshold, **arguments)
    model = Superquadric.from_vector(refined.x)
    radial = model.radial_distance(points)
    inliers = radial < threshold
    error = float(radial[inliers].mean()) if np.any(inliers) else float(radial.mean())
    return SuperquadricFit(model=model, error=error, inlier_fraction=float(inliers.mean()))


SAMPLING_RESOLUTION = 96


def sample_surface(model, count, rng, mesh=None):
    """Area-uniform samples of a superquadric surface with exact outward normals, in random order.

    ``mesh`` is ``model.mesh(SAMPLING_RESOLUTION)`` when the caller has already built it.
    """
    mesh = model.mesh(resolution=SAMPLING_RESOLUTION) if mesh is None else mesh
    points, _ = trimesh.sample.sample_surface(mesh, count, seed=int(rng.integers(2**31)))
    # Project back onto the exact surface along the ray from the centre: removes the facet chord error.
    local = model.to_local(points)
    f = _inside_outside(local, np.asarray(model.sizes), *model.epsilons)
    local *= f[:, None] ** (-model.epsilons[0] / 2.0)
    matrix = Rotation.from_quat(model.rotation).as_matrix()
    points = local @ matrix.T + model.center
    return points, model.normals(points)
