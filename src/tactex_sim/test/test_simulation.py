"""The simulator's choice of object collision shape, and that contacts lie on the object's true surface."""

import numpy as np
import pytest

from tactex_sim.hand_description import default_urdf_path
from tactex_sim.objects import resolve_object
from tactex_sim.simulation import HandSimulation, PhysicsConfig, object_collision_is_concave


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
def test_fingertip_contacts_on_the_box_lie_on_its_top(mode):
    """Bullet pads a hull by a collision margin; the simulator removes it, so contacts are on the surface."""
    box = resolve_object('box')
    top = box.position[2] + 0.025
    sim = HandSimulation(default_urdf_path(), box.mesh_path, box.scale, box.position, box.orientation,
                         {'arm_z': top + 0.196, 'arm_x': box.position[0] - 0.02}, PhysicsConfig(object_collision=mode))
    velocities = np.zeros(len(sim.joint_names))
    velocities[sim.joint_names.index('arm_z')] = -0.02
    contacts = []
    for _ in range(100):
        sim.command(velocities)
        sim.step()
        contacts = sim.sensor_contacts()
        if contacts:
            break
    sim.close()
    assert contacts, 'the hand never touched the box'
    heights = np.array([c['position_on_object'][2] for c in contacts])
    np.testing.assert_allclose(heights, top, atol=2e-4)
