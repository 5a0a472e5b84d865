import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from tactex_field.exploration import Exploration, ExplorationConfig, validate_goal
from tactex_field.potential_field import DynamicPotentialField, FieldConfig, ObjectEstimate, SourceGrid, tangential


def random_field(seed=0):
    rng = np.random.default_rng(seed)
    field = DynamicPotentialField(rng.uniform(-0.1, 0.1, (40, 3)), FieldConfig(softening=0.003))
    field.repulsive = rng.uniform(-0.1, 0.1, (15, 3))
    return field, rng


def test_gradient_matches_finite_differences():
    field, rng = random_field()
    points = rng.uniform(-0.12, 0.12, (20, 3))
    h = 1e-6
    numeric = np.stack([(field.potential(points + h * e) - field.potential(points - h * e)) / (2 * h)
                        for e in np.eye(3)], axis=1)
    np.testing.assert_allclose(field.gradient(points), numeric, rtol=1e-5, atol=1e-3)


def test_velocity_points_down_the_potential_and_respects_the_speed_limit():
    field, rng = random_field(1)
    points = rng.uniform(-0.12, 0.12, (50, 3))
    v = field.velocities(points)
    assert np.all(np.linalg.norm(v, axis=1) <= field.config.max_speed + 1e-12)
    step = 1e-5 * v / np.maximum(np.linalg.norm(v, axis=1, keepdims=True), 1e-12)
    assert np.all(field.potential(points + step) < field.potential(points))


def test_single_attractive_source_pulls_and_repulsive_pushes():
    attract = DynamicPotentialField([[0.0, 0.0, 0.0]])
    assert attract.velocities([[0.1, 0.0, 0.0]])[0, 0] < 0
    repel = DynamicPotentialField(np.zeros((0, 3)))
    repel.repulsive = np.zeros((1, 3))
    assert repel.velocities([[0.1, 0.0, 0.0]])[0, 0] > 0


def test_grid_covers_the_estimated_box_plus_margin():
    estimate = ObjectEstimate(np.array([0.1, 0.2, 0.3]), np.array([0, 0, 0, 1.0]), np.array([0.2, 0.1, 0.06]))
    sources = SourceGrid(estimate, 0.02, 0.01).points
    np.testing.assert_allclose(sources.mean(axis=0), estimate.center, atol=1e-9)
    extent = sources.max(axis=0) - sources.min(axis=0)
    assert np.all(extent <= estimate.size + 0.02 + 1e-9) and np.all(extent >= estimate.size + 0.02 - 0.02)
    # the count the field node checks a goal with, computed without the lattice, is the lattice's own
    assert SourceGrid.counts(estimate.size, 0.02, 0.01).tolist() == [12, 7, 5]
    assert len(sources) == 12 * 7 * 5


def test_the_grid_grows_a_slab_on_each_face_a_contact_comes_close_to_up_to_its_limit():
    rotation = Rotation.from_euler('z', 0.3)
    estimate = ObjectEstimate(np.array([0.1, 0.2, 0.3]), rotation.as_quat(), np.array([0.1, 0.06, 0.04]))
    grid = SourceGrid(estimate, 0.01, 0.02)
    initial = rotation.inv().apply(grid.points - estimate.center)
    bottom = initial[:, 2].min()
    assert grid.grow(rotation.apply([[0.0, 0.0, bottom + 0.02]]) + estimate.center, 0.01, 0.02, 0.05).shape == (0, 3)
    added = rotation.inv().apply(grid.grow(rotation.apply([[0.0, 0.0, bottom + 0.005]]) + estimate.center,
                                           0.01, 0.02, 0.05) - estimate.center)
    # two layers below the old bottom, on the same lattice, over the whole face
    np.testing.assert_allclose(np.unique(added[:, 2].round(9)), [bottom - 0.02, bottom - 0.01], atol=1e-9)
    assert len(added) == 2 * len(np.unique(initial[:, :2].round(9), axis=0))
    lattice = np.concatenate([initial, added])
    assert len(np.unique(lattice.round(9), axis=0)) == len(lattice)
    # a contact beyond a corner grows two faces; the second slab spans the first one's new rows too
    corner = rotation.apply([[initial[:, 0].max() + 0.01, 0.0, bottom - 0.02]]) + estimate.center
    both = rotation.inv().apply(grid.grow(corner, 0.01, 0.02, 0.05) - estimate.center)
    assert both[:, 0].max() == pytest.approx(initial[:, 0].max() + 0.02)
    assert both[:, 2].min() == pytest.approx(bottom - 0.04)
    # each face stops at the limit beyond the initial box (here 5 layers)
    for _ in range(5):
        grid.grow(rotation.apply([[0.0, 0.0, -1.0]]) + estimate.center, 0.01, 0.02, 0.05)
    assert grid.lower[2] == -5


def test_sources_passed_without_contact_are_deleted_and_contacts_insert_repulsive_sources():
    field = DynamicPotentialField([[0.0, 0, 0], [0.1, 0, 0], [0.2, 0, 0]], FieldConfig(deletion_radius=0.02,
                                                                                          explored_radius=0.02))
    deleted, inserted = field.observe([[0.005, 0, 0], [0.1, 0.0, 0]], [False, True], np.zeros((0, 3)))
    assert deleted == 1 and inserted == []  # only the source near the free RCP goes
    np.testing.assert_allclose(field.attractive, [[0.1, 0, 0], [0.2, 0, 0]])
    deleted, inserted = field.observe(np.zeros((0, 3)), np.zeros(0, bool), [[0.19, 0, 0], [0.191, 0, 0]])
    assert deleted == 1 and inserted == [0]  # explored surface clears its source; the second contact is too close
    assert len(field.repulsive) == 1


def test_repulsive_sources_keep_the_normals_of_their_contacts():
    field = DynamicPotentialField(np.zeros((0, 3)), FieldConfig(repulsive_spacing=0.004))
    _, inserted = field.observe(np.zeros((0, 3)), np.zeros(0, bool), [[0, 0, 0], [0.001, 0, 0], [0.01, 0, 0]],
                                [[0, 0, 1.0], [0, 1.0, 0], [1.0, 0, 0]])
    assert inserted == [0, 2]
    np.testing.assert_allclose(field.repulsive_normals, [[0, 0, 1.0], [1.0, 0, 0]])
    field.observe(np.zeros((0, 3)), np.zeros(0, bool), [[0.02, 0, 0]])   # no normals given: zeros
    np.testing.assert_allclose(field.repulsive_normals[-1], [0, 0, 0])
    assert len(field.repulsive_normals) == len(field.repulsive) == 3


def test_a_source_with_its_own_radius_outlives_the_configured_ones():
    field = DynamicPotentialField([[0.0, 0, 0]], FieldConfig(deletion_radius=0.015, explored_radius=0.01))
    field.add_attractive([[0.1, 0, 0]], deletion_radius=0.005, explored_radius=0.005)
    # A contact 8 mm from both and a free RCP 12 mm from both: only the source with the configured radii goes.
    field.observe([[0.0, 0.012, 0], [0.1, 0.012, 0]], [False, False], [[0.0, 0, 0.008], [0.1, 0, 0.008]])
    np.testing.assert_allclose(field.attractive, [[0.1, 0, 0]])
    field.observe(np.zeros((0, 3)), np.zeros(0, bool), [[0.1, 0, 0.004]])
    assert len(field.attractive) == 0


def test_tangential_removes_only_the_inward_component():
    v = np.array([[1.0, 0, -1.0], [1.0, 0, -1.0], [0, 0, 1.0]])
    n = np.array([[0, 0, 1.0], [0, 0, 1.0], [0, 0, 1.0]])
    out = tangential(v, n, [True, False, True])
    np.testing.assert_allclose(out, [[1.0, 0, 0], [1.0, 0, -1.0], [0, 0, 1.0]])


def test_corrupted_estimate_is_seeded_and_the_exploration_keeps_the_goal_estimate():
    estimate = ObjectEstimate(np.zeros(3), np.array([0, 0, 0, 1.0]), np.full(3, 0.1))
    a = estimate.corrupted(np.random.default_rng(7), 0.01, 0.05, 0.1)
    b = estimate.corrupted(np.random.default_rng(7), 0.01, 0.05, 0.1)
    c = estimate.corrupted(np.random.default_rng(8), 0.01, 0.05, 0.1)
    np.testing.assert_array_equal(a.center, b.center)
    assert not np.array_equal(a.center, c.center)
    run = Exploration(a, 10**9, 3, 'dpf', FieldConfig())
    # The field adds no noise of its own: its sources sit about the client's estimate.
    np.testing.assert_allclose(run.field.attractive.mean(axis=0), a.center, atol=1e-9)


def test_dpf_refine_grows_its_grid_below_a_contact_at_the_bottom_of_the_box_and_dpf_does_not():
    estimate = ObjectEstimate(np.zeros(3), np.array([0, 0, 0, 1.0]), np.full(3, 0.1))
    contact, down = np.array([[0.0, 0.0, -0.065]]), np.array([[0.0, 0.0, -1.0]])  # 5 mm above the grid's bottom
    counts = {}
    for strategy in ('dpf', 'dpf+refine'):
        config = ExplorationConfig(refine_period=1e9, isolated_contacts=False)
        run = Exploration(estimate, 10**12, 0, strategy, FieldConfig(), config)
        before = run.field.attractive.copy()
        run.step(0, np.full((1, 3), 1.0), [0.0], 0.0, [False], np.zeros((1, 3)), contact, down)
        counts[strategy] = len(run.field.attractive) - len(before)
        new = run.field.attractive[~np.isin(run.field.attractive, before).all(axis=1)]
    assert counts['dpf'] <= 0  # only deletions
    assert len(new) > 0 and np.all(new[:, 2] < before[:, 2].min() - 1e-9)  # a slab below the old bottom ...
    assert np.all(np.linalg.norm(new - contact, axis=1) >= FieldConfig().explored_radius)  # ... not at the contact
    assert np.unique(new[:, 2].round(9)).tolist() == pytest.approx([-0.09, -0.08])


def test_exploration_ends_on_the_budget():
    estimate = ObjectEstimate(np.zeros(3), np.array([0, 0, 0, 1.0]), np.full(3, 0.1))
    run = Exploration(estimate, 100, 0, 'dpf', FieldConfig())
    assert run.termination(0) == ''
    run.step(0, np.ones((1, 3)), [0.0], 0.0, [False], np.zeros((1, 3)), np.zeros((0, 3)), np.zeros((0, 3)))
    assert run.termination(99) == '' and run.termination(100) == 'time_budget'


@pytest.mark.parametrize('budget, strategy, orientation, size, fragment', [
    (float('nan'), 'dpf', [0, 0, 0, 1], [0.1] * 3, 'sim_time_budget'),
    (-1.0, 'dpf', [0, 0, 0, 1], [0.1] * 3, 'sim_time_budget'),
    (1e300, 'dpf', [0, 0, 0, 1], [0.1] * 3, 'sim_time_budget'),  # finite, but overflows the nanosecond clock
    (1.0, 'magic', [0, 0, 0, 1], [0.1] * 3, 'unknown strategy'),
    (1.0, 'dpf', [0, 0, 0, 0], [0.1] * 3, 'unit quaternion'),
    (1.0, 'dpf', [0, 0, 0, 1], [0.1, -1, 0.1], 'object_size_estimate'),
    (1.0, 'dpf', [0, 0, 0, 1], [0.1, float('inf'), 0.1], 'NaN or infinite'),
])
def test_goal_validation_names_the_problem(budget, strategy, orientation, size, fragment):
    assert fragment in validate_goal(budget, strategy, np.zeros(3), np.array(orientation, float), np.array(size))


def test_goal_validation_refuses_an_object_estimate_beyond_a_kilometre():
    error = validate_goal(5.0, 'dpf', np.array([0.0, 2e3, 0.0]), np.array([0, 0, 0, 1.0]), np.full(3, 0.1))
    assert 'object_pose_estimate.position' in error


def test_valid_goal_passes():
    assert validate_goal(5.0, 'dpf', np.zeros(3), np.array([0, 0, 0, 1.0]), np.full(3, 0.1)) == ''
