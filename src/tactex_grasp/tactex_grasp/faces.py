"""Planar faces of an oriented point set by region growing (pure: numpy, scipy, shapely).

A face grows from a seed over the points' nearest-neighbour graph: a neighbour joins when its normal lies within
``max_angle`` of the face normal and its distance to the face plane is below ``max_plane_distance``. The plane is
refitted (least squares) as the face grows, so a gently curved surface splits into several near-planar faces
instead of one region wrapping round it. Seeds are taken in order of local flatness, which is deterministic.
"""

from dataclasses import dataclass, replace

import numpy as np
from scipy.sparse import csr_matrix
from scipy.spatial import cKDTree
import shapely
from shapely.geometry import Polygon

from tactex_common.bounds import unit_rows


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

    def from_plane(self, uv):
        """3D points of plane coordinates ``uv`` (N×2)."""
        return self.centre + np.asarray(uv, dtype=float) @ self.basis

    def boundary(self):
        """3D vertices (M×3) of the boundary polygon, without the closing repeat."""
        return face_boundaries([self])[0]


def face_boundaries(faces):
    """The 3D boundary vertices (M×3, without the closing repeat) of each face, in one vectorised shapely pass."""
    rings = shapely.get_exterior_ring([face.polygon for face in faces])
    coordinates, owner = shapely.get_coordinates(rings, return_index=True)
    ends = np.cumsum(np.bincount(owner, minlength=len(faces)))
    return [face.from_plane(uv[:-1]) for face, uv in zip(faces, np.split(coordinates, ends[:-1]))]


def cross(a, b):
    """Cross product over the last axis of 3-vectors (np.cross costs ~50 µs of axis handling per call here)."""
    return np.stack([a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1], a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2],
                     a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]], axis=-1)


def plane_basis(normal):
    """Two unit vectors u, v that complete ``normal`` to a right-handed orthonormal frame (u, v, normal): (2, 3)
    for one normal, (M, 2, 3) for M normals (M×3)."""
    normal = np.asarray(normal, dtype=float)
    helper = np.where(np.abs(normal[..., :1]) < 0.9, [1.0, 0.0, 0.0], [0.0, 1.0, 0.0])
    u = cross(normal, helper)
    u /= np.sqrt(np.einsum('...i,...i->...', u, u))[..., None]
    return np.stack([u, cross(normal, u)], axis=-2)


def fit_planes(points, normals, regions):
    """Least-squares plane of each region (an index array into ``points``): (centroids F×3, unit normals F×3,
    each oriented like the mean of its sensed ``normals``)."""
    members = np.concatenate(regions)
    sizes = np.array([len(region) for region in regions])
    starts = np.concatenate([[0], np.cumsum(sizes)[:-1]])
    centres = np.add.reduceat(points[members], starts, axis=0) / sizes[:, None]
    offsets = points[members] - np.repeat(centres, sizes, axis=0)
    covariances = np.add.reduceat(np.einsum('ni,nj->nij', offsets, offsets), starts, axis=0) / sizes[:, None, None]
    fitted = np.linalg.eigh(covariances)[1][:, :, 0]
    mean_normals = np.add.reduceat(normals[members], starts, axis=0) / sizes[:, None]
    # Few or collinear points leave the fitted normal undetermined; the sensed normals are the better estimate then.
    undetermined = (sizes < 3) | (np.abs(np.einsum('fi,fi->f', fitted, mean_normals))
                                  < 0.5 * np.linalg.norm(mean_normals, axis=1))
    fitted = np.where(undetermined[:, None], mean_normals, fitted)
    fitted /= np.linalg.norm(fitted, axis=1, keepdims=True)
    fitted *= np.where(np.einsum('fi,fi->f', fitted, mean_normals) >= 0, 1.0, -1.0)[:, None]
    return centres, fitted


def _faces(points, normals, regions, outline_radius):
    """The Face of each member-index array in ``regions``; the outlines are built in one vectorised shapely pass."""
    if not regions:
        return []
    centres, plane_normals = fit_planes(points, normals, regions)
    bases = plane_basis(plane_normals)
    sizes = [len(members) for members in regions]
    # In-plane coordinates of every member about its face's centre.
    uv = np.einsum('nj,nij->ni', points[np.concatenate(regions)] - np.repeat(centres, sizes, axis=0),
                   np.repeat(bases, sizes, axis=0))
    # Each contact stands for a small patch of surface, so the outline is the hull grown by that radius.
    hulls = shapely.convex_hull(shapely.multipoints(uv, indices=np.repeat(np.arange(len(regions)), sizes)))
    outlines = shapely.normalize(shapely.buffer(hulls, outline_radius, quad_segs=4))
    faces = []
    for members, centre, normal, basis, outline in zip(regions, centres, plane_normals, bases, outlines):
        polygon = outline if isinstance(outline, Polygon) else Polygon()
        faces.append(Face(centre=centre, normal=normal, basis=basis, members=members, polygon=polygon,
                          area=float(polygon.area)))
    return faces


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


class PlanningError(ValueError):
    """A point set the planner refuses: planning it would take more memory or time than a request may."""


# Entries of the padded neighbour array (4 bytes each) one request may need. The array is N x the largest degree,
# and a point can be among the nearest neighbours of many more points than its own ``count`` (a hub).
MAX_PADDED_NEIGHBOURS = 50_000_000


def padded_neighbours(graph):
    """The CSR graph's rows as an (N, max degree) index array padded with N (a sentinel index); PlanningError
    when that array would exceed MAX_PADDED_NEIGHBOURS entries.

    Gathering a frontier's neighbours is then one fancy index instead of a ragged slice per row.
    """
    n = graph.shape[0]
    degrees = np.diff(graph.indptr)
    if n * int(degrees.max(initial=0)) > MAX_PADDED_NEIGHBOURS:
        raise PlanningError(f'one of the {n} points neighbours {int(degrees.max())} others: the neighbour graph '
                            f'would exceed {MAX_PADDED_NEIGHBOURS} entries (lower neighbour_count or '
                            'neighbour_radius)')
    padded = np.full((n, max(int(degrees.max(initial=0)), 1)), n, dtype=graph.indices.dtype)
    rows = np.repeat(np.arange(n), degrees)
    padded[rows, np.arange(len(rows)) - graph.indptr[rows]] = graph.indices
    return padded


def grow_faces(points, normals, params=FaceParameters(), outline_radius=0.0):
    """Planar faces of the oriented point set (points, normals N×3), largest first.

    ``outline_radius`` grows each face's boundary polygon (half the spacing the contacts sample the surface at).
    Every point belongs to at most one face; of points repeated exactly, only the first.
    """
    points = np.asarray(points, dtype=float)
    normals = np.asarray(normals, dtype=float)
    # Exact repeats add nothing to a face, but they tie in the nearest-neighbour query: each links to the same
    # few, whose degree (the padded neighbour array's width) then grows to the number of repeats.
    _, first = np.unique(points, axis=0, return_index=True)
    if len(first) < len(points):
        kept = np.sort(first)
        return [replace(face, members=kept[face.members])
                for face in grow_faces(points[kept], normals[kept], params, outline_radius)]
    normals = unit_rows(normals)[0]
    graph = neighbour_graph(points, params.neighbour_count, params.neighbour_radius)
    # Flat neighbourhoods first: seeds whose neighbours agree with their normal grow the cleanest faces.
    rows = np.repeat(np.arange(len(points)), np.diff(graph.indptr))
    agreement = np.bincount(rows, np.einsum('ij,ij->i', normals[rows], normals[graph.indices]),
                            minlength=len(points)) / np.maximum(np.diff(graph.indptr), 1)
    order = np.lexsort((np.arange(len(points)), -agreement))
    cos_angle = np.cos(params.max_angle)
    neighbours = padded_neighbours(graph)
    # One row per point, (x, y, z, 1, nx, ny, nz): a wave gathers its candidates' rows once, and rowsᵀ·rows[:, :4]
    # gives the sums of the moments (count, sum of points, of outer products, of normals) in one product.
    moment_rows = np.hstack([points, np.ones((len(points), 1)), normals])
    # free[i]: point i is in no face yet and not in the growing one; the sentinel index N is never free.
    free = np.ones(len(points) + 1, dtype=bool)
    free[-1] = False
    # Points of a region that stayed too small are not tried as seeds again (they may still join a face).
    tried = np.zeros(len(points), dtype=bool)
    slot = np.zeros(len(points) + 1, dtype=np.intp)
    regions = []
    for seed in order:
        if not free[seed] or tried[seed]:
            continue
        members = [np.array([seed])]
        free[seed] = False
        normal = normals[seed]
        # Running moment sums give the members' centroid and covariance without refitting from scratch.
        moments = np.outer(moment_rows[seed], moment_rows[seed, :4])
        count = fitted_count = 1
        centre = points[seed]
        frontier = members[0]
        while len(frontier):
            candidates = neighbours[frontier].ravel()
            candidates = candidates[free[candidates]]
            # Drop repeats without sorting: the last occurrence of an index wins its slot and is the one kept.
            slot[candidates] = np.arange(len(candidates))
            candidates = candidates[slot[candidates] == np.arange(len(candidates))]
            candidate_rows = moment_rows[candidates]
            offset = candidate_rows[:, :3] @ normal - centre @ normal
            joins = (candidate_rows[:, 4:] @ normal >= cos_angle) & (np.abs(offset) <= params.max_plane_distance)
            if not joins.any():
                break
            frontier = candidates[joins]
            free[frontier] = False
            members.append(frontier)
            joined = candidate_rows[joins]
            moments += joined.T @ joined[:, :4]
            count = moments[3, 3]
            centre = moments[:3, 3] / count
            # Refit once the face has grown by a fifth: the plane barely moves in between.
            if count >= 3 and count >= 1.2 * fitted_count:
                fitted_count = count
                fitted = np.linalg.eigh(moments[:3, :3] / count - np.outer(centre, centre))[1][:, 0]
                normal_sum = moments[4:, 3]
                # Collinear members leave the fitted normal undetermined; keep the sensed one then.
                if abs(fitted @ normal_sum) >= 0.5 * np.linalg.norm(normal_sum):
                    normal = fitted if fitted @ normal_sum >= 0 else -fitted
        members = np.concatenate(members)
        if count < params.min_points:
            free[members] = True
            tried[members] = True
            continue
        regions.append(np.sort(members))
    faces = _faces(points, normals, regions, outline_radius)
    faces.sort(key=lambda f: -f.area)
    return faces
