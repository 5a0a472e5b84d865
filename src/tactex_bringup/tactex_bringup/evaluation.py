"""Evaluation metrics of an explored contact point set against the object surface.

The metrics that read ground-truth meshes (README, Summary JSON). Surface coverage is the
fraction of area-uniform surface samples that lie closer than a radius to some
contact point; accuracy is the mean distance of the contact points to the surface.
"""

import dataclasses
import math

import numpy as np
import trimesh
from scipy.spatial import cKDTree

from tactex_bringup.bag_io import SCENE_KEYS
from tactex_sim.objects import SceneObject

# Fewer samples make coverage too coarse to compare runs (1e-4 resolution).
MIN_SAMPLE_COUNT = 10_000


def scene_from_summary(summary: dict, source='run summary') -> SceneObject:
    """The SceneObject a run summary describes (object_mesh, object_scale, object_pose), to re-score a bag.

    Raises ValueError naming ``source`` and the key when one is missing or malformed (ObjectError, a
    ValueError too, when the mesh does not load).
    """
    missing = [key for key in SCENE_KEYS if key not in summary]
    if missing:
        raise ValueError(f'{source} lacks {", ".join(missing)}')
    mesh, scale, pose = summary['object_mesh'], summary['object_scale'], summary['object_pose']
    if not isinstance(mesh, str) or not mesh:
        raise ValueError(f'{source}: object_mesh must be the path of a mesh file, got {mesh!r}')
    if not (is_number(scale) and scale > 0):
        raise ValueError(f'{source}: object_scale must be a positive number, got {scale!r}')
    if not isinstance(pose, dict):
        raise ValueError(f'{source}: object_pose must be an object with position and orientation_xyzw')
    position = _numbers(pose, 'position', 3, source)
    orientation = _numbers(pose, 'orientation_xyzw', 4, source)
    if not any(orientation):
        raise ValueError(f'{source}: object_pose.orientation_xyzw must be a rotation quaternion, got all zeros')
    scene = SceneObject(name=str(summary['object']), mesh_path=mesh, scale=float(scale), position=position,
                        orientation=orientation, extents=(0.0, 0.0, 0.0))
    lower, upper = scene.world_mesh().bounds
    return dataclasses.replace(scene, extents=tuple(float(v) for v in upper - lower))


def is_number(value) -> bool:
    """Whether ``value`` is a finite number as JSON has them (a boolean, which Python counts as an int, is not)."""
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


def _numbers(pose: dict, key: str, count: int, source) -> tuple:
    """``pose[key]`` as a tuple of ``count`` floats; ValueError naming ``source`` and the key otherwise."""
    if key not in pose:
        raise ValueError(f'{source}: object_pose lacks {key}')
    value = pose[key]
    if not (isinstance(value, (list, tuple)) and len(value) == count and all(map(is_number, value))):
        raise ValueError(f'{source}: object_pose.{key} must be {count} finite numbers, got {value!r}')
    return tuple(float(v) for v in value)


def surface_samples(mesh: trimesh.Trimesh, count: int = 20000, seed: int = 0) -> np.ndarray:
    """Return (count, 3) points sampled uniformly by area on the mesh surface.

    The same mesh, count and seed always give the same samples. Raises ValueError
    for count < MIN_SAMPLE_COUNT.
    """
    if count < MIN_SAMPLE_COUNT:
        raise ValueError(f'surface sample count must be at least {MIN_SAMPLE_COUNT}: {count}')
    samples, _ = trimesh.sample.sample_surface(mesh, count, seed=seed)
    return np.asarray(samples)


def coverage(points: np.ndarray, samples: np.ndarray, radius: float) -> float:
    """Return the fraction of surface samples closer than `radius` [m] to any point.

    Returns 0.0 when there are no points.
    """
    points, samples = _as_points(points), _as_points(samples)
    _check_coverage_inputs(samples, radius)
    if len(points) == 0:
        return 0.0
    distances, _ = cKDTree(points).query(samples, distance_upper_bound=radius)
    return float(np.mean(np.isfinite(distances)))


def coverage_curve(
    points: np.ndarray,
    stamps: np.ndarray,
    samples: np.ndarray,
    radius: float,
    times: np.ndarray,
) -> np.ndarray:
    """Return the coverage at each of `times`, counting the points stamped at or before it.

    `stamps` holds one time per point (any unit shared with `times`). Each value equals
    coverage() of the points stamped up to that time.
    """
    points, samples = _as_points(points), _as_points(samples)
    _check_coverage_inputs(samples, radius)
    stamps = np.asarray(stamps, dtype=float).reshape(-1)
    if len(stamps) != len(points):
        raise ValueError(f'need one stamp per point: {len(stamps)} stamps, {len(points)} points')
    times = np.asarray(times, dtype=float).reshape(-1)

    by_stamp = np.argsort(stamps, kind='stable')
    sorted_stamps = stamps[by_stamp]
    covered = np.zeros(len(samples), dtype=bool)
    curve = np.zeros(len(times))
    added = 0
    # Walk the times in order, querying only the new points against the samples not
    # yet covered, so the whole curve costs about one coverage() call.
    for time_index in np.argsort(times, kind='stable'):
        available = int(np.searchsorted(sorted_stamps, times[time_index], side='right'))
        if available > added:
            uncovered = np.flatnonzero(~covered)
            new_points = points[by_stamp[added:available]]
            distances, _ = cKDTree(new_points).query(
                samples[uncovered], distance_upper_bound=radius
            )
            covered[uncovered[np.isfinite(distances)]] = True
            added = available
        curve[time_index] = np.mean(covered)
    return curve


def mean_distance_to_surface(points: np.ndarray, mesh: trimesh.Trimesh) -> float:
    """Return the mean unsigned distance [m] of the points to the mesh surface (nan if none)."""
    points = _as_points(points)
    if len(points) == 0:
        return float('nan')
    _, distances, _ = trimesh.proximity.closest_point(mesh, points)
    return float(np.mean(distances))


def summarize_metrics(
    points: np.ndarray,
    scene_object: SceneObject,
    sample_count: int = 20000,
    seed: int = 0,
) -> dict:
    """Return the run metrics of contact points on a scene object.

    Keys: 'coverage_5mm' and 'coverage_10mm' (fractions of the surface) and
    'chamfer_contacts_to_surface_mm' (mean contact-to-surface distance, nan for no points).
    """
    mesh = scene_object.world_mesh()
    samples = surface_samples(mesh, sample_count, seed)
    return {
        'coverage_5mm': coverage(points, samples, 0.005),
        'coverage_10mm': coverage(points, samples, 0.010),
        'chamfer_contacts_to_surface_mm': 1000.0 * mean_distance_to_surface(points, mesh),
    }


def _as_points(points) -> np.ndarray:
    array = np.asarray(points, dtype=float)
    if array.size == 0:
        return np.zeros((0, 3))
    if array.ndim != 2 or array.shape[1] != 3:
        raise ValueError(f'points must be an (N, 3) array, got shape {array.shape}')
    if not np.all(np.isfinite(array)):
        raise ValueError('points must be finite')
    return array


def _check_coverage_inputs(samples: np.ndarray, radius: float) -> None:
    if len(samples) == 0:
        raise ValueError('coverage needs surface samples, got none')
    if not radius > 0.0:
        raise ValueError(f'coverage radius must be positive: {radius}')
