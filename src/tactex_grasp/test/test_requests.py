"""Request validation: malformed requests give messages, not exceptions."""

import numpy as np

from tactex_grasp.affordances import GraspParameters
from tactex_grasp.requests import resolve_request, validate_points


def test_point_validation():
    rng = np.random.default_rng(0)
    points, normals = rng.normal(size=(20, 3)) * 0.05, rng.normal(size=(20, 3))
    assert validate_points(points, normals, 10, 100) == ''
    assert 'at least 10' in validate_points(points[:3], normals[:3], 10, 100)
    assert 'at most 15' in validate_points(points, normals, 10, 15)
    bad = points.copy()
    bad[4, 1] = np.nan
    assert '1 of 20' in validate_points(bad, normals, 10, 100)
    zero = normals.copy()
    zero[2] = 0.0
    assert 'zero normal' in validate_points(points, zero, 10, 100)
    assert '1 km' in validate_points(points * 1e6, normals, 10, 100)
    # a normal of any finite length is a direction, also one whose squared length overflows
    assert validate_points(points, normals * 1e200, 10, 100) == ''


def test_request_resolution():
    defaults = GraspParameters()
    params, limit, error = resolve_request(defaults, 0, 7, [], [])
    assert error == '' and limit == 7 and params == defaults
    assert resolve_request(defaults, 3, 7, [], [])[1] == 3
    assert 'max_results' in resolve_request(defaults, -2, 7, [], [])[2]
    assert 'finite' in resolve_request(defaults, 0, 7, ['max_width'], [float('inf')])[2]
    assert 'unknown' in resolve_request(defaults, 0, 7, ['bogus'], [1.0])[2]
    assert 'min_width' in resolve_request(defaults, 0, 7, ['min_width'], [1.0])[2]
    params, _, error = resolve_request(defaults, 0, 7, ['max_width'], [0.2])
    assert error == '' and params.max_width == 0.2
