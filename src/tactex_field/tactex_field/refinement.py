"""Triangulation refinement and the self-estimated coverage (paper, section 3). Pure numpy/scipy.

Method: the convex hull of the contact set (scipy/Qhull). Its faces are small where contacts are dense and
large over gaps, so the centres of the largest faces are where exploration should go next. The hull is
deterministic, needs no tuning radius, and costs about a millisecond for a few thousand points; it
over-bridges concavities, where the new sources are deleted as soon as an RCP passes them without contact.
"""

import numpy as np
from scipy.spatial import ConvexHull, QhullError, cKDTree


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


def triangle_areas(triangles):
    """Areas of m triangles (m×3×3)."""
    return 0.5 * np.linalg.norm(np.cross(triangles[:, 1] - triangles[:, 0], triangles[:, 2] - triangles[:, 0]), axis=1)


def largest_face_centres(points, count):
    """Centroids of the ``count`` largest hull faces of the contact set, largest first."""
    triangles = hull_triangles(points)
    if not len(triangles):
        return np.zeros((0, 3))
    order = np.argsort(-triangle_areas(triangles), kind='stable')[:count]
    return triangles[order].mean(axis=1)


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
