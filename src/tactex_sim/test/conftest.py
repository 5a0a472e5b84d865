"""Shared fixtures: the hand lowered onto the built-in box until a sensor first touches it."""

import numpy as np
import pytest


def _touch_box_top(config=None):
    """(raw contacts of the first touching step, height of the box top): straight fingers start hanging 4 mm
    above the top (wrist to fingertip surface: 0.192 m) and the wrist is lowered slowly."""
    from tactex_sim.hand_description import default_urdf_path
    from tactex_sim.objects import resolve_object
    from tactex_sim.simulation import HandSimulation, PhysicsConfig
    box = resolve_object('box')
    top = box.position[2] + 0.025
    sim = HandSimulation(default_urdf_path(), box.mesh_path, box.scale, box.position, box.orientation,
                         {'arm_z': top + 0.196, 'arm_x': box.position[0] - 0.02}, config or PhysicsConfig())
    velocities = np.zeros(len(sim.joint_names))
    velocities[sim.joint_names.index('arm_z')] = -0.02
    contacts = []
    try:
        for _ in range(100):
            sim.command(velocities)
            sim.step()
            contacts = sim.sensor_contacts()
            if contacts:
                break
    finally:
        sim.close()
    assert contacts, 'the hand never touched the box'
    return contacts, top


@pytest.fixture
def touch_box_top():
    """touch_box_top(config=None) -> (contacts, top height): the hand lowered onto the box's top face."""
    return _touch_box_top
