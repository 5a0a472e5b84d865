"""Planar faces of an oriented point set by region growing (pure: numpy, scipy, shapely).

A face grows from a seed over the points' radius-neighbour graph: a neighbour joins when its normal lies within
``max_angle`` of the face normal and its distance to the face plane is below ``max_plane_distance``. The plane is
refitted (SVD of the members) as the face grows, so a gently curved surface splits into several near-planar faces
instead of one region wrapping round it. Seeds are taken in order of local flatness, which is deterministic.
"""

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree
import shapely
from shapely.geometry import MultiPoint, Polygon


@dataclass(frozen=True)
class FaceParameters:
    """Region-growing thresholds."""

    neighbour_radius: float = 0.012      # radius of the neighbour graph [m]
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


def plane_basis(normal):
    """Two unit vectors that complete ``normal`` to a right-handed orthonormal frame (u, v, normal)."""
    helper = np.array([1.0, 0.0, 0.0]) if abs(normal[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    u = np.cross(normal, helper)
    u /= np.linalg.norm(u)
    return np.stack([u, np.cross(normal, u)])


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


def grow_faces(points, normals, params=FaceParameters(), outline_radius=0.0):
    """Planar faces of the oriented point set (points, normals N×3), largest first.

    ``outline_radius`` grows each face's boundary polygon (half the spacing the contacts sample the surface at).
    Every point belongs to at most one face.
    """
    points = np.asarray(points, dtype=float)
    normals = np.asarray(normals, dtype=float)
    normals = normals / np.linalg.norm(normals, axis=1, keepdims=True)
    tree = cKDTree(points)
    neighbours = tree.query_ball_point(points, params.neighbour_radius)
    cos_angle = np.cos(params.max_angle)
    # Flat neighbourhoods first: seeds whose neighbours agree with their normal grow the cleanest faces.
    agreement = np.array([normals[n].dot(normals[i]).mean() for i, n in enumerate(neighbours)])
    order = np.lexsort((np.arange(len(points)), -agreement))
    assigned = np.zeros(len(points), dtype=bool)
    faces = []
    for seed in order:
        if assigned[seed]:
            continue
        members = [seed]
        in_face = {int(seed)}
        centre, normal = points[seed], normals[seed]
        frontier = [seed]
        while len(frontier):
            candidates = {j for i in frontier for j in neighbours[i] if not assigned[j] and j not in in_face}
            if not candidates:
                break
            candidates = np.fromiter(sorted(candidates), dtype=int)
            accept = candidates[(normals[candidates] @ normal >= cos_angle)
                                & (np.abs((points[candidates] - centre) @ normal) <= params.max_plane_distance)]
            if not len(accept):
                break
            members.extend(accept.tolist())
            in_face.update(accept.tolist())
            frontier = accept
            centre, normal = fit_plane(points[members], normals[members])
        if len(members) < params.min_points:
            continue
        assigned[members] = True
        faces.append(_face(points, normals, np.sort(np.array(members)), outline_radius))
    faces.sort(key=lambda f: -f.area)
    return faces
