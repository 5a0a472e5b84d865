"""Validation of grasp-affordance requests (pure): every malformed input becomes a message, never an exception."""

import math

import numpy as np

from tactex_common.bounds import MAX_COORDINATE, unit_rows
from tactex_grasp.affordances import check_parameters, with_overrides

# The point-set sizes a request may carry unless the grasp node's min_points and max_points say otherwise.
DEFAULT_MIN_POINTS, DEFAULT_MAX_POINTS = 10, 200000


def validate_points(points, normals, min_points, max_points):
    """Return '' when the oriented point set is usable, else a message saying why not."""
    count = len(points)
    if count < min_points:
        return f'the point set holds {count} points; at least {min_points} are needed'
    if count > max_points:
        return f'the point set holds {count} points; at most {max_points} are accepted'
    bad = ~(np.all(np.isfinite(points), axis=1) & np.all(np.isfinite(normals), axis=1))
    if bad.any():
        return f'{int(bad.sum())} of {count} points have NaN or infinite coordinates or normals'
    lengths = unit_rows(normals)[1]
    if np.any(lengths < 1e-6):
        return f'{int(np.sum(lengths < 1e-6))} points have a zero normal'
    if np.max(np.abs(points)) > MAX_COORDINATE:
        return 'point coordinates beyond 1 km: not metres of a graspable object'
    return ''


def resolve_request(defaults, max_results, default_max_results, names, values):
    """(parameters, max_results, error): the request's overrides applied to ``defaults`` and checked."""
    if max_results < 0:
        return None, 0, f'max_results must be >= 0 (0: the default of {default_max_results}), got {max_results}'
    limit = int(max_results) or default_max_results
    if any(not math.isfinite(v) for v in values):
        return None, 0, 'override values must be finite numbers'
    try:
        params = with_overrides(defaults, list(names), list(values))
    except ValueError as error:
        return None, 0, f'bad overrides: {error}'
    error = check_parameters(params)
    return (None, 0, f'bad overrides: {error}') if error else (params, limit, '')
