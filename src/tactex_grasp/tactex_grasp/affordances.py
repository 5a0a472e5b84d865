"""Grasp affordances: ranked pairs of opposing planar faces of an oriented point set (pure).

Every pair of faces that could pass (``candidate_pairs``, an exact bound: only nearly opposing faces in reach are
paired, within a budget of pairs per request) goes
through the filter pipeline of Bierbaum et al. (section 4), in its order: parallelism, face size, mutual
visibility, face distance. A filter returns 0 to reject a pair or a positive value to accept it; an accepted
pair's score is the sum of its filter outputs. An optional fifth filter,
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
from scipy.spatial import cKDTree
import shapely
from shapely.geometry import Polygon

from tactex_common.bounds import MAX_COORDINATE
from tactex_grasp.faces import FaceParameters, PlanningError, face_boundaries, grow_faces, plane_basis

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


# The neighbour graph holds up to 2 x points x count entries: a bound keeps a request's memory sane (its padded
# form has a budget of its own, faces.MAX_PADDED_NEIGHBOURS).
MAX_NEIGHBOUR_COUNT = 256
# The range of each planner threshold: check_parameters refuses a value outside it, the grasp node declares it in
# the parameter's descriptor. Lengths, areas and the weight are bounded by 1 km (tactex_common.bounds), the angles
# by a right angle; a centre cell below 0.1 mm would only make the occupied-cell centroid the points' mean.
PARAMETER_RANGES = {**{name: (0.0, MAX_COORDINATE) for name in PARAMETER_NAMES},
                    'neighbour_count': (1, MAX_NEIGHBOUR_COUNT), 'min_face_points': (3, 1000000),
                    'max_normal_angle': (0.0, math.pi / 2), 'max_parallel_angle': (0.0, math.pi / 2),
                    'min_axis_tilt': (0.0, math.pi / 2), 'centre_cell': (1e-4, MAX_COORDINATE)}


def check_parameters(params):
    """Return a message naming the first nonsensical parameter, or '' when all make sense."""
    for name in PARAMETER_NAMES:
        value = getattr(params, name)
        if not isinstance(value, (int, float)) or not math.isfinite(value):
            return f"parameter '{name}' must be a finite number, got {value!r}"
    for name in _INTEGER_PARAMETERS:
        value, (least, most) = getattr(params, name), PARAMETER_RANGES[name]
        if not least <= value <= most or value != int(value):
            return f"parameter '{name}' must be an integer in [{least}, {most}], got {value!r}"
    for name in PARAMETER_NAMES:
        value, (least, most) = getattr(params, name), PARAMETER_RANGES[name]
        if value < 0 or (value == 0 and name not in ('min_axis_tilt', 'min_overlap_area', 'min_face_area',
                                                      'min_width', 'outline_radius', 'centre_weight')):
            return f"parameter '{name}' must be {'> 0' if value == 0 else '>= 0'}, got {value!r}"
        if not least <= value <= most:
            return f"parameter '{name}' must be in [{least:g}, {most:g}], got {value!r}"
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


def _dot(a, b):
    """Dot products over the last axis."""
    return np.einsum('...i,...i->...', a, b)


def parallelism(normals_a, normals_b, params):
    """1 - angle / max_parallel_angle, where angle is between n_a and -n_b (opposing normals); 0 rejects.

    Like every filter here it takes arrays of pairs (one pair per row; a single pair works too).
    """
    angle = np.arccos(np.clip(-_dot(normals_a, normals_b), -1.0, 1.0))
    return np.maximum(0.0, 1.0 - angle / params.max_parallel_angle)


def face_away(centres_a, normals_a, centres_b, normals_b):
    """Whether each face's outward normal points away from the other face: fingers pressing each face inward
    then squeeze toward the other one. Two walls of a slot or cavity face each other and are rejected."""
    between = centres_b - centres_a
    return (_dot(normals_a, between) < 0.0) & (_dot(normals_b, between) > 0.0)


def face_size(areas_a, areas_b, params):
    """a / (a + min_face_area) of the smaller area a, when both lie within [min_face_area, max_face_area]."""
    small, large = np.minimum(areas_a, areas_b), np.maximum(areas_a, areas_b)
    accepted = (small >= params.min_face_area) & (large <= params.max_face_area) & (small > 0)
    return np.where(accepted, small / np.maximum(small + params.min_face_area, 1e-300), 0.0)


def grasping_frames(centres_a, normals_a, centres_b, normals_b):
    """The grasping planes: (unit grasp axes from face a toward face b, origins midway, in-plane bases M×2×3)."""
    # The mean of one normal and the other's reverse, oriented from face a toward face b.
    axes = normals_a - normals_b
    axes /= np.linalg.norm(axes, axis=-1, keepdims=True)
    axes *= np.where(_dot(centres_b - centres_a, axes) < 0, -1.0, 1.0)[..., None]
    # Midway between the two planes along the axis, through the faces' mean centre.
    origins = 0.5 * (centres_a + centres_b)
    return axes, origins, plane_basis(axes)


def _projected(boundaries, origins, bases):
    """Face boundaries (3D vertices, one array per pair) projected along each pair's grasp axis into its grasping
    plane (origins M×3, bases M×2×3), as shapely polygons."""
    sizes = [len(boundary) for boundary in boundaries]
    uv = np.einsum('nj,nij->ni', np.concatenate(boundaries) - np.repeat(origins, sizes, axis=0),
                   np.repeat(bases, sizes, axis=0))
    polygons = shapely.polygons(shapely.linearrings(uv, indices=np.repeat(np.arange(len(sizes)), sizes)))
    # An affine image of a convex polygon is convex, so it needs no repair unless it degenerates.
    return np.where(shapely.is_valid(polygons), polygons, Polygon())


def mutual_visibility(boundaries_a, boundaries_b, areas_a, areas_b, origins, bases, params):
    """(overlap area / the smaller face's area, overlap polygons) of face pairs, given by their faces' boundaries
    (``Face.boundary``, one array per pair) and areas, in their grasping planes (``grasping_frames``); 0 rejects."""
    overlaps = shapely.intersection(_projected(boundaries_a, origins, bases), _projected(boundaries_b, origins, bases))
    areas = shapely.area(overlaps)
    accepted = (areas > 0) & (areas >= params.min_overlap_area)
    return np.where(accepted, areas / np.maximum(np.minimum(areas_a, areas_b), 1e-300), 0.0), overlaps


def face_distance(widths, params):
    """1 - width / max_width for a width within [min_width, max_width] (narrower grasps are steadier); 0 rejects."""
    accepted = (params.min_width <= widths) & (widths <= params.max_width)
    return np.where(accepted, 1.0 - widths / params.max_width, 0.0)


def _unit_hint(params):
    hint = np.asarray(params.approach_hint, dtype=float)
    return hint / np.linalg.norm(hint)


def approach_filter(axes, params):
    """sin of the angle between the grasp axis and the approach hint, when that angle is >= min_axis_tilt."""
    tilt = np.arccos(np.clip(np.abs(axes @ _unit_hint(params)), 0.0, 1.0))
    return np.where(tilt >= params.min_axis_tilt, np.maximum(np.sin(tilt), 1e-6), 0.0)


def approach_directions(axes, params):
    """The approach hint made perpendicular to each grasp axis (any perpendicular when they are parallel)."""
    hint = np.asarray(params.approach_hint, dtype=float)
    directions = hint - (axes @ hint)[..., None] * axes
    parallel = np.linalg.norm(directions, axis=-1) < 1e-6
    directions = np.where(parallel[..., None], plane_basis(axes)[..., 0, :], directions)
    return directions / np.linalg.norm(directions, axis=-1, keepdims=True)


def occupied_centroid(points, cell):
    """Centroid of one point per occupied ``cell``-sized grid cell: the explored surface's centre, whatever the
    density the contacts sample it at."""
    points = np.asarray(points, dtype=float)
    cells = np.floor(points / cell).astype(np.int64)
    # A stable sort by cell puts each cell's points together, its first contact first (np.unique(axis=0) is ~10x
    # slower on rows).
    order = np.lexsort(cells.T[::-1])
    starts = np.concatenate([[True], np.any(np.diff(cells[order], axis=0) != 0, axis=1)])
    return points[order[starts]].mean(axis=0)


def centre_term(midpoints, centre, params):
    """centre_weight × max(0, 1 - offset / centre_offset_scale), each grasp centre's offset from ``centre`` taken
    across the approach hint."""
    hint = _unit_hint(params)
    offsets = np.asarray(midpoints, dtype=float) - centre
    offsets -= (offsets @ hint)[..., None] * hint
    return params.centre_weight * np.maximum(0.0, 1.0 - np.linalg.norm(offsets, axis=-1) / params.centre_offset_scale)


def _plane_hits(points, axes, centres, normals):
    """Where the lines through ``points`` along ``axes`` meet the planes (centres, normals)."""
    return points + (_dot(centres - points, normals) / _dot(axes, normals))[..., None] * axes


def _planes(faces):
    """(centres, normals) of the faces as M×3 arrays."""
    return (np.array([face.centre for face in faces]).reshape(-1, 3),
            np.array([face.normal for face in faces]).reshape(-1, 3))


def _keep(columns, mask):
    """The rows of every column (array) where ``mask`` holds."""
    return {name: values[mask] for name, values in columns.items()}


def evaluate_pairs(faces, pairs, params, object_centre=None):
    """Run the pipeline on the ordered face pairs (index pairs into ``faces``); return the Affordances of the
    pairs no filter rejects, in the order of ``pairs``. Each filter runs at once on all the pairs still in.

    With the ``object_centre`` (``occupied_centroid``) and ``centre_weight > 0`` they carry the centre term.
    """
    pairs = np.asarray(pairs, dtype=int).reshape(-1, 2)
    centres, normals = _planes(faces)
    areas = np.array([face.area for face in faces])
    a, b = pairs[:, 0], pairs[:, 1]
    pair = {'a': a, 'b': b, 'parallelism': parallelism(normals[a], normals[b], params),
            'face_size': face_size(areas[a], areas[b], params)}
    outside = face_away(centres[a], normals[a], centres[b], normals[b])
    pair = _keep(pair, (pair['parallelism'] > 0) & (pair['face_size'] > 0) & outside)
    if not len(pair['a']):
        return []
    a, b = pair['a'], pair['b']
    pair['axis'], pair['origin'], pair['basis'] = grasping_frames(centres[a], normals[a], centres[b], normals[b])
    boundaries = face_boundaries(faces)
    pair['mutual_visibility'], pair['overlap'] = mutual_visibility(
        [boundaries[i] for i in a], [boundaries[j] for j in b], areas[a], areas[b], pair['origin'], pair['basis'],
        params)
    pair = _keep(pair, pair['mutual_visibility'] > 0)
    if not len(pair['a']):
        return []
    a, b, axes = pair['a'], pair['b'], pair['axis']
    overlap_centres = shapely.get_coordinates(shapely.centroid(pair['overlap']))
    midpoints = pair['origin'] + np.einsum('mi,mij->mj', overlap_centres, pair['basis'])
    pair['point_a'] = _plane_hits(midpoints, axes, centres[a], normals[a])
    pair['point_b'] = _plane_hits(midpoints, axes, centres[b], normals[b])
    pair['width'] = _dot(pair['point_b'] - pair['point_a'], axes)
    pair['face_distance'] = face_distance(pair['width'], params)
    if params.min_axis_tilt > 0:
        pair['approach'] = approach_filter(axes, params)
    names = [name for name in FILTERS if name in pair]
    pair = _keep(pair, np.all([pair[name] > 0 for name in names], axis=0))
    pair['centre'] = np.zeros(len(pair['a']))
    if object_centre is not None and params.centre_weight > 0:
        pair['centre'] = centre_term(0.5 * (pair['point_a'] + pair['point_b']), object_centre, params)
    directions = approach_directions(pair['axis'], params)
    return [Affordance(face_a=int(pair['a'][k]), face_b=int(pair['b'][k]),
                       filters={name: float(pair[name][k]) for name in names},
                       score=float(sum(float(pair[name][k]) for name in names)), width=float(pair['width'][k]),
                       overlap_area=float(pair['overlap'][k].area), grasp_point_a=pair['point_a'][k],
                       grasp_point_b=pair['point_b'][k], approach=directions[k], centre=float(pair['centre'][k]))
            for k in range(len(pair['a']))]


# Candidate pairs one request may bring to the pipeline: memory and time grow with them (mutual visibility is a
# polygon intersection per pair, ~20 us), so a budget keeps a request from stalling or exhausting the grasp node.
# Real explorations stay far below it (20k samples of the receiver: tens of thousands at most).
DEFAULT_MAX_PAIRS = 500000


def candidate_pairs(faces, params, max_pairs=DEFAULT_MAX_PAIRS):
    """The face index pairs (i < j, in order) that parallelism and face distance could accept, found without
    forming all F² pairs: nearly opposing normals, and centres at most ``max_width`` plus both faces' radii apart.
    PlanningError when more than ``max_pairs`` candidates would be formed.

    The bound is exact, not a heuristic: a pair's grasp points lie on one line along its axis inside both faces'
    outlines (through the centroid of their overlap), so they are at most the width apart and each within its
    face's radius (the farthest outline vertex from its centre) of that centre. The search is one KD-tree over
    each face's centre and its scaled normal against the centres and reversed normals, so faces that do not
    nearly oppose are never paired; faces larger than half the width (few: each spans a hand) are paired
    with every face directly, so that one of them does not widen every other face's search.
    """
    if len(faces) < 2:
        return np.zeros((0, 2), dtype=int)
    centres, normals = _planes(faces)
    # A face's outline is in plane coordinates about its centre: its radius needs no 3D boundary.
    outline, owner = shapely.get_coordinates(shapely.get_exterior_ring([face.polygon for face in faces]),
                                             return_index=True)
    radii = np.zeros(len(faces))
    np.maximum.at(radii, owner, np.linalg.norm(outline, axis=1))
    large = radii > 0.5 * params.max_width
    small = np.flatnonzero(~large)
    # Opposing within max_parallel_angle: |n_a + n_b| <= 2 sin(angle / 2). Normals scaled so that this bound
    # weighs as much as the distance bound, one 6D ball of sqrt(2) times the distance bound holds every such pair.
    reach = params.max_width + 2.0 * (radii[small].max() if len(small) else 0.0) + 1e-9
    scale = reach / max(2.0 * math.sin(0.5 * params.max_parallel_angle), 1e-6)
    forward = cKDTree(np.hstack([centres[small], scale * normals[small]]))
    reverse = cKDTree(np.hstack([centres[small], -scale * normals[small]]))
    ball = math.sqrt(2.0) * reach
    count = (forward.count_neighbors(reverse, ball) // 2 if len(small) > 1 else 0) + int(large.sum()) * len(faces)
    if count > max_pairs:
        raise PlanningError(f'{len(faces)} faces would form {count} candidate pairs, more than the {max_pairs} a '
                            'request may: thin the point set or coarsen the faces (max_normal_angle, '
                            'max_plane_distance)')
    pairs = [np.zeros((0, 2), dtype=int)]
    if len(small) > 1:
        found = forward.sparse_distance_matrix(reverse, ball, output_type='ndarray')
        found = found[found['i'] < found['j']]   # each pair is found both ways round (and no face with itself)
        pairs.append(small[np.stack([found['i'], found['j']], axis=1)])
    for face in np.flatnonzero(large):  # with every face but the large ones paired already
        others = np.flatnonzero(~large | (np.arange(len(faces)) > face))
        others = others[others != face]
        pairs.append(np.sort(np.stack([np.full(len(others), face), others], axis=1), axis=1))
    pairs = np.concatenate(pairs)
    pairs = pairs[np.lexsort((pairs[:, 1], pairs[:, 0]))]
    a, b = pairs[:, 0], pairs[:, 1]
    near = np.linalg.norm(centres[a] - centres[b], axis=1) <= params.max_width + radii[a] + radii[b] + 1e-9
    opposing = -_dot(normals[a], normals[b]) > math.cos(params.max_parallel_angle)
    return pairs[near & opposing]


def plan_grasps(points, normals, params=GraspParameters(), max_results=None, max_pairs=DEFAULT_MAX_PAIRS):
    """Faces and ranked affordances (best score plus centre term first, ties by face indices) of an oriented
    point set; PlanningError when its faces would form more than ``max_pairs`` candidate pairs."""
    start = time.perf_counter()
    faces = grow_faces(points, normals, params.face_parameters(), params.outline_radius)
    pairs = candidate_pairs(faces, params, max_pairs)
    centre = occupied_centroid(points, params.centre_cell) if len(pairs) else None
    affordances = evaluate_pairs(faces, pairs, params, centre)
    affordances.sort(key=lambda x: (-x.rank_key, x.face_a, x.face_b))
    if max_results is not None:
        affordances = affordances[:max_results]
    return GraspResult(faces=faces, affordances=affordances, compute_time=time.perf_counter() - start)
