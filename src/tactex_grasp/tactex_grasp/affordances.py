"""Grasp affordances: ranked pairs of opposing planar faces of an oriented point set (pure).

Every pair of faces goes through the filter pipeline of Bierbaum et al. (section 4), in its order:
parallelism, face size, mutual visibility, face distance. A filter returns 0 to reject a pair or a positive
value to accept it; an accepted pair's score is the sum of its filter outputs. An optional fifth filter,
approach, rejects pairs whose grasp axis is nearly parallel to the approach hint (the hand could not come in
along the hint perpendicular to the axis, e.g. a bottom face resting on a support); ``min_axis_tilt = 0``
switches it off and leaves the paper's pipeline alone.

Beyond the paper, the ranking adds a centre term to the score (not a filter: it rejects nothing, and ``score``
stays the sum of the filter outputs), ``centre_weight × max(0, 1 - offset / centre_offset_scale)``. The offset is
the grasp centre's distance from the centroid of the occupied ``centre_cell`` cells of the point set (a proxy for
the centre of mass that the contacts' uneven density does not pull), measured across the approach hint (the hand
comes from above, so that is the lever arm gravity turns the held object about). A pinch holds the object at two
patches; an elongated object held off its centre turns out of the grip during the hold (telephone receiver: handle
pinches 2-4 cm off the centre lifted only 6-8 cm, 1-2 cm off it held). ``centre_weight = 0`` switches it off.

Grasp points are the centre of the overlap region of the two faces in the grasping plane (midway between the
faces, perpendicular to the mean grasp axis), projected onto each face's plane.
"""

from dataclasses import dataclass, field, fields, replace
import math
import time

import numpy as np
from shapely.geometry import Polygon

from tactex_grasp.faces import FaceParameters, grow_faces, plane_basis

FILTERS = ('parallelism', 'face_size', 'mutual_visibility', 'face_distance', 'approach')


@dataclass(frozen=True)
class GraspParameters:
    """Every threshold of the planner. ``tactex_grasp.hand_model.default_parameters`` derives the hand-dependent
    ones (face size, overlap, distance, axis tilt) from the hand URDF; the numbers here are hand-agnostic
    fallbacks for tests and tools."""

    neighbour_count: int = 12             # region growing: nearest neighbours linked per point
    neighbour_radius: float = 0.025       # region growing: ... up to this distance [m]
    max_normal_angle: float = 0.35        # region growing: normal deviation from the face normal [rad]
    max_plane_distance: float = 0.004     # region growing: point-to-plane distance [m]
    min_face_points: int = 4              # region growing: smallest face [points]
    outline_radius: float = 0.005         # boundary polygon grown by this (half the contact spacing) [m]
    max_parallel_angle: float = 0.35      # parallelism: largest angle between one normal and the other's reverse [rad]
    min_face_area: float = 0.8e-4         # face size: smaller face at least this (a fingertip's patch) [m^2]
    max_face_area: float = 0.036          # face size: larger face at most this (what the hand can span) [m^2]
    min_overlap_area: float = 0.4e-4      # mutual visibility: overlap in the grasping plane at least this [m^2]
    min_width: float = 0.01               # face distance: at least this (fingertips must fit between) [m]
    max_width: float = 0.11               # face distance: at most the hand's thumb-finger spread [m]
    min_axis_tilt: float = 0.6            # approach: grasp axis at least this far from the approach hint [rad]
    approach_hint: tuple = (0.0, 0.0, -1.0)   # direction the hand prefers to approach in (from above)
    # Centre term: weight 2 makes a centimetre of offset (0.4) outweigh the usual spread of the filter outputs
    # between the pinches along one handle; within half the hand length (5 cm) of the centre it has a say.
    centre_weight: float = 2.0            # centre term: its weight in the ranking (0: off)
    centre_offset_scale: float = 0.05     # centre term: offset across the approach hint where it reaches 0 [m]
    centre_cell: float = 0.02             # centre term: cell size of the occupied-cell centroid [m]

    def face_parameters(self):
        """The region-growing part."""
        return FaceParameters(neighbour_count=self.neighbour_count, neighbour_radius=self.neighbour_radius,
                              max_angle=self.max_normal_angle, max_plane_distance=self.max_plane_distance,
                              min_points=self.min_face_points)


PARAMETER_NAMES = tuple(f.name for f in fields(GraspParameters) if f.name != 'approach_hint')
_INTEGER_PARAMETERS = ('neighbour_count', 'min_face_points')


def check_parameters(params):
    """Return a message naming the first nonsensical parameter, or '' when all make sense."""
    for name in PARAMETER_NAMES:
        value = getattr(params, name)
        if not isinstance(value, (int, float)) or not math.isfinite(value):
            return f"parameter '{name}' must be a finite number, got {value!r}"
        if value < 0 or (value == 0 and name not in ('min_axis_tilt', 'min_overlap_area', 'min_face_area',
                                                      'min_width', 'outline_radius', 'centre_weight')):
            return f"parameter '{name}' must be {'> 0' if value == 0 else '>= 0'}, got {value!r}"
    for angle in ('max_normal_angle', 'max_parallel_angle', 'min_axis_tilt'):
        if getattr(params, angle) > math.pi / 2:
            return f"parameter '{angle}' must be at most pi/2 rad, got {getattr(params, angle)!r}"
    for name, least in (('min_face_points', 3), ('neighbour_count', 1)):
        if getattr(params, name) < least or getattr(params, name) != int(getattr(params, name)):
            return f"parameter '{name}' must be an integer >= {least}, got {getattr(params, name)!r}"
    if params.min_face_area > params.max_face_area:
        return f"'min_face_area' ({params.min_face_area}) exceeds 'max_face_area' ({params.max_face_area})"
    if params.min_width >= params.max_width:
        return f"'min_width' ({params.min_width}) must be below 'max_width' ({params.max_width})"
    hint = np.asarray(params.approach_hint, dtype=float)
    if hint.shape != (3,) or not np.all(np.isfinite(hint)) or np.linalg.norm(hint) < 1e-9:
        return f"'approach_hint' must be a non-zero 3-vector, got {params.approach_hint!r}"
    return ''


def replace_parameters(params, values):
    """``params`` with the fields in ``values`` (a dict) replaced, integers kept integers."""
    return replace(params, **{n: (int(v) if n in _INTEGER_PARAMETERS else v) for n, v in values.items()})


def with_overrides(params, names, values):
    """``params`` with the named fields replaced (ValueError for unknown names or a length mismatch)."""
    if len(names) != len(values):
        raise ValueError(f'{len(names)} override names but {len(values)} values')
    unknown = [n for n in names if n not in PARAMETER_NAMES]
    if unknown:
        raise ValueError(f"unknown parameter(s) {unknown}; known: {', '.join(PARAMETER_NAMES)}")
    # A non-integer count stays a float so check_parameters can name it.
    return replace(params, **{n: (int(v) if n in _INTEGER_PARAMETERS and float(v).is_integer() else float(v))
                              for n, v in zip(names, values)})


@dataclass(frozen=True)
class Affordance:
    """One accepted face pair: face a takes the thumb, face b the opposing fingers."""

    face_a: int
    face_b: int
    filters: dict                 # filter name -> output (> 0), in pipeline order
    score: float
    width: float                  # distance between the faces along the grasp axis [m]
    overlap_area: float           # [m^2]
    grasp_point_a: np.ndarray
    grasp_point_b: np.ndarray
    approach: np.ndarray          # unit approach direction, perpendicular to the grasp axis
    centre: float = 0.0           # centre term (module docstring); the ranking key is score + centre

    @property
    def rank_key(self):
        """What the affordances are ranked by: the score plus the centre term."""
        return self.score + self.centre


@dataclass
class GraspResult:
    """Faces found, ranked affordances (best first) and the planner's wall time [s]."""

    faces: list
    affordances: list = field(default_factory=list)
    compute_time: float = 0.0


def parallelism(face_a, face_b, params):
    """1 - angle / max_parallel_angle, where angle is between n_a and -n_b (opposing normals); 0 rejects."""
    angle = math.acos(float(np.clip(-face_a.normal @ face_b.normal, -1.0, 1.0)))
    return max(0.0, 1.0 - angle / params.max_parallel_angle)


def face_size(face_a, face_b, params):
    """a / (a + min_face_area) of the smaller area a, when both lie within [min_face_area, max_face_area]."""
    small, large = sorted((face_a.area, face_b.area))
    if small < params.min_face_area or large > params.max_face_area or small <= 0:
        return 0.0
    return small / (small + params.min_face_area)


def grasping_frame(face_a, face_b):
    """The grasping plane: (unit grasp axis from face a toward face b, origin midway, in-plane basis 2×3)."""
    # The mean of one normal and the other's reverse; sensed normals may point in or out, so orient by the centres.
    axis = face_a.normal - face_b.normal
    axis /= np.linalg.norm(axis)
    if (face_b.centre - face_a.centre) @ axis < 0:
        axis = -axis
    # Midway between the two planes along the axis, through the faces' mean centre.
    origin = 0.5 * (face_a.centre + face_b.centre)
    return axis, origin, plane_basis(axis)


def _projected(face, basis, origin):
    """The face's boundary polygon projected along the grasp axis into the grasping plane."""
    # An affine image of a convex polygon is convex, so it needs no repair unless it degenerates.
    polygon = Polygon((face.boundary() - origin) @ basis.T)
    return polygon if polygon.is_valid else Polygon()


def mutual_visibility(face_a, face_b, params):
    """(overlap area / smaller projected area, overlap polygon) in the grasping plane; 0 rejects."""
    axis, origin, basis = grasping_frame(face_a, face_b)
    overlap = _projected(face_a, basis, origin).intersection(_projected(face_b, basis, origin))
    area = overlap.area
    if area <= 0 or area < params.min_overlap_area:
        return 0.0, overlap
    return area / min(face_a.area, face_b.area), overlap


def face_distance(width, params):
    """1 - width / max_width for a width within [min_width, max_width] (narrower grasps are steadier); 0 rejects."""
    if not params.min_width <= width <= params.max_width:
        return 0.0
    return 1.0 - width / params.max_width


def approach_filter(axis, params):
    """sin of the angle between the grasp axis and the approach hint, when that angle is >= min_axis_tilt."""
    hint = np.asarray(params.approach_hint, dtype=float)
    hint /= np.linalg.norm(hint)
    tilt = math.acos(float(np.clip(abs(axis @ hint), 0.0, 1.0)))
    if tilt < params.min_axis_tilt:
        return 0.0
    return max(math.sin(tilt), 1e-6)


def approach_direction(axis, params):
    """The approach hint made perpendicular to the grasp axis (any perpendicular when they are parallel)."""
    hint = np.asarray(params.approach_hint, dtype=float)
    direction = hint - (hint @ axis) * axis
    if np.linalg.norm(direction) < 1e-6:
        direction = plane_basis(axis)[0]
    return direction / np.linalg.norm(direction)


def occupied_centroid(points, cell):
    """Centroid of one point per occupied ``cell``-sized grid cell: the explored surface's centre, whatever the
    density the contacts sample it at."""
    points = np.asarray(points, dtype=float)
    _, first = np.unique(np.floor(points / cell).astype(np.int64), axis=0, return_index=True)
    return points[first].mean(axis=0)


def centre_term(midpoint, centre, params):
    """centre_weight × max(0, 1 - offset / centre_offset_scale), the grasp centre's offset from ``centre`` taken
    across the approach hint."""
    hint = np.asarray(params.approach_hint, dtype=float)
    hint /= np.linalg.norm(hint)
    offset = np.asarray(midpoint, dtype=float) - centre
    offset -= (offset @ hint) * hint
    return params.centre_weight * max(0.0, 1.0 - float(np.linalg.norm(offset)) / params.centre_offset_scale)


def _plane_hit(point, axis, face):
    """Where the line through ``point`` along ``axis`` meets the face's plane."""
    t = ((face.centre - point) @ face.normal) / (axis @ face.normal)
    return point + t * axis


def evaluate_pair(face_a, face_b, index_a, index_b, params, object_centre=None):
    """Run the pipeline on one ordered pair; return an Affordance or None when a filter rejects it.

    With the ``object_centre`` (``occupied_centroid``) and ``centre_weight > 0`` it carries the centre term.
    """
    outputs = {'parallelism': parallelism(face_a, face_b, params)}
    if not outputs['parallelism']:
        return None
    outputs['face_size'] = face_size(face_a, face_b, params)
    if not outputs['face_size']:
        return None
    visibility, overlap = mutual_visibility(face_a, face_b, params)
    outputs['mutual_visibility'] = visibility
    if not visibility:
        return None
    axis, origin, basis = grasping_frame(face_a, face_b)
    centre = np.asarray(overlap.centroid.coords[0])
    midpoint = origin + centre @ basis
    point_a = _plane_hit(midpoint, axis, face_a)
    point_b = _plane_hit(midpoint, axis, face_b)
    width = float((point_b - point_a) @ axis)
    outputs['face_distance'] = face_distance(width, params)
    if not outputs['face_distance']:
        return None
    if params.min_axis_tilt > 0:
        outputs['approach'] = approach_filter(axis, params)
        if not outputs['approach']:
            return None
    centre = 0.0
    if object_centre is not None and params.centre_weight > 0:
        centre = centre_term(0.5 * (point_a + point_b), object_centre, params)
    return Affordance(face_a=index_a, face_b=index_b, filters=outputs, score=float(sum(outputs.values())),
                      width=width, overlap_area=float(overlap.area), grasp_point_a=point_a, grasp_point_b=point_b,
                      approach=approach_direction(axis, params), centre=centre)


def plan_grasps(points, normals, params=GraspParameters(), max_results=None):
    """Faces and ranked affordances (best score plus centre term first, ties by face indices) of an oriented
    point set."""
    start = time.perf_counter()
    faces = grow_faces(points, normals, params.face_parameters(), params.outline_radius)
    normals_matrix = np.array([f.normal for f in faces]).reshape(-1, 3)
    # Only nearly opposing normals can pass the parallelism filter; this prunes the O(F^2) loop cheaply.
    opposing = np.argwhere(np.triu(-normals_matrix @ normals_matrix.T > math.cos(params.max_parallel_angle), 1))
    centre = occupied_centroid(points, params.centre_cell) if len(opposing) else None
    affordances = []
    for i, j in opposing:
        affordance = evaluate_pair(faces[i], faces[j], int(i), int(j), params, centre)
        if affordance is not None:
            affordances.append(affordance)
    affordances.sort(key=lambda x: (-x.rank_key, x.face_a, x.face_b))
    if max_results is not None:
        affordances = affordances[:max_results]
    return GraspResult(faces=faces, affordances=affordances, compute_time=time.perf_counter() - start)
