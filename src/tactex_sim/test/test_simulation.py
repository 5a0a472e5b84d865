"""The simulator's choice of object collision shape and its decimation, that contacts lie on the object's true
surface, the lockstep order of stepping and publishing, that the joints follow their commands, and the skins."""

from pathlib import Path
import xml.etree.ElementTree as ET

import numpy as np
import pybullet
import pytest
import trimesh

from tactex_sim.hand_description import default_urdf_path
from tactex_sim.objects import resolve_object
from tactex_sim.sensor_model import read_sensors, sensors_from_urdf
from tactex_sim.simulation import (HandSimulation, Lockstep, PhysicsConfig, collision_surface, command_velocities,
                                   decimated_mesh, object_collision_is_concave, single_shape_mesh)


def test_auto_collision_takes_the_hull_of_a_convex_mesh_and_the_triangles_of_a_concave_one():
    assert not object_collision_is_concave(resolve_object('box').mesh_path, 'auto')
    assert not object_collision_is_concave(resolve_object('cylinder').mesh_path, 'auto')
    assert object_collision_is_concave(resolve_object('receiver').mesh_path, 'auto')
    assert object_collision_is_concave(resolve_object('box').mesh_path, 'concave')
    assert not object_collision_is_concave(resolve_object('receiver').mesh_path, 'convex')


def test_an_obj_of_several_shapes_collides_as_one_solid(tmp_path):
    # a box written face by face, one 'g' group each (as some exporters do): Bullet would make six flat hulls
    box = trimesh.creation.box((0.08, 0.06, 0.05))
    lines = [f'v {x} {y} {z}' for x, y, z in box.vertices]
    for side in range(6):
        lines.append(f'g side{side}')
        lines += [f'f {a + 1} {b + 1} {c + 1}' for a, b, c in box.faces[2 * side:2 * side + 2]]
    path = tmp_path / 'sides.obj'
    path.write_text('\n'.join(lines) + '\n')
    assert not object_collision_is_concave(path, 'auto')
    sim = HandSimulation(default_urdf_path(), str(path), 1.0, (0.0, 0.0, 0.25), (0.0, 0.0, 0.0, 1.0), {})
    try:
        client = sim._client
        probe = client.createMultiBody(0.0, client.createCollisionShape(pybullet.GEOM_SPHERE, radius=0.001),
                                       basePosition=(0.0, 0.0, 0.25))
        inside = client.getClosestPoints(probe, sim.object, 0.1)
        assert len(client.getCollisionShapeData(sim.object, -1)) == 1
        assert min(point[8] for point in inside) < -0.02  # the probe at the centre is deep inside the solid
    finally:
        sim.close()


def test_every_way_an_obj_splits_into_shapes_is_merged(tmp_path):
    triangle = 'v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\n'
    for name, text, merged in (('one', triangle + 'o a\nf 1 2 3\nf 1 2 4\n', False),
                               ('none', triangle + 'f 1 2 3\nf 1 2 4\n', False),
                               ('faces-first', triangle + 'f 1 2 3\no top\nf 1 2 4\n', True),
                               ('tab-groups', triangle + 'g\tone\nf 1 2 3\ng\ttwo\nf 1 2 4\n', True)):
        path = tmp_path / f'{name}.obj'
        path.write_text(text)
        assert (single_shape_mesh(path, tmp_path) != str(path)) == merged, name


def test_a_command_naming_a_joint_twice_is_dropped():
    index = {'a': 0, 'b': 1}
    assert command_velocities(0, 0, ['a', 'b'], [1.0, 2.0], index)[0].tolist() == [1.0, 2.0]
    assert command_velocities(0, 0, ['a', 'a'], [1.0, -5.0], index) == (None, 'dropping joint_commands that name '
                                                                        'a joint twice')


def test_an_unknown_collision_mode_is_named():
    with pytest.raises(ValueError, match="'hull'"):
        object_collision_is_concave(resolve_object('box').mesh_path, 'hull')


def test_a_concave_mesh_collides_as_its_decimation_within_a_millimetre_of_it(tmp_path):
    original_path = resolve_object('receiver').mesh_path
    original = trimesh.load(original_path, force='mesh')
    decimated = trimesh.load(decimated_mesh(original_path, 600, tmp_path), force='mesh')
    assert len(decimated.faces) <= 600 < len(original.faces) and decimated.is_watertight
    samples, _ = trimesh.sample.sample_surface(original, 5000, seed=0)
    assert np.max(np.abs(trimesh.proximity.signed_distance(decimated, samples))) < 1e-3
    # A mesh with fewer triangles, or a count of 0, is used as it is.
    assert decimated_mesh(original_path, 5000, tmp_path) == str(original_path)
    assert decimated_mesh(original_path, 0, tmp_path) == str(original_path)


@pytest.mark.parametrize('mode', ['auto', 'concave'])
def test_fingertip_contacts_on_the_box_lie_on_its_top(mode, touch_box_top):
    """Bullet pads a hull by a collision margin; the simulator removes it, so contacts are on the surface."""
    contacts, top = touch_box_top(PhysicsConfig(object_collision=mode))
    heights = contacts['position_on_object'][:, 2]
    np.testing.assert_allclose(heights, top, atol=2e-4)


def test_a_higher_contact_erp_keeps_fingers_pressing_on_the_box_out_of_it(press_on_box):
    """contact_erp reaches Bullet: with the wrist pushed down for 4 s from where the fingers hang 4 mm above the
    box top, PyBullet's default 0.08 lets the fingers sink 1.6 mm into it, 0.5 under a quarter of that (the depth:
    how far a contact's sensor-side point lies from its object-side point)."""
    box = resolve_object('box')
    top = box.position[2] + 0.025
    depths = []
    for erp in (0.08, 0.5):
        contacts, _ = press_on_box({'arm_z': top + 0.196, 'arm_x': box.position[0] - 0.02}, 'arm_z',
                                   until=lambda _: False, config=PhysicsConfig(contact_erp=erp))
        depths.append(float(np.max(np.linalg.norm(contacts['position_on_object'] - contacts['position_on_sensor'],
                                                  axis=1))))
    assert depths[0] > 1e-3 and depths[1] < depths[0] / 4, depths


@pytest.mark.parametrize('tolerance, reported', [(0.001, 'the real points'), (0.0, 'every point')])
def test_a_contact_point_off_the_collision_surface_is_not_reported(tolerance, reported, hand_pressing_on_box):
    """Bullet's phantom contacts (PhysicsConfig.contact_surface_tolerance): a copy of a real contact point with its
    object-side point moved 5 mm off the box is dropped, the real ones are kept; tolerance 0 keeps it too."""
    box = resolve_object('box')
    top = box.position[2] + 0.025
    with hand_pressing_on_box({'arm_z': top + 0.196, 'arm_x': box.position[0] - 0.02}, 'arm_z',
                              config=PhysicsConfig(contact_surface_tolerance=tolerance)) as (sim, _):
        real = [p for p in sim._client.getContactPoints(bodyA=sim.hand, bodyB=sim.object)
                if p[3] in sim._sensor_id_of_link]
        phantom = list(real[0])
        phantom[6] = (phantom[6][0], phantom[6][1], phantom[6][2] + 0.005)
        sim._client.getContactPoints = lambda **_: tuple(real) + (tuple(phantom),)
        contacts = sim.sensor_contacts()
    expected = len(real) if reported == 'the real points' else len(real) + 1
    assert len(contacts['sensor']) == expected
    np.testing.assert_allclose(contacts['position_on_object'][:len(real), 2], top, atol=2e-4)


def _distance(surface, points):
    """Distances [m] of ``points`` to a collision_surface."""
    import open3d as o3d
    return surface.compute_distance(o3d.core.Tensor(np.asarray(points, dtype=np.float32))).numpy()


@pytest.mark.parametrize('object_name', ['box', 'receiver'])
def test_the_collision_surface_is_the_turned_scaled_object(object_name):
    """The simulator's collision surface of a turned, scaled object (the box as its hull, the receiver as its
    triangle mesh, undecimated here) is where SceneObject.world_mesh, the metrics' placement (scipy, x y z w), puts
    the object: its surface samples lie on it; on the box points 1 mm out along the normals lie 1 mm off it, and
    Bullet's bounding box of the body is the hull's."""
    import dataclasses
    turn = (0.2, -0.3, 0.4, 0.842615)  # x y z w, about 65 degrees about a skew axis
    placed = dataclasses.replace(resolve_object(object_name), position=(2.0, 1.0, 3.0), orientation=turn)
    placed = dataclasses.replace(placed, scale=1.5 * placed.scale)
    sim = HandSimulation(default_urdf_path(), placed.mesh_path, placed.scale, placed.position, placed.orientation, {},
                         PhysicsConfig(gravity=0.0, collision_faces=0))
    surface, bullet_bounds = sim._surface, np.array(sim._client.getAABB(sim.object))
    sim.close()
    mesh = placed.world_mesh()
    points, faces = trimesh.sample.sample_surface(mesh, 500, seed=0)
    assert np.max(_distance(surface, points)) < 2e-5
    if mesh.is_convex:  # the box (its hull is itself); the receiver's thin parts put other faces within 1 mm
        np.testing.assert_allclose(_distance(surface, points + 0.001 * mesh.face_normals[faces]), 0.001, atol=5e-5)
        # Bullet's own placement, independent of the shared pose_matrix: its bounding box pads the hull's by
        # about 1.6 mm (a triangle mesh's is looser still, so only the hull is compared).
        np.testing.assert_allclose(bullet_bounds, mesh.bounds, atol=2e-3)


def test_a_concave_collision_surface_keeps_the_hollows_its_hull_would_close(tmp_path):
    """collision_surface is the mesh itself when concave and its convex hull otherwise."""
    decimated = decimated_mesh(resolve_object('receiver').mesh_path, 600, tmp_path)
    on_it, _ = trimesh.sample.sample_surface(trimesh.load(decimated, force='mesh'), 500, seed=0)
    concave = collision_surface(decimated, 1.0, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0), concave=True)
    hull = collision_surface(decimated, 1.0, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0), concave=False)
    assert np.max(_distance(concave, on_it)) < 1e-5
    assert np.max(_distance(hull, on_it)) > 1e-3  # the receiver's hollows lie inside its hull


@pytest.mark.parametrize('pipelined', [False, True])
def test_a_command_shows_in_the_next_published_state_or_one_step_later_when_pipelined(pipelined):
    """The wrist is commanded to rise at step 0 only; which published states show it rising."""
    box = resolve_object('box')
    sim = HandSimulation(default_urdf_path(), box.mesh_path, box.scale, box.position, box.orientation,
                         {'arm_z': 0.5}, PhysicsConfig(gravity=0.0))
    arm_z = sim.joint_names.index('arm_z')
    published = []

    def publish(state):  # a state read ahead must still be the world's when it goes out
        assert np.array_equal(state.positions, sim.joint_state()[0])
        published.append(state.positions[arm_z])

    lockstep = Lockstep(sim, pipelined)
    try:
        lockstep.begin(publish)
        rise = np.zeros(len(sim.joint_names))
        rise[arm_z] = 0.1
        for velocities in (rise, np.zeros_like(rise), np.zeros_like(rise)):
            lockstep.answer(velocities, publish)
    finally:
        sim.close()
    moved = np.diff(published) > 1e-3     # between consecutive published states
    assert moved.tolist() == ([False, True, False] if pipelined else [True, False, False])


def _free_space_tracking_error(config):
    """Relative error of the joints' realised velocities against smooth commanded ones, the hand in free space
    (the object 5 m away): every joint swings sinusoidally about the middle of its range for 2 s."""
    joints = {joint.get('name'): joint.find('limit') for joint in ET.parse(default_urdf_path()).iter('joint')
              if joint.get('type') in ('revolute', 'prismatic')}
    limits = np.clip([(float(limit.get('lower')), float(limit.get('upper'))) for limit in joints.values()], -1.0, 1.0)
    middle, amplitude = limits.mean(axis=1), 0.3 * np.ptp(limits, axis=1)
    phase = np.random.default_rng(0).uniform(0.0, 2.0 * np.pi, len(joints))
    omega = 2.0 * np.pi / 2.0
    start = dict(zip(joints, middle + amplitude * np.sin(phase)))
    box = resolve_object('box')
    sim = HandSimulation(default_urdf_path(), box.mesh_path, box.scale, (0.0, 0.0, 5.0), box.orientation, start,
                         config)
    order = [list(joints).index(name) for name in sim.joint_names]  # the URDF's joint order to the simulator's
    amplitude, phase = amplitude[order], phase[order]
    commanded, realised = [], []
    try:
        period = sim.control_period_ns / 1e9
        for k in range(int(2.0 / period)):
            velocities = amplitude * omega * np.cos(omega * k * period + phase)
            before = sim.joint_state()[0]
            sim.command(velocities)
            sim.step()
            commanded.append(velocities)
            realised.append((sim.joint_state()[0] - before) / period)
    finally:
        sim.close()
    return np.linalg.norm(np.subtract(realised, commanded)) / np.linalg.norm(commanded)


def test_the_joints_follow_their_velocity_commands_in_free_space():
    """The velocity motors of the 26-joint chain (0.5 kg arm links to 2 g sensors) are constraints of Bullet's
    iterative solver; with too few iterations they do not converge and the fingers go their own way under gravity."""
    assert _free_space_tracking_error(PhysicsConfig()) < 0.3
    assert _free_space_tracking_error(PhysicsConfig(solver_iterations=10)) > 0.5


def test_the_back_of_the_palm_is_sensed_by_its_skin_with_the_touched_face_for_normal(press_on_box):
    """The hanging hand moved backwards (−x) against the box's +x face: the palm's back touches it first."""
    urdf = default_urdf_path(skin=True)
    sensors = sensors_from_urdf(Path(urdf).read_text())
    contacts, sensor_links = press_on_box({'arm_x': 0.05 + 0.0125 + 0.004, 'arm_z': 0.25 + 0.05}, 'arm_x',
                                          until=lambda found: found['normal_force'].sum() >= 0.05,
                                          urdf=urdf)
    assert set(contacts['sensor']) == {'palm'}
    palm = sensor_links.index('palm')
    assert sensors[palm].kind == 'box' and np.all(contacts['sensor_id'] == palm)
    reading = read_sensors(sensors, contacts, 0.05, 0.0, np.random.default_rng(0))[palm]
    assert reading.in_contact and reading.position[0] == pytest.approx(0.05, abs=5e-4)
    # the box face's outward normal, as far as the pressed hand stays upright
    np.testing.assert_allclose(reading.normal, [1.0, 0.0, 0.0], atol=0.01)
