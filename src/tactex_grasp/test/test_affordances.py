"""The filter pipeline, the grasp points and the ranking."""

import math

import numpy as np
import pytest
from shapely.geometry import box as shapely_box

from tactex_grasp import faces as faces_module
from tactex_grasp.affordances import (GraspParameters, PlanningError, candidate_pairs, check_parameters,
                                      evaluate_pairs, face_distance, face_size, grasping_frames, mutual_visibility,
                                      parallelism, plan_grasps, with_overrides)
from tactex_grasp.faces import Face, face_boundaries, grow_faces, plane_basis


def square_face(centre, normal, half=0.02, offset=(0.0, 0.0)):
    """A square face of side 2*half in the plane through ``centre`` with ``normal``, shifted in-plane."""
    normal = np.asarray(normal, float) / np.linalg.norm(normal)
    basis = plane_basis(normal)
    polygon = shapely_box(offset[0] - half, offset[1] - half, offset[0] + half, offset[1] + half)
    return Face(centre=np.asarray(centre, float), normal=normal, basis=basis, members=np.arange(4),
                polygon=polygon, area=polygon.area)


PARAMS = GraspParameters(min_axis_tilt=0.0)


def test_parallelism_measures_the_angle_between_opposing_normals():
    a = np.array([0.0, -1.0, 0.0])
    assert parallelism(a, np.array([0.0, 1.0, 0.0]), PARAMS) == pytest.approx(1.0)
    tilted = np.array([0, math.cos(0.2), math.sin(0.2)])
    assert parallelism(a, tilted, PARAMS) == pytest.approx(1 - 0.2 / PARAMS.max_parallel_angle)
    # One row per pair: perpendicular and same-facing normals are rejected.
    assert parallelism(np.tile(a, (2, 1)), np.array([[1.0, 0, 0], [0, -1.0, 0]]), PARAMS).tolist() == [0.0, 0.0]


def test_face_size_rejects_faces_outside_the_thresholds():
    params = GraspParameters(min_face_area=1e-4, max_face_area=1e-2)
    small, good, huge = 0.64e-4, 16e-4, 144e-4          # m^2
    assert face_size(small, good, params) == 0.0
    assert face_size(good, huge, params) == 0.0
    assert 0.0 < face_size(good, good, params) < 1.0
    assert face_size(np.array([small, good]), np.array([good, good]), params).tolist() == [0.0, face_size(good, good,
                                                                                                           params)]


def test_mutual_visibility_is_the_overlap_in_the_grasping_plane():
    a = square_face([0, -0.03, 0.25], [0, -1, 0])
    # Face b shifted 1 cm along the plane's first axis: half of each face overlaps the other.
    b_basis = plane_basis(np.array([0.0, 1.0, 0.0]))
    b = square_face([0, 0.03, 0.25] + 0.01 * b_basis[0], [0, 1, 0])
    far = square_face([0.2, 0.03, 0.25], [0, 1, 0])
    _, origins, bases = grasping_frames(np.array([a.centre, a.centre]), np.array([a.normal, a.normal]),
                                        np.array([b.centre, far.centre]), np.array([b.normal, far.normal]))
    values, overlaps = mutual_visibility(face_boundaries([a, a]), face_boundaries([b, far]), [a.area, a.area],
                                         [b.area, far.area], origins, bases, PARAMS)
    assert overlaps[0].area == pytest.approx(0.03 * 0.04, rel=1e-6)
    assert values[0] == pytest.approx(0.75, rel=1e-6)
    assert values[1] == 0.0


def test_face_distance_keeps_widths_within_the_spread():
    params = GraspParameters(min_width=0.01, max_width=0.1)
    outputs = face_distance(np.array([0.005, 0.12, 0.04, 0.08]), params)
    assert outputs[0] == outputs[1] == 0.0
    assert outputs[2] > outputs[3] > 0.0


def test_only_faces_whose_outward_normals_point_apart_are_pinched():
    outside = [square_face([0.0, -0.03, 0.25], [0, -1, 0]), square_face([0.0, 0.03, 0.25], [0, 1, 0])]
    # The two walls of a 6 cm slot: the same planes, their outward normals facing each other across the gap.
    slot = [square_face([0.0, -0.03, 0.25], [0, 1, 0]), square_face([0.0, 0.03, 0.25], [0, -1, 0])]
    assert len(evaluate_pairs(outside, [(0, 1)], PARAMS)) == 1
    assert evaluate_pairs(slot, [(0, 1)], PARAMS) == []


def test_grasp_points_are_the_overlap_centre_on_each_face():
    a = square_face([0.0, -0.03, 0.25], [0, -1, 0], half=0.02)
    b = square_face([0.01, 0.03, 0.26], [0, 1, 0], half=0.02)
    far = square_face([0.2, 0.03, 0.25], [0, 1, 0])
    affordances = evaluate_pairs([a, b, far], [(0, 2), (0, 1)], PARAMS)
    assert len(affordances) == 1, 'the pair without overlap is rejected'
    affordance = affordances[0]
    assert (affordance.face_a, affordance.face_b) == (0, 1)
    # The overlap of the two squares seen along y is x in [-0.01, 0.02], z in [0.24, 0.27].
    assert affordance.grasp_point_a == pytest.approx([0.005, -0.03, 0.255], abs=1e-9)
    assert affordance.grasp_point_b == pytest.approx([0.005, 0.03, 0.255], abs=1e-9)
    assert affordance.width == pytest.approx(0.06)
    assert abs(affordance.approach @ (affordance.grasp_point_b - affordance.grasp_point_a)) < 1e-9


def test_box_affordances_are_the_opposing_side_pairs_ranked_by_score(sample_box):
    points, normals = sample_box((0.09, 0.06, 0.05), 3000, seed=2)
    result = plan_grasps(points, normals, GraspParameters(max_width=0.1))
    assert result.affordances, 'a box has graspable opposing faces'
    scores = [a.score for a in result.affordances]
    assert scores == sorted(scores, reverse=True)
    widths = sorted(round(a.width, 2) for a in result.affordances)
    # Across y (6 cm) and x (9 cm); the vertical pair is rejected by the approach filter (from above).
    assert widths == [0.06, 0.09]
    best = result.affordances[0]
    assert best.width == pytest.approx(0.06, abs=0.003)
    vertical = plan_grasps(points, normals, GraspParameters(max_width=0.1, min_axis_tilt=0.0))
    assert sorted(round(a.width, 2) for a in vertical.affordances) == [0.05, 0.06, 0.09]


def test_the_candidate_pairs_lose_no_affordance_of_all_pairs_and_skip_the_far_ones(sample_box):
    # Two boxes 30 cm apart: no pinch spans them, and their faces' pairs are not even formed.
    points, normals = sample_box((0.09, 0.06, 0.05), 3000, seed=2)
    points, normals = np.vstack([points, points + [0.3, 0.0, 0.0]]), np.vstack([normals, normals])
    params = GraspParameters(max_width=0.1, min_axis_tilt=0.0)
    faces = grow_faces(points, normals, params.face_parameters(), params.outline_radius)
    every_pair = [(i, j) for i in range(len(faces)) for j in range(i + 1, len(faces))]
    everything = evaluate_pairs(faces, every_pair, params)
    candidates = candidate_pairs(faces, params)
    assert len(everything) == 6  # three opposing side pairs per box
    assert [(x.face_a, x.face_b, x.score) for x in evaluate_pairs(faces, candidates, params)] == \
        [(x.face_a, x.face_b, x.score) for x in everything]
    opposing = sum(1 for i, j in every_pair if faces[i].normal @ faces[j].normal < -math.cos(params.max_parallel_angle))
    assert len(candidates) == opposing // 2  # the same box's pairs only, not the other box's


def test_the_candidate_pairs_are_every_pair_in_reach_nearly_opposing_also_with_large_faces():
    rng = np.random.default_rng(4)
    normals = rng.normal(size=(300, 3))
    faces = [square_face(c, n, half=h) for c, n, h in zip(rng.random((300, 3)) * 0.3, normals,
                                                           rng.choice([0.005, 0.01, 0.08], 300, p=[0.6, 0.38, 0.02]))]
    faces.append(square_face((0.15, 0.15, 0.0), (0.0, 0.0, 1.0), half=0.2))   # a plate spanning the set
    params = GraspParameters(max_width=0.1)
    centres = np.array([f.centre for f in faces])
    radii = np.array([np.max(np.linalg.norm(np.asarray(f.polygon.exterior.coords), axis=1)) for f in faces])
    expected = [(i, j) for i in range(len(faces)) for j in range(i + 1, len(faces))
                if np.linalg.norm(centres[i] - centres[j]) <= params.max_width + radii[i] + radii[j]
                and faces[i].normal @ faces[j].normal < -math.cos(params.max_parallel_angle)]
    assert [tuple(pair) for pair in candidate_pairs(faces, params)] == expected
    assert len(expected) > 100 and any(len(faces) - 1 in pair for pair in expected)


def test_a_point_set_whose_faces_would_form_too_many_pairs_is_refused(sample_box):
    points, normals = sample_box((0.09, 0.06, 0.05), 3000, seed=2)
    planned = plan_grasps(points, normals, GraspParameters(), max_pairs=1000).affordances
    assert planned
    # normals whose squared length overflows are directions all the same
    assert [a.score for a in plan_grasps(points, 1e200 * normals, GraspParameters()).affordances] == \
        [a.score for a in planned]
    with pytest.raises(PlanningError, match='candidate pairs, more than the 2 a request may'):
        plan_grasps(points, normals, GraspParameters(), max_pairs=2)


def test_a_neighbour_graph_too_large_to_pad_is_refused(sample_box, monkeypatch):
    points, normals = sample_box((0.09, 0.06, 0.05), 3000, seed=2)
    monkeypatch.setattr(faces_module, 'MAX_PADDED_NEIGHBOURS', 3000 * 10)
    with pytest.raises(PlanningError, match='neighbour graph would exceed 30000 entries'):
        plan_grasps(points, normals, GraspParameters(neighbour_count=20))


def test_overrides_and_parameter_checks():
    params = with_overrides(GraspParameters(), ['max_width', 'min_face_points'], [0.2, 5.0])
    assert params.max_width == 0.2 and params.min_face_points == 5 and isinstance(params.min_face_points, int)
    with pytest.raises(ValueError, match='unknown'):
        with_overrides(GraspParameters(), ['no_such'], [1.0])
    with pytest.raises(ValueError, match='values'):
        with_overrides(GraspParameters(), ['max_width'], [])
    assert check_parameters(GraspParameters()) == ''
    assert 'max_width' in check_parameters(GraspParameters(min_width=0.2, max_width=0.1))
    assert 'neighbour_radius' in check_parameters(GraspParameters(neighbour_radius=-1.0))
    assert 'min_face_points' in check_parameters(with_overrides(GraspParameters(), ['min_face_points'], [2.5]))
    # a count says what it must be whichever way it is wrong; a huge one would size the neighbour graph
    assert check_parameters(with_overrides(GraspParameters(), ['neighbour_count'], [256])) == ''
    for bad in (-3.0, 0.0, 2.5, 257, 1e12):
        assert check_parameters(with_overrides(GraspParameters(), ['neighbour_count'], [bad])).startswith(
            "parameter 'neighbour_count' must be an integer in [1, 256], got ")
    assert 'max_parallel_angle' in check_parameters(GraspParameters(max_parallel_angle=float('nan')))
    # what the grasp node's descriptors also declare: angles up to a right angle, a centre cell from 0.1 mm
    assert check_parameters(GraspParameters(max_parallel_angle=2.0)) == \
        "parameter 'max_parallel_angle' must be in [0, 1.5708], got 2.0"
    assert 'centre_cell' in check_parameters(GraspParameters(centre_cell=1e-300))
    assert 'max_width' in check_parameters(GraspParameters(max_width=1e300))
