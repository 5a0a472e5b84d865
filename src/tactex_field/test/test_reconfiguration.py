import numpy as np
import pytest

from tactex_field.exploration import Exploration, ExplorationConfig
from tactex_field.potential_field import DynamicPotentialField, FieldConfig, ObjectEstimate
from tactex_field.reconfiguration import LARGE, NONE, SMALL, ReconfigurationConfig, ReconfigurationObserver
from tactex_field.refinement import (coverage_estimate, cube_corners, frontier_points, hull_triangles,
                                    largest_face_centres, surface_triangles)


def test_observer_waits_for_the_window_then_escalates_after_ineffective_small_reconfigurations():
    config = ReconfigurationConfig(window=1.0, small_duration=0.5, small_attempts=2, large_timeout=1.0)
    observer = ReconfigurationObserver(config)
    modes = [(t, observer.update(t, 0.0, 0.0, 1.0, progress=0, contacts=0)) for t in np.arange(0, 12, 0.1)]
    first_small = next(t for t, m in modes if m == SMALL)
    assert 0.95 <= first_small <= 1.05  # stuck for the whole window first
    first_large = next(t for t, m in modes if m == LARGE)
    # two small ones in a row that gained nothing, then the next detection is a large one
    assert len([s for s in observer.small_times if s < first_large]) == 2
    assert observer.large_times and observer.large_times[0] == first_large


def test_progress_between_small_reconfigurations_means_escape():
    observer = ReconfigurationObserver(ReconfigurationConfig(window=0.5, small_duration=0.2, small_attempts=1))
    progress = 0
    for t in np.arange(0, 20, 0.05):
        progress += 1 if observer.mode == SMALL else 0  # every reconfiguration finds something new
        observer.update(t, 0.0, 0.0, 1.0, progress, 0)
    assert len(observer.small_times) > 5 and observer.large_times == []


def test_moving_robot_is_never_reconfigured():
    observer = ReconfigurationObserver()
    assert all(observer.update(t, 0.05, 0.05, 0.05, 0, 0) == NONE for t in np.arange(0, 10, 0.02))


def test_large_reconfiguration_ends_when_the_hand_comes_to_rest():
    observer = ReconfigurationObserver(ReconfigurationConfig(window=0.1, small_attempts=0, large_timeout=100,
                                                             min_leg_time=0.5, rest_speed=0.01))
    assert observer.update(0.0, 0, 0, 0, 0, 0) == NONE
    assert observer.update(0.2, 0, 0, 0, 0, 0) == LARGE
    assert observer.update(0.3, 0, 0, 0.2, 0, 0) == LARGE   # homing
    assert observer.update(0.6, 0, 0, 0.005, 0, 0) == LARGE  # slow, but for less than min_leg_time
    assert observer.update(0.8, 0, 0, 0.005, 0, 0) == NONE


def test_viewpoint_change_goes_back_to_the_current_viewpoint_then_on_to_the_next():
    config = ReconfigurationConfig(window=0.1, small_attempts=0, large_timeout=2.0, min_leg_time=0.5,
                                   stall_window=0.0)
    observer = ReconfigurationObserver(config, change_viewpoint=True)
    legs = []
    for t in np.arange(0.0, 8.0, 0.05):
        moving = observer.mode == LARGE and (t - observer.large_times[-1]) % 2.0 < 1.0
        if observer.update(t, 0.0, 0.0, 0.1 if moving else 0.0, 0, 0) == LARGE:
            legs.append((len(observer.large_times), observer.target))
    assert observer.viewpoint >= 2
    assert observer.viewpoint == len(observer.large_times) - (observer.mode == LARGE)  # one change each
    changes = [legs[0]] + [b for a, b in zip(legs, legs[1:]) if b != a]
    # the first large reconfiguration: way out at viewpoint 0, on to 1; the second: way out at 1, on to 2
    assert changes[:4] == [(1, 0), (1, 1), (2, 1), (2, 2)]


def test_a_stalled_exploration_changes_the_viewpoint_even_while_the_hand_moves():
    config = ReconfigurationConfig(stall_window=5.0, stall_contacts=3)
    contacts, observer = 0, ReconfigurationObserver(config, change_viewpoint=True)
    for t in np.arange(0.0, 20.0, 0.05):
        contacts += int(t < 8.0 and round(t / 0.05) % 20 == 0)  # one new contact a second, then none
        observer.update(t, 0.05, 0.05, 0.05, contacts, contacts)
    assert observer.stall_times and 9.9 <= observer.stall_times[0] <= 10.1  # the last batch of three was full at 5 s
    plain = ReconfigurationObserver(config)  # the paper's observer: no stall detection
    assert all(plain.update(t, 0.05, 0.05, 0.05, 0, 0) == NONE for t in np.arange(0.0, 20.0, 0.05))


def _pressing_run(attempts):
    """A fingertip RCP resting on a floor (z = 0.05, outward normal +z) above an attractive source inside
    the object: the pull points straight into the surface, its tangential part is zero, the RCP is stuck."""
    estimate = ObjectEstimate(np.zeros(3), np.array([0, 0, 0, 1.0]), np.full(3, 0.1))
    run = Exploration(estimate, 10**12, 0, 'dpf', FieldConfig(), ExplorationConfig(),
                      reconfiguration=ReconfigurationConfig(window=0.5, small_duration=0.5, small_attempts=attempts))
    run.field = DynamicPotentialField([[0.0, 0.0, 0.0]], FieldConfig(deletion_radius=0.001, explored_radius=0.0))
    return run


def test_small_reconfiguration_lifts_a_pressing_finger_off_the_surface():
    run = _pressing_run(attempts=3)
    position, heights = np.array([0.0, 0.0, 0.05]), []
    for k in range(40):
        in_contact = position[2] <= 0.05 + 1e-9
        velocities, viewpoint = run.step(k * 40_000_000, position[None], [0.0], 0.0, [in_contact],
                                         np.array([[0, 0, 1.0]]), np.zeros((0, 3)), np.zeros((0, 3)))
        position = position + velocities[0] * 0.04
        position[2] = max(position[2], 0.05)  # the surface stops it
        heights.append(position[2])
    first_small = run.observer.small_times[0]
    assert 0.5 <= first_small <= 0.6
    stuck = heights[:int(first_small / 0.04)]
    assert max(stuck) == 0.05  # pressed in place until the observer fired
    assert max(heights) > 0.05 + 0.003  # the inverted sources pushed it off the surface
    assert viewpoint is None


def test_large_reconfiguration_after_ineffective_small_ones_sends_the_robot_home():
    run = _pressing_run(attempts=2)
    go_home = []
    for k in range(150):  # a robot that cannot move at all: every small reconfiguration is ineffective
        _, viewpoint = run.step(k * 40_000_000, np.array([[0.0, 0.0, 0.06]]), [0.0], 0.0, [True],
                                np.array([[0, 0, 1.0]]), np.zeros((0, 3)), np.zeros((0, 3)))
        go_home.append(viewpoint == 0)
    assert len(run.observer.small_times) >= 2 and run.observer.large_times
    assert any(go_home) and go_home.index(True) * 0.04 == pytest.approx(run.observer.large_times[0], abs=1e-9)


def test_refinement_targets_the_largest_gap():
    rng = np.random.default_rng(0)
    dense = rng.normal(size=(400, 3))
    dense /= np.linalg.norm(dense, axis=1, keepdims=True)
    sparse_cap = dense[dense[:, 2] < 0.5]  # a hole around +z
    centres = largest_face_centres(hull_triangles(sparse_cap), 3)
    assert len(centres) == 3 and np.all(centres[:, 2] > 0.4)
    rng = np.random.default_rng(1)
    assert coverage_estimate(sparse_cap, 0.2, rng) < 0.9 < coverage_estimate(dense, 0.2, rng)
    assert largest_face_centres(hull_triangles(np.zeros((3, 3))), 5).shape == (0, 3)


def test_ball_pivoting_finds_the_strip_between_two_sweeps_that_the_hull_cannot():
    # Contacts on a 4 mm grid over a flat face, with a 12 mm strip (20 < x < 32 mm) never touched.
    x, y = np.meshgrid(np.arange(0.0, 0.061, 0.004), np.arange(0.0, 0.061, 0.004))
    points = np.c_[x.ravel(), y.ravel(), np.zeros(x.size)]
    points = points[(points[:, 0] < 0.0199) | (points[:, 0] > 0.0321)]
    normals = np.tile([0.0, 0.0, 1.0], (len(points), 1))
    assert len(hull_triangles(points)) == 0, 'a flat contact set has no hull'
    centres = largest_face_centres(surface_triangles(points, normals, (0.006, 0.012)), 10)
    assert len(centres) == 10
    assert np.all((centres[:, 0] > 0.02) & (centres[:, 0] < 0.032)), 'every new source lies in the strip'
    assert surface_triangles(points[:2], normals[:2], (0.006,)).shape == (0, 3, 3)


def _explored_patch():
    """Contacts on a 4 mm grid over 30 x 60 mm of a flat face (outward normal +z) that goes on beyond."""
    x, y = np.meshgrid(np.arange(0.0, 0.0301, 0.004), np.arange(0.0, 0.0601, 0.004))
    points = np.c_[x.ravel(), y.ravel(), np.zeros(x.size)]
    return points, np.tile([0.0, 0.0, 1.0], (len(points), 1))


def test_frontier_sources_lie_beyond_the_edge_of_the_explored_surface_where_it_would_continue():
    points, normals = _explored_patch()
    step = 0.008
    frontier = frontier_points(surface_triangles(points, normals, (0.006, 0.012)), step, 6, points, 0.005)
    assert len(frontier) == 6
    np.testing.assert_allclose(frontier[:, 2], 0.0, atol=1e-12)  # in the plane of the surface
    outside = (frontier[:, 0] > 0.03) | (frontier[:, 0] < 0.0) | (frontier[:, 1] > 0.06) | (frontier[:, 1] < 0.0)
    assert np.all(outside), 'every source lies beyond the explored patch'
    distance = np.linalg.norm(frontier[:, None, :2] - points[None, :, :2], axis=2).min(axis=1)
    assert np.all(distance >= 0.005) and np.all(distance <= np.hypot(step, 0.002) + 1e-9)  # 8 mm past mid-edge
    assert np.min(np.linalg.norm(frontier[:, None] - frontier[None], axis=2) + np.eye(6)) >= step
    assert frontier_points(np.zeros((0, 3, 3)), step, 6, points, 0.005).shape == (0, 3)
    # once contacts cover the ring the frontier points are in, none of those points is offered again
    assert not np.any(np.isin(frontier_points(surface_triangles(points, normals, (0.006, 0.012)), step, 6,
                                              np.vstack([points, frontier]), 0.005), frontier).all(axis=1))


def test_the_frontier_option_adds_its_sources_at_each_triangulation_and_is_off_by_default():
    patch, up = _explored_patch()
    estimate = ObjectEstimate(np.zeros(3), np.array([0, 0, 0, 1.0]), np.full(3, 0.1))
    added = {}
    for count in (0, 4):
        config = ExplorationConfig(frontier_sources=count, refine_period=0.04, isolated_contacts=False)
        run = Exploration(estimate, 10**12, 0, 'dpf+refine', FieldConfig(), config)
        run.field = DynamicPotentialField(np.zeros((0, 3)), FieldConfig())
        run.step(0, np.full((1, 3), 1.0), [0.0], 0.0, [False], np.zeros((1, 3)), patch, up)
        run.step(40_000_000, np.full((1, 3), 1.0), [0.0], 0.0, [False], np.zeros((1, 3)), np.zeros((0, 3)),
                 np.zeros((0, 3)))  # the first triangulation
        added[count] = run.field.attractive
    assert ExplorationConfig().frontier_sources == 0
    contacts = run.field.repulsive  # the patch, thinned to the repulsive spacing
    triangles = surface_triangles(contacts, run.field.repulsive_normals, config.pivot_radii)
    expected = frontier_points(triangles, config.frontier_step, 4, contacts, config.refined_radius)
    faces = config.refine_faces
    assert len(added[0]) == faces and len(added[4]) == faces + 4  # the face centres, then the frontier
    np.testing.assert_allclose(added[4][len(added[0]):], expected)


def test_isolated_contact_gets_the_charges_in_front_of_it_and_a_neighbour_does_not():
    estimate = ObjectEstimate(np.zeros(3), np.array([0, 0, 0, 1.0]), np.full(3, 0.1))
    config = ExplorationConfig(refine_period=1e9, isolated_contacts=True)
    run = Exploration(estimate, 10**12, 0, 'dpf+refine', FieldConfig(), config)
    run.field = DynamicPotentialField(np.zeros((0, 3)), FieldConfig())
    far = np.full((1, 3), 1.0)
    up = [[0.0, 0.0, 1.0]]
    run.step(0, far, [0.0], 0.0, [False], np.zeros((1, 3)), [[0.0, 0.0, 0.0]], up)
    corners = cube_corners([0, 0, 0], run.config.isolation_half_edge)
    np.testing.assert_allclose(np.sort(run.field.attractive, axis=0), np.sort(corners[corners[:, 2] > 0], axis=0))
    # four charges: the corners below the touched (upward-facing) surface would lie inside the object
    run.step(1, far, [0.0], 0.0, [False], np.zeros((1, 3)), [[0.01, 0.0, 0.0]], up)
    assert len(run.field.attractive) == 4  # the second contact has a neighbour: no new charges
    plain = Exploration(estimate, 10**12, 0, 'dpf', FieldConfig(), config)
    plain.field = DynamicPotentialField(np.zeros((0, 3)), FieldConfig())
    plain.step(0, far, [0.0], 0.0, [False], np.zeros((1, 3)), [[0.0, 0.0, 0.0]], [[0.0, 0.0, 1.0]])
    assert len(plain.field.attractive) == 0  # dpf without the improvement


def test_each_viewpoint_change_of_dpf_refine_narrows_the_explored_and_deletion_radii():
    estimate = ObjectEstimate(np.zeros(3), np.array([0, 0, 0, 1.0]), np.full(3, 0.1))
    reconfiguration = ReconfigurationConfig(stall_window=2.0, min_leg_time=0.2)
    runs = {strategy: Exploration(estimate, 10**12, 0, strategy, FieldConfig(), ExplorationConfig(refine_period=1e9),
                                  reconfiguration=reconfiguration) for strategy in ('dpf+refine', 'dpf')}
    for run in runs.values():
        for k in range(100):  # a hand at rest that touches nothing: the exploration stalls
            run.step(k * 40_000_000, np.array([[0.3, 0.0, 0.0]]), [0.0], 0.0, [False], np.zeros((1, 3)),
                     np.zeros((0, 3)), np.zeros((0, 3)))
    refined, plain = runs['dpf+refine'], runs['dpf']
    assert refined.observer.stall_times and refined.observer.viewpoint >= 1
    scale = ExplorationConfig().viewpoint_radius_scale ** refined.observer.viewpoint
    floor = FieldConfig().repulsive_spacing
    assert refined.field.config.explored_radius == pytest.approx(max(FieldConfig().explored_radius * scale, floor))
    assert refined.field.config.deletion_radius == pytest.approx(max(FieldConfig().deletion_radius * scale, floor))
    assert plain.observer.viewpoint == 0 and plain.field.config == FieldConfig()  # the paper's dpf: unchanged


@pytest.mark.parametrize('spacing, per_period', [(0.0, 10), (0.005, 0)])
def test_a_gap_no_finger_reaches_gathers_a_source_per_triangulation_unless_refine_spacing_keeps_one(spacing,
                                                                                                     per_period):
    # The flat face with an untouched strip of 12 mm: every triangulation finds the same ten faces in it.
    x, y = np.meshgrid(np.arange(0.0, 0.061, 0.004), np.arange(0.0, 0.061, 0.004))
    points = np.c_[x.ravel(), y.ravel(), np.zeros(x.size)]
    points = points[(points[:, 0] < 0.0199) | (points[:, 0] > 0.0321)]
    up = np.tile([0.0, 0.0, 1.0], (len(points), 1))
    estimate = ObjectEstimate(np.zeros(3), np.array([0, 0, 0, 1.0]), np.full(3, 0.1))
    config = ExplorationConfig(refine_faces=10, refine_period=0.04, isolated_contacts=False, refine_spacing=spacing)
    run = Exploration(estimate, 10**12, 0, 'dpf+refine', FieldConfig(), config)
    run.field = DynamicPotentialField(np.zeros((0, 3)), FieldConfig())
    far, none = np.full((1, 3), 1.0), np.zeros((0, 3))  # the one RCP stays away: nothing is deleted
    run.step(0, far, [0.0], 0.0, [False], np.zeros((1, 3)), points, up)
    counts = []
    for k in range(1, 5):
        run.step(k * 40_000_000, far, [0.0], 0.0, [False], np.zeros((1, 3)), none, none)
        counts.append(len(run.field.attractive))
    assert counts[0] == 10 and np.all(np.diff(counts) == per_period)
    in_strip = (run.field.attractive[:, 0] > 0.02) & (run.field.attractive[:, 0] < 0.032)
    assert np.all(in_strip)
