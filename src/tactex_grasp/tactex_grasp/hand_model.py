"""What the planner and the grasp execution need to know about the hand, derived from its URDF (pure).

A parallel (precision) grasp puts the thumb tip on one face and the index and middle tips side by side on the
other. ``PinchModel`` solves, with the hand's own kinematics, the finger postures of such a pinch for a range of
widths; the widest width it reaches is the hand's spread, which bounds the face-distance filter.
"""

import math
import xml.etree.ElementTree as ET

import numpy as np
from scipy.optimize import least_squares

from tactex_grasp.affordances import GraspParameters
from tactex_vmc.kinematics import HandKinematics

THUMB_TIP, INDEX_TIP, MIDDLE_TIP = 'thumb_tip_sensor', 'index_tip_sensor', 'middle_tip_sensor'
INDEX_DIP, MIDDLE_DIP = 'index_distal', 'middle_distal'
# The middle joints of the pinching chains (origins of these links): thumb MCP, index and middle PIP.
KNUCKLES = ('thumb_proximal', 'index_middle', 'middle_middle')
PINCH_JOINTS = ('thumb_cmc_abduction', 'thumb_cmc_flexion', 'thumb_mcp', 'thumb_ip',
                'index_abduction', 'index_mcp', 'index_pip', 'index_dip',
                'middle_abduction', 'middle_mcp', 'middle_pip', 'middle_dip')
# Ring and little finger take no part in a pinch; stretched (slightly back) they stay out of the space in front
# of the palm where the object goes.
STRETCHED = {'ring_mcp': -0.2, 'ring_pip': 0.0, 'ring_dip': 0.0,
             'little_mcp': -0.2, 'little_pip': 0.0, 'little_dip': 0.0}
# Straight-ish thumb and fingers, bent at the base joints (order of PINCH_JOINTS), and how hard the solver
# holds to it: the distal joints most.
_STRAIGHT = np.array([0.4, 0.3, 0.1, 0.1, 0.0, 1.3, 0.1, 0.1, 0.0, 1.3, 0.1, 0.1])
_STRAIGHTNESS = np.array([0.01, 0.01, 0.05, 0.05, 0.01, 0.01, 0.05, 0.05, 0.01, 0.01, 0.05, 0.05])
# The pinch family is solved from _MAX_WIDTH down in _WIDTH_STEP steps [m] (posture interpolates between them);
# a width counts as reached when the tips' surfaces end within _WIDTH_TOLERANCE of it [m].
_WIDTH_STEP = 0.01
_MAX_WIDTH = 0.15
_WIDTH_TOLERANCE = 0.002
# Wide pinches are shaped differently from narrow ones, blended linearly in between: a wide pinch takes an
# object as wide as the hand spans, whose top edges its knuckles and middle phalanges would otherwise land on
# (box top-1 1/9 with the narrow shape throughout, 8/9 with the blend, both at a 1 cm squeeze). Below the
# blend the narrow postures stay as they were, so the family still reaches down to the narrow widths the
# face-distance filter derives from it.
_WIDE_BLEND = (0.05, 0.09)      # widths where the blend starts and where it is complete [m]
# Narrow pinches put their centre further out (``narrow_depth``), blended in below 3 cm: 6 cm in front of the
# hand axis the thumb and fingers cannot close below ~2.4 cm, so a 3 cm handle (the telephone receiver's) could
# be neither accepted by the face-distance filter nor squeezed. The widths from 3 cm up keep their postures.
_NARROW_BLEND = (0.03, 0.01)    # widths where the narrow blend starts and where it is complete [m]


# The links along each finger, from its base to its tip sensor: their origins are the joints of the chain.
FINGER_CHAINS = (('thumb_metacarpal', 'thumb_proximal', 'thumb_distal', 'thumb_tip_sensor'),) + tuple(
    (f'{f}_proximal', f'{f}_middle', f'{f}_distal', f'{f}_tip_sensor') for f in ('index', 'middle', 'ring', 'little'))
PALM = 'palm'
_BODY_SPACING = 0.005      # spacing of the spheres that cover a phalanx or the palm: half a phalanx radius [m]
_PAD_PROUD = 0.0005        # phalanx pads stand this far proud of the phalanx surface (hand_description) [m]


def sphere_radii(urdf_path):
    """{link name: radius} of every link whose collision shape is a sphere (the fingertip sensors)."""
    return _collision_sizes(urdf_path, 'sphere', 'radius')


def _collision_sizes(urdf_path, shape, attribute):
    """{link name: float or float array} of the first ``shape`` collision's ``attribute`` of every link."""
    root = ET.parse(str(urdf_path)).getroot()
    sizes = {}
    for link in root.findall('link'):
        element = link.find(f'collision/geometry/{shape}')
        if element is not None:
            values = np.array([float(v) for v in element.get(attribute).split()])
            sizes[link.get('name')] = float(values[0]) if len(values) == 1 else values
    return sizes


class PinchModel:
    """Pinch postures of the hand: thumb tip opposite the index/middle tips, ``width`` apart (surface to surface).

    Vectors are in the hand_base frame (the wrist chain at zero). The hand comes in palm first along ``approach``
    (the palm normal, +x). The postures keep the thumb nearly straight, put the pinch centre ``depth`` in front
    of the hand axis and turn the index and middle distal phalanges along the approach (weight ``hook``): straight
    slanted fingers put their middle phalanges on an object's top edge (pinch centre only ~4 mm below it) before
    the tips get down the faces. ``body_spheres`` covers the hand in a pinch posture, so the execution can check a
    way in against the explored points.

    Towards the wide end (``_WIDE_BLEND``) the pinch centre moves to ``wide_depth``, the hook weight to
    ``wide_hook`` and the middle joints of the thumb, index and middle chains are pushed out along the pinch
    axis to at most ``knuckle_margin`` inside their own tip (weight ``knuckle_weight``): a C-shaped pinch whose
    knuckles stay out of the space between the tips. A true C (margin >= 0) cannot open 9 cm on this hand.
    Towards the narrow end (``_NARROW_BLEND``) the pinch centre moves out to ``narrow_depth``.
    """

    approach = np.array([1.0, 0.0, 0.0])

    def __init__(self, urdf_path, depth=0.06, hook=1.0, wide_depth=0.04, wide_hook=0.5, knuckle_margin=-0.005,
                 knuckle_weight=1.0, narrow_depth=0.08):
        self.kinematics = HandKinematics(str(urdf_path), (THUMB_TIP, INDEX_TIP, MIDDLE_TIP, INDEX_DIP, MIDDLE_DIP)
                                         + KNUCKLES)
        self._shape = np.array([depth, hook, 0.0]), np.array([wide_depth, wide_hook, knuckle_weight])
        self._knuckle_margin = knuckle_margin
        self._narrow_depth = narrow_depth
        self._chains = HandKinematics(str(urdf_path), sum(FINGER_CHAINS, ()))
        radii = sphere_radii(urdf_path)
        cylinders = _collision_sizes(urdf_path, 'cylinder', 'radius')
        # Each chain segment is covered by spheres of its phalanx's radius (pads included), the tip by its sphere.
        self._segment_radii = [cylinders[link] + _PAD_PROUD for chain in FINGER_CHAINS for link in chain[:-1]]
        self._tip_radii = [radii[chain[-1]] for chain in FINGER_CHAINS]
        self._palm = self._palm_spheres(_collision_sizes(urdf_path, 'box', 'size')[PALM])
        self.tip_radius = min(radii[INDEX_TIP], radii[MIDDLE_TIP])
        self._reach = radii[THUMB_TIP] + self.tip_radius      # tip-centre distance minus surface distance
        self._index = self.kinematics.index_of(PINCH_JOINTS)
        lower, upper = self.kinematics.lower[self._index], self.kinematics.upper[self._index]
        self._bounds = (lower, upper)
        self._straight = np.clip(_STRAIGHT, lower, upper)
        widths, postures, start = [], [], self._straight
        # The widest pinch first (from the straight posture), then ever narrower ones from their neighbours;
        # the family is the run of widths that the solver meets within tolerance.
        for width in np.arange(_MAX_WIDTH, -1e-9, -_WIDTH_STEP):
            posture = self._solve(width, start)
            thumb, fingers = self._tips(posture)
            if abs(np.linalg.norm(fingers - thumb) - self._reach - width) > _WIDTH_TOLERANCE:
                if widths:
                    break
                continue
            widths.insert(0, float(width))
            postures.insert(0, posture)
            start = posture
        if len(widths) < 2:
            raise ValueError(f'the hand cannot pinch {depth} m in front of its axis')
        self.widths = np.array(widths)
        self._postures = np.array(postures)
        self.max_width = float(self.widths[-1])

    @staticmethod
    def _palm_spheres(size):
        """(centres, radius) of spheres on the palm box's mid-plane that cover it (box from z = 0 down)."""
        thickness, width, length = size
        radius = 0.5 * thickness + _PAD_PROUD
        ys = np.arange(-0.5 * width + radius, 0.5 * width - radius + 1e-9, _BODY_SPACING)
        zs = np.arange(-length + radius, -radius + 1e-9, _BODY_SPACING)
        centres = np.array([(0.0, y, z) for y in ys for z in zs])
        return centres, np.full(len(centres), radius)

    def body_spheres(self, width):
        """(centres N×3 in the hand_base frame, radii N) of spheres covering the palm, every phalanx and every
        fingertip in the pinch posture ``width`` apart: what must stay clear of the object while the hand moves in.
        """
        posture = self.posture(width)
        q = np.zeros(self._chains.nq)
        for name, angle in posture.items():
            q[self._chains.index_of([name])[0]] = angle
        frames = iter(self._chains.positions(q))
        centres, radii = [self._palm[0]], [self._palm[1]]
        segment_radii, tip_radii = iter(self._segment_radii), iter(self._tip_radii)
        for chain, tip_radius in zip(FINGER_CHAINS, tip_radii):
            joints = np.array([next(frames) for _ in chain])
            for start, end in zip(joints[:-1], joints[1:]):
                count = max(2, int(np.ceil(np.linalg.norm(end - start) / _BODY_SPACING)) + 1)
                centres.append(start + np.linspace(0.0, 1.0, count)[:, None] * (end - start))
                radii.append(np.full(count, next(segment_radii)))
            centres.append(joints[-1:])
            radii.append([tip_radius])
        return np.concatenate(centres), np.concatenate(radii)

    def _tips(self, x):
        q = np.zeros(self.kinematics.nq)
        q[self._index] = x
        thumb, index, middle = self.kinematics.positions(q)[:3]
        return thumb, 0.5 * (index + middle)

    def _solve(self, width, start):
        blend = float(np.clip((width - _WIDE_BLEND[0]) / (_WIDE_BLEND[1] - _WIDE_BLEND[0]), 0.0, 1.0))
        narrow, wide = self._shape
        depth, hook, knuckle_weight = narrow + blend * (wide - narrow)
        narrowing = float(np.clip((_NARROW_BLEND[0] - width) / (_NARROW_BLEND[0] - _NARROW_BLEND[1]), 0.0, 1.0))
        depth += narrowing * (self._narrow_depth - depth)

        def residuals(x):
            q = np.zeros(self.kinematics.nq)
            q[self._index] = x
            thumb, index, middle, index_dip, middle_dip, *knuckles = self.kinematics.positions(q)
            fingers = 0.5 * (index + middle)
            gap = fingers - thumb
            axis = gap / np.linalg.norm(gap)
            centre = 0.5 * (thumb + fingers)
            # Distal phalanges along the approach: the fingers hook over an object's edge instead of landing on it.
            hooks = [hook * (1.0 - (tip - dip) @ self.approach / np.linalg.norm(tip - dip))
                     for tip, dip in ((index, index_dip), (middle, middle_dip))]
            # How far each knuckle stands out beyond its own tip along the pinch axis (negative: inside it).
            outward = [(thumb - knuckles[0]) @ axis, (knuckles[1] - index) @ axis, (knuckles[2] - middle) @ axis]
            clearance = [knuckle_weight * max(0.0, self._knuckle_margin - o) for o in outward]
            return np.concatenate([
                # Weights relative to the width's (1): the axis across the approach is held 10 times, the depth in
                # front of the palm 3 times as hard (hand-tuned with the rest of the family's residuals).
                [np.linalg.norm(gap) - self._reach - width,
                 10.0 * (gap @ self.approach),                     # pinch axis across the approach
                 3.0 * (centre @ self.approach - depth),
                 np.linalg.norm(index - middle) - 2.2 * self.tip_radius],   # index and middle side by side
                hooks, clearance, _STRAIGHTNESS * (x - self._straight)])
        return least_squares(residuals, start, bounds=self._bounds).x

    def posture(self, width):
        """{joint: angle} of the pinch ``width`` apart (clipped to [0, max_width]), ring/little stretched."""
        width = float(np.clip(width, 0.0, self.max_width))
        angles = [np.interp(width, self.widths, self._postures[:, j]) for j in range(len(PINCH_JOINTS))]
        return {**dict(zip(PINCH_JOINTS, angles)), **STRETCHED}

    def tips(self, width):
        """(thumb tip centre, mean of index/middle tip centres) of the pinch ``width`` apart."""
        posture = self.posture(width)
        return self._tips(np.array([posture[name] for name in PINCH_JOINTS]))


def default_parameters(urdf_path, pinch=None):
    """GraspParameters whose hand-dependent thresholds come from the hand: fingertip size and pinch spread."""
    pinch = pinch or PinchModel(urdf_path)
    radius = pinch.tip_radius
    kinematics = HandKinematics(str(urdf_path), (MIDDLE_TIP,))
    hand_length = float(np.linalg.norm(kinematics.positions(np.zeros(kinematics.nq))[0]))
    return GraspParameters(
        min_face_area=radius ** 2,                   # a fingertip's contact patch fits on the face
        min_overlap_area=0.5 * radius ** 2,          # ... and mostly on the overlap
        max_face_area=hand_length ** 2,              # a face the hand can still span
        # The pinch must open a fingertip radius wider than the faces each side and squeeze a radius narrower.
        min_width=float(pinch.widths[0]) + radius,
        max_width=pinch.max_width - 2 * radius,
        min_axis_tilt=math.radians(35.0))
