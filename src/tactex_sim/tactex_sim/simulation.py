"""PyBullet world of the tactex hand and a fixed object (pure: no ROS).

The hand is a fixed-base multibody (the 6-DOF wrist chain starts at the world); the object is a static
body. A concave object's collision shape is its triangle mesh itself, so fingers can enter its concavities;
a convex object's is its exact convex hull: Bullet's triangle mesh is a shell without inside, and a fingertip
pressed hard against an edge can slip through it and then reports contacts with reversed normals (measured on
a box turned 35 degrees: 37 % of the fingertip contacts), which a solid hull resolves outwards.
A concave mesh of more than ``collision_faces`` triangles collides as its quadric decimation (open3d) to that
many: Bullet tests every triangle near a link, and on the receiver (2012 triangles) the contacts made two
thirds of the physics step; at 600 triangles the surface stays within 0.9 mm of the mesh (99 % of it within
0.44 mm, near the sensors' 0.5 mm noise) and the step under contact takes 0.62 of the time.
Joints are velocity-controlled with their URDF effort limits. Stepping is explicit and fixed-step, so
the same command sequence always gives the same trajectory.
"""

from dataclasses import dataclass, fields
from pathlib import Path
import re
import tempfile
from typing import NamedTuple

import numpy as np
import open3d as o3d
import pybullet
from pybullet_utils.bullet_client import BulletClient
import trimesh

from tactex_sim.objects import pose_matrix
from tactex_sim.sensor_model import sensors_from_urdf

OBJECT_COLLISIONS = ('auto', 'concave', 'convex')


@dataclass(frozen=True)
class PhysicsConfig:
    """Fixed-step physics settings."""

    time_step: float = 0.02           # physics step [s]; 10 ms steps cost twice the wall time for the same motion
    substeps: int = 2                 # physics steps per control step
    gravity: float = -9.81            # world z gravity [m/s^2]
    hand_friction: float = 0.3        # lateral friction of the hand's links (low: fingertips slide)
    object_friction: float = 0.5
    # The joints' velocity motors are constraints of Bullet's iterative solver, along a chain from 0.5 kg arm
    # links to 2 g sensors: at 10 iterations they did not converge and the fingers went their own way under
    # gravity (free-space tracking error 1.8 of the commanded joint velocities; 30: 0.43, 50: 0.11).
    solver_iterations: int = 50
    object_collision: str = 'auto'    # 'concave' trimesh, 'convex' hull, or 'auto': the hull when the mesh is convex
    collision_faces: int = 600        # a concave collision mesh is decimated to this many triangles (0: never)
    # Bullet's contactBreakingThreshold, relative (Bullet's default mode): a pair of bodies keeps contact points
    # up to this factor times the smaller body's bounding radius apart, and a new point closer than that to an
    # old one replaces it. Half Bullet's default 0.02: on the receiver 17 instead of 26 points per step, the
    # physics 18 % cheaper, coverage at 60 s 0.87 instead of 0.77 (README, Contact threshold). Bullet holds it
    # in one global variable: every world of a process gets the last one set.
    contact_breaking_threshold: float = 0.01
    # Now and then Bullet reports a contact whose object-side point lies off the object: on the receiver's
    # triangle mesh 6 of 34790 sensor points in 60 s, 5-27 mm off under presses of 3-290 N, while every other
    # point lies on it (99.9th percentile 0.0 mm); rarer on a convex hull (none of 43122 in 90 s on the box, but
    # 8 of the benchmark's 27 box, cylinder and sphere runs changed with the filter). Such a phantom is no contact
    # of the world the sim stands for, so the sensors never feel it (its force still acts on the hand): a point
    # farther than this from the collision surface is not reported [m]; 0 reports every point.
    contact_surface_tolerance: float = 0.001
    # The share of a contact's penetration Bullet's solver undoes per step (its contactERP; PyBullet's default is
    # 0.08: a replay with it set is the run bit for bit). Higher keeps the fingers out of the object: receiver
    # dpf+refine 60 s, seeds 1-6, 0.5 cut the final points more than 5 mm inside from 75 to 3 and the mean
    # distance to the surface from 0.78 to 0.58 mm, for coverage@5mm 0.836 instead of 0.864 (docs/measurements.md).
    contact_erp: float = 0.08


def physics_config(parameters):
    """The PhysicsConfig of sim node parameters (name -> value; each field's parameter has its name); a missing
    one keeps the field's default, other names are ignored."""
    return PhysicsConfig(**{f.name: parameters[f.name] for f in fields(PhysicsConfig) if f.name in parameters})


def object_collision_is_concave(mesh_path, mode):
    """Whether the object's collision shape is its triangle mesh (True) or its convex hull (False).

    ``mode`` 'auto' takes the hull when the mesh is convex: a hull volume within 0.5 % of the mesh's (a
    watertight mesh; an open one keeps the triangle mesh, whose shell is then all there is).
    """
    if mode not in OBJECT_COLLISIONS:
        raise ValueError(f"parameter 'object_collision' must be one of {', '.join(OBJECT_COLLISIONS)}, got '{mode}'")
    if mode != 'auto':
        return mode == 'concave'
    mesh = trimesh.load(mesh_path, force='mesh')
    return not (mesh.is_watertight and mesh.convex_hull.volume <= 1.005 * abs(mesh.volume))


def single_shape_mesh(mesh_path, directory):
    """Path of the mesh as one shape: an OBJ file of several ('o'/'g' statements) merged into one, written to
    ``directory``; any other file itself. Bullet makes each shape of an OBJ a body part of its own (a hull each
    when convex), so a box exported face by face would collide as six flat hulls, not one solid."""
    if Path(mesh_path).suffix.lower() != '.obj':
        return str(mesh_path)
    shapes, faces_before = 0, False  # faces before the first 'o'/'g' are a shape of their own
    with open(mesh_path, errors='replace') as lines:
        for line in lines:
            if re.match(r'[og](\s|$)', line):
                shapes += 1
            elif not shapes and line.startswith('f') and line[1:2].isspace():
                faces_before = True
    if shapes + faces_before <= 1:
        return str(mesh_path)
    path = Path(directory) / f'{Path(mesh_path).stem}-merged.obj'
    trimesh.load(mesh_path, force='mesh').export(path)
    return str(path)


def decimated_mesh(mesh_path, faces, directory):
    """Path of the mesh decimated to ``faces`` triangles (quadric error, open3d), written to ``directory``;
    the mesh itself when it has no more than that or ``faces`` is 0."""
    mesh = o3d.io.read_triangle_mesh(str(mesh_path)).remove_duplicated_vertices()
    if faces <= 0 or len(mesh.triangles) <= faces:
        return str(mesh_path)
    path = Path(directory) / f'{Path(mesh_path).stem}-{faces}.obj'
    o3d.io.write_triangle_mesh(str(path), mesh.simplify_quadric_decimation(faces))
    return str(path)


def collision_surface(mesh_path, scale, position, orientation_xyzw, concave):
    """An open3d RaycastingScene of the object's collision surface in the world frame: the (decimated) triangle
    mesh at ``mesh_path`` when ``concave``, else its convex hull, as Bullet collides it (one shape:
    ``single_shape_mesh``)."""
    mesh = trimesh.load(mesh_path, force='mesh')
    mesh.apply_scale(scale)
    if not concave:
        mesh = mesh.convex_hull
    mesh.apply_transform(pose_matrix(position, orientation_xyzw))
    scene = o3d.t.geometry.RaycastingScene()
    scene.add_triangles(o3d.core.Tensor(np.asarray(mesh.vertices, dtype=np.float32)),
                        o3d.core.Tensor(np.asarray(mesh.faces, dtype=np.uint32)))
    return scene


class WorldState(NamedTuple):
    """One step's world as published: joint positions, velocities and efforts (joint_names order) and the
    sensor contacts (``HandSimulation.sensor_contacts``'s columns)."""

    positions: np.ndarray
    velocities: np.ndarray
    efforts: np.ndarray
    contacts: dict


class HandSimulation:
    """The hand, the object and one fixed-step physics world."""

    def __init__(self, urdf_path, object_mesh, object_scale, object_position, object_orientation,
                 initial_positions, config=PhysicsConfig()):
        self.config = config
        concave = object_collision_is_concave(object_mesh, config.object_collision)
        self._collision_dir = tempfile.TemporaryDirectory(prefix='tactex-collision-')
        collision_mesh = single_shape_mesh(object_mesh, self._collision_dir.name)
        if concave:
            collision_mesh = decimated_mesh(collision_mesh, config.collision_faces, self._collision_dir.name)
        self._surface = (collision_surface(collision_mesh, object_scale, object_position, object_orientation, concave)
                         if config.contact_surface_tolerance > 0 else None)
        self._client = BulletClient(connection_mode=pybullet.DIRECT)
        client = self._client
        client.setPhysicsEngineParameter(fixedTimeStep=config.time_step, numSolverIterations=config.solver_iterations,
                                         deterministicOverlappingPairs=1,
                                         contactBreakingThreshold=config.contact_breaking_threshold,
                                         contactERP=config.contact_erp)
        client.setGravity(0.0, 0.0, config.gravity)
        self.hand = client.loadURDF(urdf_path, useFixedBase=True, flags=pybullet.URDF_USE_INERTIA_FROM_FILE)
        shape = client.createCollisionShape(pybullet.GEOM_MESH, fileName=collision_mesh, meshScale=[object_scale] * 3,
                                            flags=pybullet.GEOM_FORCE_CONCAVE_TRIMESH if concave else 0)
        if shape < 0:
            raise ValueError(f'PyBullet could not load the object mesh {object_mesh}')
        self.object = client.createMultiBody(baseMass=0.0, baseCollisionShapeIndex=shape,
                                             basePosition=list(object_position),
                                             baseOrientation=list(object_orientation))
        client.changeDynamics(self.object, -1, lateralFriction=config.object_friction)
        if not concave:  # Bullet pads a hull by a 1 mm margin; contacts would lie off the true surface
            client.changeDynamics(self.object, -1, collisionMargin=0.0)

        self.joint_names, self._joint_indices, link_indices = [], [], {}
        efforts = []
        for index in range(client.getNumJoints(self.hand)):
            info = client.getJointInfo(self.hand, index)
            link_name = info[12].decode()
            client.changeDynamics(self.hand, index, lateralFriction=config.hand_friction)
            if info[2] in (pybullet.JOINT_REVOLUTE, pybullet.JOINT_PRISMATIC):
                self.joint_names.append(info[1].decode())
                self._joint_indices.append(index)
                efforts.append(info[10])
            link_indices[link_name] = index
        self._efforts = np.array(efforts)
        # Sensor ids as the sensor model numbers them: the sensor links, then the tactile skins.
        self.sensor_links = [sensor.name for sensor in sensors_from_urdf(Path(urdf_path).read_text())]
        self._sensor_id_of_link = {link_indices[name]: i for i, name in enumerate(self.sensor_links)}
        unknown = sorted(set(initial_positions) - set(self.joint_names))
        if unknown:
            raise ValueError(f'unknown joints in the initial positions: {", ".join(unknown)}')
        for name, index in zip(self.joint_names, self._joint_indices):
            client.resetJointState(self.hand, index, float(initial_positions.get(name, 0.0)))
        # Unlock the default velocity motors' pull to zero; commands arrive every control step.
        self.command(np.zeros(len(self.joint_names)))

    @property
    def control_period_ns(self):
        """Sim time of one control step [ns], a whole number of the physics step's nanoseconds."""
        return round(self.config.time_step * 1e9) * self.config.substeps

    def command(self, velocities):
        """Set joint velocity targets (joint_names order), each motor limited to its URDF effort."""
        self._client.setJointMotorControlArray(self.hand, self._joint_indices, pybullet.VELOCITY_CONTROL,
                                               targetVelocities=list(map(float, velocities)),
                                               forces=list(self._efforts))

    def step(self):
        """Advance one control step (``substeps`` physics steps)."""
        for _ in range(self.config.substeps):
            self._client.stepSimulation()

    def joint_state(self):
        """(positions, velocities, efforts) in joint_names order."""
        states = self._client.getJointStates(self.hand, self._joint_indices)
        return (np.array([s[0] for s in states]), np.array([s[1] for s in states]),
                np.array([s[3] for s in states]))

    def sensor_contacts(self):
        """This step's contact points between sensor links and the object, as columns (the RawContactArray's):
        'sensor_id' (n ints), 'sensor' (n link names) and float arrays 'sensor_position', 'position_on_sensor',
        'position_on_object', 'normal_on_object' (n×3), 'sensor_orientation' (n×4, xyzw), 'normal_force' (n).

        Columns straight from PyBullet's tuples: a dict of small arrays per contact point, stacked again for the
        message, cost the sim node ~1 ms per control step with the skinned hand's ~35 points.
        """
        points = [p for p in self._client.getContactPoints(bodyA=self.hand, bodyB=self.object)
                  if p[3] in self._sensor_id_of_link]
        if points and self._surface is not None:  # drop Bullet's phantoms (PhysicsConfig.contact_surface_tolerance)
            off_surface = self._surface.compute_distance(
                o3d.core.Tensor(np.array([p[6] for p in points], dtype=np.float32))).numpy()
            tolerance = self.config.contact_surface_tolerance
            points = [p for p, distance in zip(points, off_surface) if distance <= tolerance]
        links = [p[3] for p in points]
        touching = sorted(set(links))
        poses = dict(zip(touching, self._client.getLinkStates(self.hand, touching))) if touching else {}
        sensor_ids = [self._sensor_id_of_link[link] for link in links]

        def column(values, width):
            return np.array(values, dtype=float).reshape(-1, width)
        return {'sensor_id': np.array(sensor_ids, dtype=int), 'sensor': [self.sensor_links[i] for i in sensor_ids],
                'sensor_position': column([poses[link][4] for link in links], 3),
                'sensor_orientation': column([poses[link][5] for link in links], 4),
                'position_on_sensor': column([p[5] for p in points], 3),
                'position_on_object': column([p[6] for p in points], 3),
                'normal_on_object': column([p[7] for p in points], 3),
                'normal_force': np.array([p[9] for p in points], dtype=float)}

    def read_state(self):
        """The world as the sim node publishes it: a WorldState of the joint state and the sensor contacts."""
        return WorldState(*self.joint_state(), self.sensor_contacts())

    def close(self):
        """Disconnect the physics client and remove the decimated collision mesh."""
        self._client.disconnect()
        self._collision_dir.cleanup()


def command_velocities(stamp_ns, expected_ns, names, velocities, joint_index):
    """(velocities in joint order, '') of a joint_commands message the world accepts, or (None, why it is dropped):
    it must be stamped with the step the world waits for (``expected_ns``), carry one finite velocity per name,
    and name only joints of ``joint_index`` (name -> index), each once."""
    if stamp_ns != expected_ns:
        return None, (f'dropping joint_commands stamped {stamp_ns / 1e9:.3f} s; waiting for step '
                      f'{expected_ns / 1e9:.3f} s')
    if len(velocities) != len(names) or not np.all(np.isfinite(velocities)):
        return None, 'dropping joint_commands: velocity must be finite and as long as name'
    unknown = [n for n in names if n not in joint_index]
    if unknown:
        return None, f'dropping joint_commands with unknown joints {unknown[:3]}'
    if len(set(names)) != len(names):
        return None, 'dropping joint_commands that name a joint twice'
    ordered = np.zeros(len(joint_index))
    ordered[[joint_index[n] for n in names]] = velocities
    return ordered, ''


class Lockstep:
    """The order of stepping and publishing: the world moves only when the command for its last published
    state has arrived, so the same commands always give the same run.

    Strict (``pipelined=False``): command k is applied to state k, the world steps, state k+1 is published; the
    graph's computation and the physics step take turns. Pipelined (the sim node's default): the world runs one
    control step ahead: when command k arrives, state k+1 (stepped under command k-1 while the graph computed command
    k) is published at once and the world then steps under command k while the graph computes command k+1 from
    state k+1. The physics step and the graph's computation overlap (real-time factor x1.5 on 2 cores), at
    the price of a one-control-period actuation delay (README, Lockstep).
    """

    def __init__(self, simulation, pipelined):
        self.simulation = simulation
        self.pipelined = pipelined
        self._next_state = None  # pipelined: the state the world has stepped to, read, not yet published

    def begin(self, publish):
        """Publish state 0 (``publish(state)`` with a ``WorldState``); a pipelined world then steps ahead under
        the zero command."""
        publish(self.simulation.read_state())
        if self.pipelined:
            self.simulation.step()
            self._next_state = self.simulation.read_state()

    def answer(self, velocities, publish):
        """Apply the command answering the last published state and publish the next state (``publish(state)``).

        Pipelined, the next state was read right after its step, so only its publication waits for the command:
        the reading (~0.25 ms of the sim node's ~1.6 ms of Python per step) overlaps the graph's computation.
        """
        if self.pipelined:
            publish(self._next_state)
            self.simulation.command(velocities)
            self.simulation.step()
            self._next_state = self.simulation.read_state()
        else:
            self.simulation.command(velocities)
            self.simulation.step()
            publish(self.simulation.read_state())
