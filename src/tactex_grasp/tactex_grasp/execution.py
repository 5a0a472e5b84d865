"""Grasp execution and verification in its own PyBullet world (pure: no ROS).

The explored object becomes a dynamic body (V-HACD convex decomposition, a mass, a friction coefficient)
resting on a table (an object explored in a pose it cannot rest in is held there by a fixture until the hand
has closed); the fingers are soft (each contact also resists torsion about its normal, ``torsional_friction``).
The hand realises an affordance as a pinch: thumb tip on grasp point a, index and middle
tips on grasp point b. The wrist pose aligns the hand's pinch axis with the grasp axis and its palm-first
approach with the affordance's approach direction. The way in is searched on the explored points (never the
mesh): the grasp points move up the faces and the approach turns about the grasp axis until the opened hand,
from its start to the grasp, keeps clear of every explored point and of the table. The hand starts backed off
along the approach with the pinch opened wider than the object, moves in until the palm side touches the
object (guarded move), closes force-limited (every finger motor's force is capped at
``grip_effort_scale`` × its URDF effort, so once the fingers are blocked by the object they press with that
force), lifts ``lift_height`` within ``lift_time`` and holds ``hold_time``. Success: the object rose by at least
``success_fraction`` × ``lift_height`` and still touches the hand at the end.
"""

from dataclasses import dataclass
import hashlib
import itertools
import os
from pathlib import Path
import tempfile

import numpy as np
from scipy.spatial import cKDTree
from scipy.spatial.transform import Rotation
import trimesh

from tactex_common.stdio import quiet_c_output
from tactex_grasp.hand_model import PALM

with quiet_c_output():   # pybullet prints its build time on import
    import pybullet
    from pybullet_utils.bullet_client import BulletClient

ARM_JOINTS = ('arm_x', 'arm_y', 'arm_z', 'wrist_yaw', 'wrist_pitch', 'wrist_roll')
_PINCH_FINGERS = ('thumb', 'index', 'middle')


@dataclass(frozen=True)
class TrialConfig:
    """Physics and grasp-execution parameters of one trial."""

    object_mass: float = 0.15              # [kg]
    friction: float = 1.0                  # lateral friction of object, fingers and table
    # Soft-finger contact: the torque a finger contact resists about its normal is this length times the
    # normal force times the object's friction (Bullet's spinning friction). A point contact (0) leaves a pinch
    # a free hinge about its axis, which an object gripped off its centre of mass swings about during the lift.
    # (3 pi / 16) a for a Hertzian patch of radius a, 3 mm for a ~5 mm patch of an elastomer fingertip pad.
    torsional_friction: float = 0.003      # [m]
    time_step: float = 1.0 / 240.0         # [s]
    solver_iterations: int = 50
    clearance: float = 0.012               # pinch opened this much wider than the grasp on each side [m]
    # Ways in: the approach turned about the grasp axis by one of these [rad]; a tilted hand keeps its palm and
    # thumb off an object's top where the palm-first approach from above lands on it. Up to a horizontal
    # approach: steeply tilted ways in let the pinch reach deepest down a tall object's sides (cylinder top-1
    # 4/9 -> 7/9 with the 75 and 90 degree tilts).
    approach_tilts: tuple = tuple(np.radians([0.0, 15.0, -15.0, 30.0, -30.0, 45.0, -45.0, 60.0, -60.0,
                                              75.0, -75.0, 90.0, -90.0]))
    raise_step: float = 0.002              # grasp points move back against the approach in these steps [m]
    max_raise: float = 0.06                # ... by at most this (the pinch then holds near an edge) [m]
    raise_support: float = 0.003           # ... and stay this far inside the explored extent of their faces [m]
    support_radius: float = 0.005          # explored points this close to a grasp point's line back along the
                                           # approach are its face (more than the 2 mm point spacing) [m] ...
    support_gap: float = 0.02              # ... up to the first gap along it longer than this (6 mm: 0.78 top-1) [m]
    path_step: float = 0.01                # the way in is checked for collisions at this spacing [m]
    body_margin: float = 0.005             # hand spheres keep this from explored points: object pose error [m]
    table_margin: float = 0.005            # hand spheres stay this far above the table [m]
    # The closing target is this much narrower than the grasp [m]. A light squeeze: the wide (C-shaped) pinch
    # driven towards a much narrower posture rolls its tips off a box's faces (box top-1 0/9 at 3 cm, 3/9 at
    # 2 cm, 6/9 at 1.5 cm, 8/9 at 1 cm and at 0.5 cm).
    squeeze: float = 0.01
    approach_distance: float = 0.06        # start backed off this far along the approach [m]
    guarded: bool = True                   # stop the approach where the palm side first touches the object
    settle_time: float = 0.3               # object settles on the table [s]
    approach_time: float = 0.6             # [s]
    close_time: float = 0.6                # [s]
    lift_height: float = 0.10              # [m]
    lift_time: float = 1.0                 # [s]
    hold_time: float = 1.0                 # [s]
    grip_effort_scale: float = 1.0         # finger motor force cap, times the URDF effort
    success_fraction: float = 0.8          # lifted at least this fraction of lift_height
    # An object explored in a pose it cannot rest in on a table (tilted) tips over while settling (more than
    # max_settle_tilt): the explored points then no longer describe where it is. With hold_unrestable it goes
    # back to its explored pose and a fixture (a fixed constraint) holds it there, as the object was held while
    # it was explored, until the hand has closed; the lift starts from the released object (a hand-over).
    # Without, the trial reports the tip-over as a failure instead of trying the grasp.
    max_settle_tilt: float = np.radians(5.0)   # [rad]
    hold_unrestable: bool = True
    vhacd_resolution: int = 200000


@dataclass(frozen=True)
class TrialResult:
    """Outcome of one grasp trial."""

    success: bool
    lifted: float              # rise of the object's centre of mass [m]
    in_hand: bool              # the object touches the hand at the end
    reason: str
    held: bool = False         # held in its explored pose by the fixture until the hand closed
    swing: float = 0.0         # the object's rotation relative to the palm from the closed grip to the end [rad]


def convex_decomposition(mesh_path, resolution):
    """Path of a V-HACD decomposition of ``mesh_path`` (pybullet.vhacd), cached in the temporary directory by the
    mesh's content and the ``resolution``."""
    data = Path(mesh_path).read_bytes()
    key = hashlib.sha1(data + str(resolution).encode()).hexdigest()[:16]
    cache = Path(tempfile.gettempdir()) / 'tactex-vhacd'
    cache.mkdir(parents=True, exist_ok=True)
    target = cache / f'{Path(mesh_path).stem}-{key}.obj'
    if not target.exists():
        # A file of its own, moved into place whole: two first runs at once must not write one file.
        handle, partial = tempfile.mkstemp(suffix='.partial.obj', dir=cache)
        os.close(handle)
        with quiet_c_output():
            pybullet.vhacd(str(mesh_path), partial, str(cache / 'vhacd.log'), resolution=resolution)
        os.replace(partial, target)
    return str(target)



def wrist_pose(pinch, grasp_point_a, grasp_point_b, approach, width):
    """(hand_base position, rotation matrix) placing the pinch ``width`` apart between the grasp points.

    The pinch's thumb -> fingers line maps onto a -> b and the hand's palm approach onto ``approach`` (both
    made perpendicular to that line); the pinch centre goes to the grasp points' midpoint.
    """
    thumb, fingers = pinch.tips(width)
    hand_axis = (fingers - thumb) / np.linalg.norm(fingers - thumb)
    axis = np.asarray(grasp_point_b, float) - np.asarray(grasp_point_a, float)
    axis /= np.linalg.norm(axis)
    frames = []
    for line, towards in ((hand_axis, pinch.approach), (axis, np.asarray(approach, float))):
        towards = towards - (towards @ line) * line
        towards /= np.linalg.norm(towards)
        frames.append(np.stack([line, towards, np.cross(line, towards)], axis=1))
    rotation = frames[1] @ frames[0].T
    centre = 0.5 * (np.asarray(grasp_point_a, float) + np.asarray(grasp_point_b, float))
    return centre - rotation @ (0.5 * (thumb + fingers)), rotation


def wrist_angles(rotation, lower, upper):
    """(yaw, pitch, roll) of the wrist's Z-Y-X chain giving ``rotation`` within the joint limits ``lower`` and
    ``upper`` (3 each, [rad]), or None when no such angles exist.

    A rotation has two Z-Y-X angle sets, (y, p, r) and (y + pi, pi - p, r + pi), each angle also 2 pi further
    round; the first within the limits wins, the principal set first.
    """
    yaw, pitch, roll = Rotation.from_matrix(rotation).as_euler('ZYX')
    lower, upper = np.asarray(lower, float), np.asarray(upper, float)
    for base in ((yaw, pitch, roll), (yaw + np.pi, np.pi - pitch, roll + np.pi)):
        for turns in itertools.product((0.0, -2 * np.pi, 2 * np.pi), repeat=3):
            angles = np.asarray(base) + turns
            if np.all(angles >= lower) and np.all(angles <= upper):
                return tuple(float(a) for a in angles)
    return None


class GraspTrial:
    """One PyBullet world with the hand, a table and the object as a dynamic body."""

    def __init__(self, urdf_path, mesh_path, scale, position, orientation, config=TrialConfig()):
        self.config = config
        with quiet_c_output():
            self._client = client = BulletClient(connection_mode=pybullet.DIRECT)
        client.setPhysicsEngineParameter(fixedTimeStep=config.time_step, numSolverIterations=config.solver_iterations,
                                         deterministicOverlappingPairs=1)
        client.setGravity(0.0, 0.0, -9.81)
        mesh = trimesh.load(mesh_path, force='mesh')
        mesh.apply_scale(scale)
        rotation = Rotation.from_quat(orientation)
        bottom = float(np.min(rotation.apply(mesh.vertices)[:, 2])) + position[2]
        table = client.createCollisionShape(pybullet.GEOM_BOX, halfExtents=[0.3, 0.3, 0.02])
        self.table = client.createMultiBody(0.0, table, basePosition=[0.0, 0.0, bottom - 0.02])
        self.table_top = bottom
        # PyBullet's base frame is the centre of mass: the collision shape sits offset from it, so the mass is
        # where the solid's is (a mesh's origin can lie outside it, as the duck's does).
        centre_of_mass = np.array(mesh.center_mass if mesh.is_volume else mesh.centroid, dtype=float)
        shape = client.createCollisionShape(pybullet.GEOM_MESH, meshScale=[scale] * 3,
                                            fileName=convex_decomposition(mesh_path, config.vhacd_resolution),
                                            collisionFramePosition=list(-centre_of_mass))
        self.object = client.createMultiBody(config.object_mass, shape,
                                             basePosition=list(np.asarray(position) + rotation.apply(centre_of_mass)),
                                             baseOrientation=list(orientation))
        with quiet_c_output():
            self.hand = client.loadURDF(str(urdf_path), useFixedBase=True, flags=pybullet.URDF_USE_INERTIA_FROM_FILE)
        self.joints, self._efforts, limits, self._pinch_links = {}, {}, {}, set()
        for index in range(client.getNumJoints(self.hand)):
            info = client.getJointInfo(self.hand, index)
            client.changeDynamics(self.hand, index, lateralFriction=config.friction,
                                  spinningFriction=config.torsional_friction)
            if info[2] in (pybullet.JOINT_REVOLUTE, pybullet.JOINT_PRISMATIC):
                self.joints[info[1].decode()] = index
                self._efforts[info[1].decode()] = info[10]
                limits[info[1].decode()] = (info[8], info[9])
            # The pinching fingers' outer phalanges may touch during the approach; anything else stops it.
            link = info[12].decode()
            if link == PALM:
                self._palm = index
            if link.startswith(_PINCH_FINGERS) and link.endswith(('_distal', '_tip_sensor', '_middle',
                                                                  '_middle_sensor')):
                self._pinch_links.add(index)
        for body in (self.object, self.table):
            client.changeDynamics(body, -1, lateralFriction=config.friction)
        self._wrist_limits = tuple(zip(*(limits[name] for name in ARM_JOINTS[3:])))  # (lower, upper)

    def close(self):
        """Disconnect the physics world."""
        self._client.disconnect()

    def _command(self, targets, effort_scale=None):
        names = list(targets)
        forces = [self._efforts[n] * (1.0 if effort_scale is None or n in ARM_JOINTS else effort_scale)
                  for n in names]
        self._client.setJointMotorControlArray(self.hand, [self.joints[n] for n in names], pybullet.POSITION_CONTROL,
                                               targetPositions=[float(targets[n]) for n in names], forces=forces)

    def _run(self, duration, targets_at=None, effort_scale=None):
        steps = max(1, int(round(duration / self.config.time_step)))
        for step in range(steps):
            if targets_at is not None:
                self._command(targets_at((step + 1) / steps), effort_scale)
            self._client.stepSimulation()

    def _clear_pose(self, pinch, grasp_point_a, grasp_point_b, approach, open_width, points):
        """(grasp point a, grasp point b, hand approach, clear) of the deepest collision-free way in.

        The grasp points may move back against the affordance's ``approach`` (along the faces) in ``raise_step``
        steps up to ``max_raise``; the hand may come in along that approach turned about the grasp axis by any of
        ``approach_tilts``. A pose is clear when the wrist reaches it within its joint limits and every sphere of
        the opened hand (``PinchModel.body_spheres``) keeps ``body_margin`` from the explored ``points`` and
        ``table_margin`` above the table, at the grasp and at every ``path_step`` back along the hand's approach up
        to ``approach_distance`` (where it starts). The smallest raise wins, then the smaller tilt. A raise stops
        ``raise_support`` short of where either face's explored points end along the line back from its grasp
        point (``face_reach``): further, the grasp points would leave the faces. Without a clear pose the
        affordance comes back unchanged.
        """
        cfg = self.config
        a, b = np.asarray(grasp_point_a, float), np.asarray(grasp_point_b, float)
        approach = np.asarray(approach, float)
        axis = (b - a) / np.linalg.norm(b - a)
        centres, radii = pinch.body_spheres(open_width)
        explored = np.asarray(points, float) if points is not None and len(points) else None
        tree = cKDTree(explored) if explored is not None else None
        reach = cfg.max_raise if explored is None else min(
            face_reach(explored, a, -approach, cfg.support_radius, cfg.support_gap),
            face_reach(explored, b, -approach, cfg.support_radius, cfg.support_gap)) - cfg.raise_support
        backs = np.arange(0.0, cfg.approach_distance + 1e-9, cfg.path_step)
        for lift in np.arange(0.0, cfg.max_raise + 1e-9, cfg.raise_step):
            raised_a, raised_b = a - lift * approach, b - lift * approach
            if lift > 0 and lift > reach:
                break
            for tilt in sorted(cfg.approach_tilts, key=abs):
                direction = Rotation.from_rotvec(tilt * axis).apply(approach)
                # The hand's rotation follows from the grasp line and the direction alone, the same all the way in.
                if self._wrist_angles(wrist_pose(pinch, raised_a, raised_b, direction, open_width)[1]) is None:
                    continue
                if all(self._pose_clear(pinch, raised_a - back * direction, raised_b - back * direction, direction,
                                        open_width, centres, radii, tree) for back in backs):
                    return raised_a, raised_b, direction, True
        return a, b, approach, False

    def _wrist_angles(self, rotation):
        """The wrist joints' angles for the hand ``rotation`` within their limits, or None."""
        return wrist_angles(rotation, *self._wrist_limits)

    def _pose_clear(self, pinch, grasp_point_a, grasp_point_b, approach, open_width, centres, radii, tree):
        """Whether the opened hand placed on the grasp points keeps clear of the explored points and the table."""
        position, rotation = wrist_pose(pinch, grasp_point_a, grasp_point_b, approach, open_width)
        world = position + centres @ rotation.T
        if np.min(world[:, 2] - radii) < self.table_top + self.config.table_margin:
            return False
        if tree is None:
            return True
        distances, _ = tree.query(world)
        return bool(np.all(distances >= radii + self.config.body_margin))

    def _palm_side_touching(self):
        return any(c[3] not in self._pinch_links for c in self._client.getContactPoints(self.hand, self.object))

    def _arm_positions(self):
        return np.array([self._client.getJointState(self.hand, self.joints[n])[0] for n in ARM_JOINTS[:3]])

    def object_position(self):
        """World position of the object's centre of mass."""
        return np.array(self._client.getBasePositionAndOrientation(self.object)[0])

    def execute(self, pinch, grasp_point_a, grasp_point_b, approach, points=None):
        """Realise the pinch grasp at the two grasp points, lift and hold; return a TrialResult.

        The grasp points and the approach are first moved to a way in that keeps the opened hand clear of the
        explored ``points`` (N×3, ``_clear_pose``); the approach is a guarded move that stops where the palm side
        first touches the object.
        """
        cfg = self.config
        width = float(np.linalg.norm(np.asarray(grasp_point_b) - np.asarray(grasp_point_a)))
        if width > pinch.max_width:
            return TrialResult(False, 0.0, False, f'grasp width {width:.3f} m exceeds the pinch spread')
        open_width = min(width + 2 * cfg.clearance, pinch.max_width)
        grasp_point_a, grasp_point_b, approach, clear = self._clear_pose(pinch, grasp_point_a, grasp_point_b,
                                                                         approach, open_width, points)
        position, rotation = wrist_pose(pinch, grasp_point_a, grasp_point_b, approach, open_width)
        angles = self._wrist_angles(rotation)
        if angles is None:
            return TrialResult(False, 0.0, False, 'the wrist cannot turn the hand to the grasp within its limits')
        start = position - cfg.approach_distance * rotation @ pinch.approach
        wrist = dict(zip(ARM_JOINTS[3:], angles))
        open_posture = pinch.posture(open_width)
        closed_posture = pinch.posture(max(width - cfg.squeeze, 0.0))
        pose = {**dict(zip(ARM_JOINTS[:3], start)), **wrist, **open_posture}
        for name, index in self.joints.items():
            self._client.resetJointState(self.hand, index, float(pose.get(name, 0.0)))
        self._command(pose)
        explored_pose = self._client.getBasePositionAndOrientation(self.object)
        self._run(cfg.settle_time)
        # Tilt only: a spin about the vertical (a cylinder turning on its base) leaves the object where it was.
        settled = Rotation.from_quat(self._client.getBasePositionAndOrientation(self.object)[1])
        tilt = float(np.arccos(np.clip((settled * Rotation.from_quat(explored_pose[1]).inv()).apply(
            [0.0, 0.0, 1.0])[2], -1.0, 1.0)))
        fixture = None
        if tilt > cfg.max_settle_tilt:
            if not cfg.hold_unrestable:
                return TrialResult(False, 0.0, False, f'tipped over by {np.degrees(tilt):.0f} deg while settling on '
                                                      'the table: the explored pose cannot rest there')
            fixture = self._hold(*explored_pose)
        rest = self.object_position()

        def arm_at(fraction, origin, target):
            return {**dict(zip(ARM_JOINTS[:3], origin + fraction * (target - origin))), **wrist}

        steps = max(1, int(round(cfg.approach_time / cfg.time_step)))
        for step in range(steps):
            self._command({**arm_at((step + 1) / steps, start, position), **open_posture})
            self._client.stepSimulation()
            if cfg.guarded and self._palm_side_touching():
                break
        position = self._arm_positions()
        self._run(cfg.close_time, lambda f: {**arm_at(1.0, start, position), **{
            n: open_posture[n] + f * (closed_posture[n] - open_posture[n]) for n in closed_posture}},
            cfg.grip_effort_scale)
        if fixture is not None:
            self._client.removeConstraint(fixture)
        gripped = self._object_in_palm()
        lifted_position = position + np.array([0.0, 0.0, cfg.lift_height])
        # A cosine speed profile: no velocity step at either end of the lift to jerk the object out of the grip.
        self._run(cfg.lift_time, lambda f: {**arm_at(0.5 - 0.5 * np.cos(np.pi * f), position, lifted_position),
                                            **closed_posture}, cfg.grip_effort_scale)
        self._run(cfg.hold_time, lambda f: {**arm_at(1.0, position, lifted_position), **closed_posture},
                  cfg.grip_effort_scale)
        lifted = float(self.object_position()[2] - rest[2])
        swing = float((self._object_in_palm() * gripped.inv()).magnitude())
        in_hand = bool(self._client.getContactPoints(self.hand, self.object))
        success = lifted >= cfg.success_fraction * cfg.lift_height and in_hand
        reason = 'lifted and held' if success else ('dropped' if not in_hand else f'lifted only {lifted:.3f} m')
        if fixture is not None:
            reason += f' (tips over by {np.degrees(tilt):.0f} deg on the table: held in a fixture until closed)'
        if not clear:
            reason += ' (no collision-free way in: the hand came in on the affordance as planned)'
        return TrialResult(success, lifted, in_hand, reason, held=fixture is not None, swing=swing)

    def _object_in_palm(self):
        """The object's orientation in the palm frame (a Rotation)."""
        palm = self._client.getLinkState(self.hand, self._palm)[5]
        return Rotation.from_quat(palm).inv() * Rotation.from_quat(
            self._client.getBasePositionAndOrientation(self.object)[1])

    def _hold(self, position, orientation):
        """Put the object back at ``position``/``orientation`` at rest and fix it there; return the constraint."""
        client = self._client
        client.resetBasePositionAndOrientation(self.object, position, orientation)
        client.resetBaseVelocity(self.object, [0.0, 0.0, 0.0], [0.0, 0.0, 0.0])
        return client.createConstraint(self.object, -1, -1, -1, pybullet.JOINT_FIXED, [0.0, 0.0, 0.0],
                                       [0.0, 0.0, 0.0], position, childFrameOrientation=orientation)


def face_reach(points, start, direction, radius, max_gap):
    """How far the explored ``points`` (N×3) go on from ``start`` along the unit ``direction``: along the points
    within ``radius`` of that half-line, up to the first gap longer than ``max_gap`` (0 when none lies within
    ``max_gap`` of the start). A hole in the point set shorter than that does not end the face, as the distance
    to the nearest point would; another surface the line meets beyond a longer gap does not extend it."""
    along = (points - start) @ direction
    across = np.linalg.norm(points - start - np.outer(along, direction), axis=1)
    steps = np.diff(np.concatenate([[0.0], np.sort(along[(along >= 0.0) & (across <= radius)])]))
    return float(np.sum(steps[:np.argmax(steps > max_gap)] if np.any(steps > max_gap) else steps))


def run_trial(urdf_path, pinch, scene, affordance_points, config=TrialConfig(), offset=(0.0, 0.0, 0.0),
              points=None):
    """One trial: the object (scene = mesh_path, scale, position, orientation) moved by ``offset`` (x, y [m],
    yaw [rad]) from its explored pose, the grasp planned on the unperturbed points; returns a TrialResult.

    ``affordance_points`` = (grasp_point_a, grasp_point_b, approach); ``points`` the explored point set.
    """
    mesh_path, scale, position, orientation = scene
    yaw = Rotation.from_euler('z', offset[2])
    moved = np.asarray(position, float) + np.array([offset[0], offset[1], 0.0])
    trial = GraspTrial(urdf_path, mesh_path, scale, moved, (yaw * Rotation.from_quat(orientation)).as_quat(),
                       config)
    try:
        return trial.execute(pinch, *affordance_points, points=points)
    finally:
        trial.close()
