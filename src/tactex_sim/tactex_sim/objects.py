"""Object library: built-in and file-based objects the hand explores.

An object spec is resolved to a mesh file PyBullet can load plus the uniform scale
and the world pose to load it with. The ground-truth world mesh is available for
evaluation only; the exploration itself must never read it.
"""

import hashlib
import math
import os
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pybullet_data
import trimesh
from scipy.spatial.transform import Rotation
from shapely.geometry import box as rectangle
from shapely.geometry.polygon import orient
from trimesh.transformations import rotation_matrix, translation_matrix

BUILTIN_OBJECTS = ('receiver', 'box', 'cylinder', 'sphere', 'duck')
MESH_SUFFIXES = ('.obj', '.stl')
DEFAULT_CENTER = (0.0, 0.0, 0.25)
IDENTITY_QUATERNION = (0.0, 0.0, 0.0, 1.0)

# pybullet_data's duck is modelled Y-up at about 1.65 units long: +90 deg about X
# stands it upright on Z, and the default size makes it hand-sized.
DUCK_ORIENTATION = (math.sqrt(0.5), 0.0, 0.0, math.sqrt(0.5))
DUCK_DEFAULT_SIZE = 0.10

# Part of the cache file names: bump it whenever a generator's output changes, so
# stale cached meshes are never reused.
GENERATOR_VERSION = 1


class ObjectError(ValueError):
    """An object spec, size or mesh file that cannot be used; the message names it."""


@dataclass(frozen=True)
class SceneObject:
    """A fixed object: the mesh file PyBullet loads, its scale and its world pose.

    `extents` are the world axis-aligned bounding-box extents [m] of the scaled,
    placed mesh.
    """

    name: str
    mesh_path: str
    scale: float
    position: tuple[float, float, float]
    orientation: tuple[float, float, float, float]
    extents: tuple[float, float, float]

    def world_mesh(self) -> trimesh.Trimesh:
        """Return the ground-truth mesh in world coordinates (for evaluation only)."""
        mesh = _load_mesh(self.mesh_path)
        mesh.apply_scale(self.scale)
        mesh.apply_transform(pose_matrix(self.position, self.orientation))
        return mesh

    def bounding_box(self) -> tuple[tuple[float, ...], tuple[float, ...], tuple[float, ...]]:
        """Return (center, quaternion xyzw, extents) of the world axis-aligned bounding box."""
        lower, upper = self.world_mesh().bounds
        return (tuple((lower + upper) / 2.0), IDENTITY_QUATERNION, tuple(upper - lower))


def resolve_object(
    spec: str,
    size: float | None = None,
    center=DEFAULT_CENTER,
    cache_dir: str | None = None,
) -> SceneObject:
    """Resolve a built-in name or an .obj/.stl path to a placed SceneObject.

    `size` [m] rescales the object so its largest world extent equals `size`; None
    keeps the natural size of the file (the duck defaults to DUCK_DEFAULT_SIZE).
    The world bounding-box centre of the object is placed at `center`. Built-ins are
    generated into `cache_dir` (default: default_cache_dir()) on first use; STL files
    are converted to OBJ there because PyBullet cannot read ASCII STL.
    Raises ObjectError naming the offending input.
    """
    size = _checked_size(size)
    center = _checked_center(center)
    cache = Path(os.path.abspath(cache_dir)) if cache_dir is not None else default_cache_dir()
    if spec in BUILTIN_OBJECTS:
        name = spec
        mesh_path = _builtin_mesh_file(spec, cache)
        orientation = DUCK_ORIENTATION if spec == 'duck' else IDENTITY_QUATERNION
        if size is None and spec == 'duck':
            size = DUCK_DEFAULT_SIZE
    else:
        name = Path(spec).stem
        mesh_path = _user_mesh_file(spec, cache)
        orientation = IDENTITY_QUATERNION

    mesh = _load_mesh(mesh_path, label=spec)
    rotated = mesh.vertices @ Rotation.from_quat(orientation).as_matrix().T
    lower, upper = rotated.min(axis=0), rotated.max(axis=0)
    natural_extent = float((upper - lower).max())
    if natural_extent <= 0.0:
        raise ObjectError(f'object mesh is degenerate (zero extent): {spec}')
    scale = 1.0 if size is None else size / natural_extent
    position = np.asarray(center) - scale * (lower + upper) / 2.0
    return SceneObject(
        name=name,
        mesh_path=mesh_path,
        scale=scale,
        position=tuple(float(v) for v in position),
        orientation=orientation,
        extents=tuple(float(v) for v in scale * (upper - lower)),
    )


def default_cache_dir() -> Path:
    """Return $XDG_CACHE_HOME/tactex/objects, or ~/.cache/tactex/objects without XDG_CACHE_HOME."""
    base = os.environ.get('XDG_CACHE_HOME') or os.path.join(os.path.expanduser('~'), '.cache')
    return Path(base) / 'tactex' / 'objects'


def _load_mesh(path: str, label: str | None = None) -> trimesh.Trimesh:
    """Load the triangles of a mesh file in file units; errors name `label` (default: path)."""
    label = path if label is None else label
    try:
        loaded = trimesh.load(path, force='mesh')
    except Exception as error:  # trimesh parsers raise arbitrary types on malformed files
        detail = str(error).splitlines()[0] if str(error) else type(error).__name__
        raise ObjectError(f'cannot read object mesh {label}: {detail}') from error
    if len(loaded.faces) == 0:
        raise ObjectError(f'object mesh has no triangles: {label}')
    # Geometry only: dropping UVs and normals merges the vertices split along texture
    # seams (the duck), which makes closed models watertight.
    return trimesh.Trimesh(vertices=loaded.vertices, faces=loaded.faces)


def _checked_size(size):
    if size is None:
        return None
    try:
        value = float(size)
    except (TypeError, ValueError):
        value = math.nan
    if not math.isfinite(value) or value <= 0.0:
        raise ObjectError(f'object size must be a finite positive number of metres: {size!r}')
    return value


def _checked_center(center):
    try:
        value = np.asarray(center, dtype=float).reshape(3)
    except (TypeError, ValueError):
        value = np.full(3, math.nan)
    if not np.all(np.isfinite(value)):
        raise ObjectError(f'object center must be three finite numbers: {center!r}')
    return tuple(float(v) for v in value)


def _user_mesh_file(spec: str, cache: Path) -> str:
    path = os.path.abspath(os.path.expanduser(spec))
    suffix = Path(path).suffix.lower()
    if suffix not in MESH_SUFFIXES:
        raise ObjectError(
            f'unknown object (neither a built-in {", ".join(BUILTIN_OBJECTS)} '
            f'nor an .obj/.stl file): {spec}'
        )
    if not os.path.isfile(path):
        raise ObjectError(f'object file not found: {spec}')
    if suffix == '.obj':
        return path
    return _converted_stl_file(path, spec, cache)


def _converted_stl_file(path: str, spec: str, cache: Path) -> str:
    # Named by content so an edited STL never reuses a stale conversion.
    with open(path, 'rb') as stl:
        digest = hashlib.sha256(stl.read()).hexdigest()[:16]
    target = cache / 'converted' / f'{Path(path).stem}-{digest}.obj'
    if not target.is_file():
        _write_atomically(target, _obj_text(_load_mesh(path, label=spec)))
    return str(target)


def _builtin_mesh_file(name: str, cache: Path) -> str:
    if name == 'duck':
        return os.path.join(pybullet_data.getDataPath(), 'duck.obj')
    target = cache / f'{name}-v{GENERATOR_VERSION}.obj'
    if not target.is_file():
        _write_atomically(target, _obj_text(_BUILTIN_GENERATORS[name]()))
    return str(target)


def _obj_text(mesh: trimesh.Trimesh) -> str:
    # Positions and faces only, fixed precision: the bytes depend on the geometry alone.
    return trimesh.exchange.obj.export_obj(
        mesh,
        include_normals=False,
        include_color=False,
        include_texture=False,
        digits=8,
        header='tactex object',
    )


def _write_atomically(target: Path, text: str) -> None:
    # Several processes (simulator, evaluation) may resolve the same object at once.
    target.parent.mkdir(parents=True, exist_ok=True)
    descriptor, temporary = tempfile.mkstemp(dir=target.parent, suffix='.tmp')
    try:
        with os.fdopen(descriptor, 'w') as stream:
            stream.write(text)
        os.replace(temporary, target)
    except BaseException:
        os.unlink(temporary)
        raise


def pose_matrix(position, orientation) -> np.ndarray:
    """The 4x4 world transform of a position and an x y z w quaternion (PyBullet's order)."""
    matrix = np.eye(4)
    matrix[:3, :3] = Rotation.from_quat(orientation).as_matrix()
    matrix[:3, 3] = position
    return matrix


def _receiver_mesh() -> trimesh.Trimesh:
    """Old-style telephone handset, about 20 x 5.5 x 6 cm, centred at the origin.

    A curved handle of rounded-rectangle section (3 cm wide along Y, 2 cm thick) is
    swept along an arc in the XZ plane that bows towards +Z. At both ends a cup
    (a truncated cone widening to 5.5 cm, 2.5 cm tall, with a shallow recess) hangs
    on the concave side, its axis along the arc radius, so both openings face -Z.
    """
    arc_radius = 0.24
    half_width, half_thickness, corner_radius = 0.015, 0.010, 0.006
    cup_angle = math.radians(20.0)
    # The handle runs 1.5 cm past each cup axis so it covers the cup backs.
    handle_angle = cup_angle + 0.015 / arc_radius

    section = rectangle(
        arc_radius - half_thickness + corner_radius,
        -half_width + corner_radius,
        arc_radius + half_thickness - corner_radius,
        half_width - corner_radius,
    ).buffer(corner_radius, quad_segs=4)
    # trimesh.creation.revolve sweeps about Z starting at +X; turn the sweep so it
    # is symmetric about +Y, then map Y to Z (the sweep axis becomes Y).
    handle = trimesh.creation.revolve(
        np.asarray(orient(section, sign=1.0).exterior.coords),
        angle=2.0 * handle_angle,
        cap=True,
        sections=24,
        transform=rotation_matrix(math.pi / 2.0, [1.0, 0.0, 0.0])
        @ rotation_matrix(math.pi / 2.0 - handle_angle, [0.0, 0.0, 1.0]),
    )

    cup_height, back_radius, rim_radius = 0.025, 0.020, 0.0275
    recess_radius, recess_depth = 0.020, 0.006
    # Counter-clockwise (radius, height) profile: back at height 0, opening on top.
    cup_profile = [
        (0.0, 0.0),
        (back_radius, 0.0),
        (rim_radius, cup_height),
        (recess_radius, cup_height),
        (recess_radius, cup_height - recess_depth),
        (0.0, cup_height - recess_depth),
    ]
    # Cup backs sink 5 mm into the handle so the union is one body.
    back_distance = arc_radius - 0.005
    cups = [
        trimesh.creation.revolve(
            cup_profile,
            sections=48,
            transform=translation_matrix(
                back_distance * np.array([math.sin(angle), 0.0, math.cos(angle)])
            )
            @ rotation_matrix(angle + math.pi, [0.0, 1.0, 0.0]),
        )
        for angle in (-cup_angle, cup_angle)
    ]

    receiver = trimesh.boolean.union([handle, *cups], engine='manifold')
    receiver.apply_translation(-receiver.bounds.mean(axis=0))
    return receiver


_BUILTIN_GENERATORS = {
    'receiver': _receiver_mesh,
    'box': lambda: trimesh.creation.box(extents=(0.10, 0.07, 0.05)),
    'cylinder': lambda: trimesh.creation.cylinder(radius=0.035, height=0.10, sections=64),
    'sphere': lambda: trimesh.creation.icosphere(subdivisions=3, radius=0.04),
}
