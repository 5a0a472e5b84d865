"""Shared fixtures: the hand moved against the built-in box until its sensors touch it."""

import contextlib

import numpy as np
import pytest


@contextlib.contextmanager
def _hand_pressing_on_box(start, joint, until=bool, urdf=None, config=None):
    """Yield (the simulation, still open, and the raw contacts of the first step that satisfies ``until``, as
    columns: HandSimulation.sensor_contacts, what read_sensors takes): the hand starts at the joint positions
    ``start`` beside the built-in box and ``joint`` moves toward it at -0.02 (m/s)."""
    from tactex_sim.hand_description import default_urdf_path
    from tactex_sim.objects import resolve_object
    from tactex_sim.simulation import HandSimulation, PhysicsConfig
    box = resolve_object('box')
    sim = HandSimulation(urdf or default_urdf_path(), box.mesh_path, box.scale, box.position, box.orientation,
                         start, config or PhysicsConfig())
    velocities = np.zeros(len(sim.joint_names))
    velocities[sim.joint_names.index(joint)] = -0.02
    contacts = {'sensor': []}
    try:
        for _ in range(100):
            sim.command(velocities)
            sim.step()
            contacts = sim.sensor_contacts()
            if len(contacts['sensor']) and until(contacts):
                break
        assert len(contacts['sensor']), 'the hand never touched the box'
        yield sim, contacts
    finally:
        sim.close()


def _press_on_box(start, joint, until=bool, urdf=None, config=None):
    """(raw contacts, the sensor link names) of _hand_pressing_on_box, the simulation closed."""
    with _hand_pressing_on_box(start, joint, until, urdf, config) as (sim, contacts):
        return contacts, sim.sensor_links


def _touch_box_top(config=None):
    """(raw contacts of the first touching step, height of the box top): straight fingers start hanging 4 mm
    above the top (wrist to fingertip surface: 0.192 m) and the wrist is lowered slowly."""
    from tactex_sim.objects import resolve_object
    box = resolve_object('box')
    top = box.position[2] + 0.025
    contacts, _ = _press_on_box({'arm_z': top + 0.196, 'arm_x': box.position[0] - 0.02}, 'arm_z', config=config)
    return contacts, top


@pytest.fixture
def touch_box_top():
    """touch_box_top(config=None) -> (contacts, top height): the hand lowered onto the box's top face."""
    return _touch_box_top


@pytest.fixture
def press_on_box():
    """press_on_box(start, joint, until=bool, urdf=None, config=None) -> (contacts, sensor link names)."""
    return _press_on_box


@pytest.fixture
def hand_pressing_on_box():
    """hand_pressing_on_box(start, joint, until=bool, urdf=None, config=None): a context manager yielding
    (simulation, raw contacts), the simulation still open (for tests that look into it)."""
    return _hand_pressing_on_box
