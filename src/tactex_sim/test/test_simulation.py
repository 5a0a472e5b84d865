"""The simulator's choice of object collision shape, and that contacts lie on the object's true surface."""

import numpy as np
import pytest

from tactex_sim.objects import resolve_object
from tactex_sim.simulation import PhysicsConfig, object_collision_is_concave


def test_auto_collision_takes_the_hull_of_a_convex_mesh_and_the_triangles_of_a_concave_one():
    assert not object_collision_is_concave(resolve_object('box').mesh_path, 'auto')
    assert not object_collision_is_concave(resolve_object('cylinder').mesh_path, 'auto')
    assert object_collision_is_concave(resolve_object('receiver').mesh_path, 'auto')
    assert object_collision_is_concave(resolve_object('box').mesh_path, 'concave')
    assert not object_collision_is_concave(resolve_object('receiver').mesh_path, 'convex')


def test_an_unknown_collision_mode_is_named():
    with pytest.raises(ValueError, match="'hull'"):
        object_collision_is_concave(resolve_object('box').mesh_path, 'hull')


@pytest.mark.parametrize('mode', ['auto', 'concave'])
def test_fingertip_contacts_on_the_box_lie_on_its_top(mode, touch_box_top):
    """Bullet pads a hull by a collision margin; the simulator removes it, so contacts are on the surface."""
    contacts, top = touch_box_top(PhysicsConfig(object_collision=mode))
    heights = np.array([c['position_on_object'][2] for c in contacts])
    np.testing.assert_allclose(heights, top, atol=2e-4)
