"""Planar faces of an oriented point set by region growing (pure: numpy, scipy, shapely).

A face grows from a seed over the points' nearest-neighbour graph: a neighbour joins when its normal lies within
``max_angle`` of the face normal and its distance to the face plane is below ``max_plane_distance``. The plane is
refitted (least squares) as the face grows, so a gently curved surface splits into several near-planar faces
instead of one region wrapping round it. Seeds are taken in order of local flatness, which is deterministic.
"""

from dataclasses import dataclass
import math

import numpy as np
from scipy.sparse import csr_matrix
from scipy.spatial import cKDTree
import shapely
from shapely.geometry import MultiPoint, Polygon


@dataclass(frozen=True)
class FaceParameters:
    """Region-growing thresholds."""

    neighbour_count: int = 12            # nearest neighbours linked in the neighbour graph
    neighbour_radius: float = 0.025      # ... up to this distance [m]
    max_angle: float = 0.35              # normal deviation from the face normal for a point to join [rad]
    max_plane_distance: float = 0.004    # point-to-plane distance for a point to join [m]
    min_points: int = 6                  # faces with fewer members are dropped


@dataclass(frozen=True)
class Face:
    """A planar face: plane (centre, unit normal), members, boundary polygon in plane coordinates."""

    centre: np.ndarray          # (3,) centroid of the members
    normal: np.ndarray          # (3,) unit, oriented like the members' sensed normals
    basis: np.ndarray           # (2, 3) orthonormal in-plane axes u, v
    members: np.ndarray         # indices into the point set
    polygon: Polygon            # boundary in (u, v) plane coordinates about ``centre``
    area: float                 # polygon area [m^2]

    def to_plane(self, points):
        """(u, v) coordinates of ``points`` (N×3) projected into this face's plane."""
        return (np.asarray(points, dtype=float) - self.centre) @ self.basis.T

    def from_plane(self, uv):
        """3D points of plane coordinates ``uv`` (N×2)."""
        return self.centre + np.asarray(uv, dtype=float) @ self.basis

    def boundary(self):
        """3D vertices (M×3) of the boundary polygon, without the closing repeat."""
        return self.from_plane(np.asarray(self.polygon.exterior.coords)[:-1])


def cross(a, b):
    """Cross product of two 3-vectors (np.cross costs ~50 µs of axis handling per call here)."""
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


def plane_basis(normal):
    """Two unit vectors that complete ``normal`` to a right-handed orthonormal frame (u, v, normal)."""
    helper = np.array([1.0, 0.0, 0.0]) if abs(normal[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    u = cross(normal, helper)
    u /= math.sqrt(u @ u)
    return np.stack([u, cross(normal, u)])


def fit_plane(points, normals):
    """Least-squares plane of ``points``: (centroid, unit normal oriented like the mean of ``normals``)."""
    centre = points.mean(axis=0)
    normal = np.linalg.svd(points - centre, full_matrices=False)[2][-1] if len(points) >= 3 else normals.mean(axis=0)
    mean_normal = normals.mean(axis=0)
    # Few or collinear points leave the SVD normal undetermined; the sensed normals are the better estimate then.
    if len(points) < 3 or abs(np.dot(normal, mean_normal)) < 0.5 * np.linalg.norm(mean_normal):
        normal = mean_normal
    normal = normal / np.linalg.norm(normal)
    return centre, (normal if np.dot(normal, mean_normal) >= 0 else -normal)


def _face(points, normals, members, outline_radius):
    centre, normal = fit_plane(points[members], normals[members])
    basis = plane_basis(normal)
    uv = (points[members] - centre) @ basis.T
    # Each contact stands for a small patch of surface, so the outline is the hull grown by that radius.
    polygon = MultiPoint(uv).convex_hull.buffer(outline_radius, quad_segs=4)
    polygon = shapely.normalize(polygon) if isinstance(polygon, Polygon) else Polygon()
    return Face(centre=centre, normal=normal, basis=basis, members=np.asarray(members), polygon=polygon,
                area=float(polygon.area))


def neighbour_graph(points, count, radius):
    """Symmetric CSR adjacency of each point's ``count`` nearest neighbours within ``radius``.

    Nearest neighbours adapt to the contact density: sparse regions link up to ``radius`` away, dense ones stay
    local, so the graph stays O(N·count) for dense sets.
    """
    n = len(points)
    k = min(count + 1, n)
    distances, indices = cKDTree(points).query(points, k=k, distance_upper_bound=radius)
    rows = np.repeat(np.arange(n), k)
    valid = np.isfinite(distances.ravel()) & (indices.ravel() != rows)
    rows, cols = rows[valid], indices.ravel()[valid]
    graph = csr_matrix((np.ones(len(rows), dtype=bool), (rows, cols)), shape=(n, n))
    return (graph + graph.T).tocsr()


def _gather(indptr, indices, rows):
    """Concatenated CSR column indices of ``rows`` (vectorised row slicing)."""
    starts, lengths = indptr[rows], indptr[rows + 1] - indptr[rows]
    offsets = np.repeat(starts - np.cumsum(lengths) + lengths, lengths)
    return indices[offsets + np.arange(lengths.sum())]


def grow_faces(points, normals, params=FaceParameters(), outline_radius=0.0):
    """Planar faces of the oriented point set (points, normals N×3), largest first.

    ``outline_radius`` grows each face's boundary polygon (half the spacing the contacts sample the surface at).
    Every point belongs to at most one face.
    """
    points = np.asarray(points, dtype=float)
    normals = np.asarray(normals, dtype=float)
    normals = normals / np.linalg.norm(normals, axis=1, keepdims=True)
    graph = neighbour_graph(points, params.neighbour_count, params.neighbour_radius)
    # Flat neighbourhoods first: seeds whose neighbours agree with their normal grow the cleanest faces.
    rows = np.repeat(np.arange(len(points)), np.diff(graph.indptr))
    agreement = np.bincount(rows, np.einsum('ij,ij->i', normals[rows], normals[graph.indices]),
                            minlength=len(points)) / np.maximum(np.diff(graph.indptr), 1)
    order = np.lexsort((np.arange(len(points)), -agreement))
    cos_angle = np.cos(params.max_angle)
    assigned = np.zeros(len(points), dtype=bool)
    # Points of a region that stayed too small are not tried as seeds again (they may still join a face).
    tried = np.zeros(len(points), dtype=bool)
    in_face = np.zeros(len(points), dtype=bool)
    faces = []
    for seed in order:
        if assigned[seed] or tried[seed]:
            continue
        members = [np.array([seed])]
        in_face[seed] = True
        centre, normal = points[seed], normals[seed]
        # Running sums give the members' covariance without refitting from scratch at every wave.
        total, total_outer, count = points[seed].copy(), np.outer(points[seed], points[seed]), 1
        normal_sum = normals[seed].copy()
        fitted_count = 1
        frontier = np.array([seed])
        while len(frontier):
            candidates = np.unique(_gather(graph.indptr, graph.indices, frontier))
            candidates = candidates[~assigned[candidates] & ~in_face[candidates]]
            accept = candidates[(normals[candidates] @ normal >= cos_angle)
                                & (np.abs((points[candidates] - centre) @ normal) <= params.max_plane_distance)]
            if not len(accept):
                break
            in_face[accept] = True
            members.append(accept)
            frontier = accept
            total += points[accept].sum(axis=0)
            total_outer += points[accept].T @ points[accept]
            normal_sum += normals[accept].sum(axis=0)
            count += len(accept)
            centre = total / count
            # Refit once the face has grown by a fifth: the plane barely moves in between.
            if count >= 3 and count >= 1.2 * fitted_count:
                fitted_count = count
                fitted = np.linalg.eigh(total_outer / count - np.outer(centre, centre))[1][:, 0]
                # Collinear members leave the fitted normal undetermined; keep the sensed one then.
                if abs(fitted @ normal_sum) >= 0.5 * np.linalg.norm(normal_sum):
                    normal = fitted if fitted @ normal_sum >= 0 else -fitted
        members = np.concatenate(members)
        in_face[members] = False
        if count < params.min_points:
            tried[members] = True
            continue
        assigned[members] = True
        faces.append(_face(points, normals, np.sort(members), outline_radius))
    faces.sort(key=lambda f: -f.area)
    return faces
