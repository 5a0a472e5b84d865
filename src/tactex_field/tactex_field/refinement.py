"""Triangulation refinement and the self-estimated coverage (paper, section 3). Pure (numpy, scipy, open3d).

Two triangulations of the contact set, ``REFINE_METHODS``; the faces of either are small where contacts are
dense and large over gaps, so the centres of the largest faces are where exploration should go next.

- ``hull``: the convex hull (scipy/Qhull). Deterministic, no radius to tune, about a millisecond for a few
  thousand points; it bridges concavities (the new sources there are deleted as soon as an RCP passes them
  without contact) and, being convex, lies off the surface between two sweeps of a curved face.
- ``ball_pivoting``: the surface triangulation of the oriented contacts by ball pivoting (Bernardini et al.,
  open3d) with the given ball radii. Its faces follow the surface, so the largest span the strips left
  between neighbouring sweeps (up to twice the largest radius wide); wider holes stay open and are the grid's
  to fill. A few milliseconds for a few hundred contacts. Its open edges are the frontier of the explored
  surface: ``frontier_points`` are where that surface would continue.
"""

import numpy as np
import open3d as o3d
from scipy.spatial import ConvexHull, QhullError, cKDTree

REFINE_METHODS = ('hull', 'ball_pivoting')


def hull_triangles(points):
    """Vertices (m×3×3) of the convex hull triangles of ``points``; empty for degenerate sets."""
    points = np.asarray(points, dtype=float).reshape(-1, 3)
    if len(points) < 4:
        return np.zeros((0, 3, 3))
    try:
        hull = ConvexHull(points)
    except QhullError:  # coplanar or collinear contacts
        return np.zeros((0, 3, 3))
    return points[hull.simplices]


def surface_triangles(points, normals, radii):
    """Vertices (m×3×3) of the ball-pivoting triangulation of the oriented ``points`` (normals N×3) with balls
    of the given ``radii`` [m]; empty for fewer than three points."""
    points = np.asarray(points, dtype=float).reshape(-1, 3)
    if len(points) < 3:
        return np.zeros((0, 3, 3))
    cloud = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(points))
    cloud.normals = o3d.utility.Vector3dVector(np.asarray(normals, dtype=float).reshape(-1, 3))
    mesh = o3d.geometry.TriangleMesh.create_from_point_cloud_ball_pivoting(
        cloud, o3d.utility.DoubleVector([float(r) for r in radii]))
    return np.asarray(mesh.vertices)[np.asarray(mesh.triangles, dtype=int).reshape(-1, 3)]


def triangle_areas(triangles):
    """Areas of m triangles (m×3×3)."""
    return 0.5 * np.linalg.norm(np.cross(triangles[:, 1] - triangles[:, 0], triangles[:, 2] - triangles[:, 0]), axis=1)


def largest_face_centres(triangles, count):
    """Centroids of the ``count`` largest of the triangles (m×3×3), largest first."""
    if not len(triangles):
        return np.zeros((0, 3))
    order = np.argsort(-triangle_areas(triangles), kind='stable')[:count]
    return triangles[order].mean(axis=1)


def frontier_points(triangles, step, count, contacts, explored_radius):
    """Up to ``count`` points ``step`` [m] beyond the boundary of the triangulated surface (m×3×3 triangles).

    A boundary edge belongs to one triangle only: the explored surface ends there. Its point lies in the
    triangle's plane, across the edge from the triangle's third vertex, where the surface would continue.
    Points within ``explored_radius`` of a contact (n×3) are dropped, and of two closer than ``step`` only the
    one of the longer edge is kept; the longest edges come first (the sparsest part of the frontier).
    """
    triangles = np.asarray(triangles, dtype=float).reshape(-1, 3, 3)
    if not len(triangles) or count <= 0:
        return np.zeros((0, 3))
    # Vertex ids from the coordinates (each vertex's rows are exact copies), viewed as one opaque value each:
    # several times faster than np.unique(axis=0).
    vertices = np.ascontiguousarray(triangles.reshape(-1, 3)).view(np.dtype((np.void, 24))).ravel()
    ids = np.unique(vertices, return_inverse=True)[1].reshape(-1, 3).astype(np.int64)
    corner = np.array([[0, 1, 2], [1, 2, 0], [2, 0, 1]])   # edge (first, second) and the opposite vertex
    edges = np.sort(ids[:, corner[:, :2]], axis=2).reshape(-1, 2)
    _, inverse, counts = np.unique(edges[:, 0] * (ids.max() + 1) + edges[:, 1], return_inverse=True,
                                   return_counts=True)
    boundary = np.flatnonzero(counts[inverse] == 1)
    triangle, side = np.divmod(boundary, 3)
    a, b, c = (triangles[triangle, corner[side, k]] for k in range(3))
    along = b - a
    length = np.linalg.norm(along, axis=1)
    along /= np.maximum(length, 1e-12)[:, None]
    middle = (a + b) / 2.0
    away = middle - c
    away -= np.einsum('ij,ij->i', away, along)[:, None] * along
    norm = np.linalg.norm(away, axis=1)
    valid = norm > 1e-9
    points = middle[valid] + step * away[valid] / norm[valid, None]
    length = length[valid]
    contacts = np.asarray(contacts, dtype=float).reshape(-1, 3)
    if len(contacts) and len(points):
        unexplored = cKDTree(contacts).query(points)[0] >= explored_radius
        points, length = points[unexplored], length[unexplored]
    chosen = []
    for index in np.argsort(-length, kind='stable'):
        if all(np.linalg.norm(points[index] - points[j]) >= step for j in chosen):
            chosen.append(index)
            if len(chosen) == count:
                break
    return points[chosen].reshape(-1, 3)


def coverage_estimate(points, radius, rng, samples=2000):
    """Share of the contact hull's surface within ``radius`` of a contact: the coverage metric, measured
    against the hull instead of the (unknown) true surface. Area-uniform samples drawn with ``rng``."""
    triangles = hull_triangles(points)
    if not len(triangles):
        return 0.0
    areas = triangle_areas(triangles)
    chosen = triangles[rng.choice(len(triangles), size=samples, p=areas / areas.sum())]
    u, v = rng.random((2, samples, 1))
    flip = (u + v) > 1.0
    u, v = np.where(flip, 1.0 - u, u), np.where(flip, 1.0 - v, v)
    on_hull = chosen[:, 0] + u * (chosen[:, 1] - chosen[:, 0]) + v * (chosen[:, 2] - chosen[:, 0])
    distance, _ = cKDTree(points).query(on_hull, distance_upper_bound=radius)
    return float(np.mean(np.isfinite(distance)))


def cube_corners(centre, half_edge):
    """The eight corners of the axis-aligned cube of half-edge ``half_edge`` around ``centre``."""
    signs = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], dtype=float)
    return np.asarray(centre, dtype=float) + half_edge * signs
