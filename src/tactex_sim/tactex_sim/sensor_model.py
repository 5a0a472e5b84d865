"""Tactile sensor model and the oriented point set (pure: numpy and the URDF text only).

Each sensor link of the hand description is either a fingertip sphere (collision ``<sphere>``, centred
at the link origin) or a flat pad (collision ``<box>``, outward normal along the link's +z axis); after them
come the tactile skins (``<tactile_skin link=.../>``): the surface of a phalanx (its collision cylinder and the
sphere that rounds its joint: a capsule about the cylinder's axis) or of the palm (its box). As in the paper,
the object's outward surface normal is *estimated from the sensor*, not measured: the object touches the
sensor face to face, so its normal is the sensor's surface normal reversed: for a sphere the direction from
the sensed contact location to the sphere centre, for a pad the pad's inward axis (−z), for a phalanx skin
the direction to the nearest point of the capsule's axis segment, for the palm skin the inward normal of the
box face nearest the contact.
``normal_source='true'`` switches to the simulator's contact normal, for ablation.
"""

from dataclasses import dataclass
import math
import xml.etree.ElementTree as ElementTree

import numpy as np

SKIN_KINDS = ('capsule', 'box')


@dataclass(frozen=True)
class SensorGeometry:
    """One tactile sensor: link name and kind ('sphere', 'pad'; skins 'capsule', 'box'), in the link frame.

    ``radius``: of a sphere. ``centre``: a capsule's axis-segment start or a box's centre; ``extent``: the
    segment's end, or the box's half sizes.
    """

    name: str
    kind: str
    radius: float = 0.0
    centre: tuple = (0.0, 0.0, 0.0)
    extent: tuple = (0.0, 0.0, 0.0)

    @property
    def skin(self):
        """Whether this is a tactile skin on a link's own surface (not a sensor link)."""
        return self.kind in SKIN_KINDS


def _floats(values):
    """A tuple of floats from a URDF attribute's text or from an array."""
    return tuple(float(v) for v in (values.split() if isinstance(values, str) else values))


def _skin_geometry(link, name):
    """A skin's geometry from its link's collision: a cylinder (z axis) is a capsule, a box is a box."""
    for collision in link.findall('collision'):
        origin = collision.find('origin')
        xyz = np.array(_floats(origin.get('xyz', '0 0 0')) if origin is not None else (0.0, 0.0, 0.0))
        if origin is not None and any(_floats(origin.get('rpy', '0 0 0'))):
            continue  # only axis-aligned shapes are understood
        cylinder, box = collision.find('geometry/cylinder'), collision.find('geometry/box')
        if cylinder is not None:
            half = np.array([0.0, 0.0, float(cylinder.get('length')) / 2.0])
            return SensorGeometry(name, 'capsule', float(cylinder.get('radius')), _floats(xyz + half),
                                  _floats(xyz - half))
        if box is not None:
            return SensorGeometry(name, 'box', 0.0, _floats(xyz), _floats(np.array(_floats(box.get('size'))) / 2.0))
    raise ValueError(f"tactile skin link '{name}' has no axis-aligned cylinder or box collision")


def sensors_from_urdf(urdf_text):
    """Sensor links (names ending in ``_sensor``) in document order, then the tactile skins in document order;
    the index is the sensor id."""
    root = ElementTree.fromstring(urdf_text)
    sensors = []
    links = {link.get('name', ''): link for link in root.iter('link')}
    for name, link in links.items():
        if not name.endswith('_sensor'):
            continue
        sphere = link.find('collision/geometry/sphere')
        if sphere is not None:
            sensors.append(SensorGeometry(name, 'sphere', float(sphere.get('radius'))))
        elif link.find('collision/geometry/box') is not None:
            sensors.append(SensorGeometry(name, 'pad'))
        else:
            raise ValueError(f"sensor link '{name}' has neither a sphere nor a box collision")
    if not sensors:
        raise ValueError('the hand description has no *_sensor links')
    for skin in root.findall('tactile_skin'):
        name = skin.get('link', '')
        if name not in links:
            raise ValueError(f"tactile skin on unknown link '{name}'")
        sensors.append(_skin_geometry(links[name], name))
    return sensors


def rotation_matrix(quaternion_xyzw):
    """Rotation matrix of a quaternion (x, y, z, w), normalised first.

    Written out (not scipy's Rotation, the same figures to the last bit): building a Rotation object per
    skin reading took a third of the tactile node's CPU time.
    """
    x, y, z, w = (float(v) for v in quaternion_xyzw)
    norm = math.sqrt(x * x + y * y + z * z + w * w)
    x, y, z, w = x / norm, y / norm, z / norm, w / norm
    xx, yy, zz, ww = x * x, y * y, z * z, w * w
    xy, zw, xz, yw, yz, xw = x * y, z * w, x * z, y * w, y * z, x * w
    return np.array([[xx - yy - zz + ww, 2 * (xy - zw), 2 * (xz + yw)],
                     [2 * (xy + zw), -xx + yy - zz + ww, 2 * (yz - xw)],
                     [2 * (xz - yw), 2 * (yz + xw), -xx - yy + zz + ww]])


def _skin_normal(sensor, location, link_position, link_orientation):
    """The object's outward normal estimated from a skin's shape at ``location`` (world frame, unit)."""
    rotation = rotation_matrix(link_orientation)
    # A contiguous inverse, as scipy's: numpy's product with a transposed view rounds differently.
    local = rotation.T.copy() @ (location - np.asarray(link_position, dtype=float))
    if sensor.kind == 'capsule':
        start, end = np.asarray(sensor.centre), np.asarray(sensor.extent)
        axis = end - start
        nearest = start + np.clip((local - start) @ axis / (axis @ axis), 0.0, 1.0) * axis
        inward = nearest - local
    else:
        offset = local - np.asarray(sensor.centre)
        face = int(np.argmax(np.abs(offset) / np.asarray(sensor.extent)))
        inward = np.zeros(3)
        inward[face] = -1.0 if offset[face] >= 0.0 else 1.0
    return rotation @ inward


@dataclass(frozen=True)
class SensorReading:
    """What one sensor reports in one step (positions and normals in the world frame)."""

    sensor_id: int
    in_contact: bool
    position: np.ndarray
    normal: np.ndarray
    force: float


def rotation_z_axis(quaternion_xyzw):
    """Third column of the rotation matrix of a unit quaternion (x, y, z, w): the frame's z axis."""
    x, y, z, w = quaternion_xyzw
    return np.array([2 * (x * z + w * y), 2 * (y * z - w * x), 1 - 2 * (x * x + y * y)])


_ORIGIN = np.zeros(3)
_ORIGIN.flags.writeable = False  # shared by the readings of every sensor out of contact


def read_sensors(sensors, contacts, force_threshold, position_noise, rng, normal_source='sensor'):
    """Apply the sensor model to one step's raw contacts.

    ``contacts`` holds the contact points as columns (the RawContactArray's): 'sensor_id' (n ints),
    'sensor_position' (n×3), 'sensor_orientation' (n×4, xyzw), 'position_on_sensor' (n×3), 'normal_on_object'
    (n×3) and 'normal_force' (n); points of unknown sensor ids are ignored. Returns one SensorReading per sensor
    in sensor-id order. A sensor is in contact when its summed normal force reaches ``force_threshold``; its
    location is the force-weighted mean of its contact points (a skin's: its strongest contact point, since a
    skin is large enough to touch in separate places, whose mean would lie inside the hand) plus isotropic
    Gaussian noise of standard deviation ``position_noise`` [m].

    Only the touched sensors are visited, each with its points' rows in arrival order (a stable sort), so the
    sums and means are those of per-sensor lists, bit for bit.
    """
    sensor_ids = np.asarray(contacts['sensor_id'], dtype=int).reshape(-1)
    all_forces = np.asarray(contacts['normal_force'], dtype=float).reshape(-1)
    on_sensor, true_normals, sensor_positions, orientations = (
        np.asarray(contacts[name], dtype=float) for name in ('position_on_sensor', 'normal_on_object',
                                                              'sensor_position', 'sensor_orientation'))
    known = np.flatnonzero((sensor_ids >= 0) & (sensor_ids < len(sensors)))
    rows_by_sensor = known[np.argsort(sensor_ids[known], kind='stable')]
    touched, starts = np.unique(sensor_ids[rows_by_sensor], return_index=True)
    readings = [SensorReading(sensor_id, False, _ORIGIN, _ORIGIN, 0.0) for sensor_id in range(len(sensors))]
    for sensor_id, start, end in zip(touched.tolist(), starts.tolist(), starts[1:].tolist() + [len(rows_by_sensor)]):
        sensor, rows = sensors[sensor_id], rows_by_sensor[start:end]
        forces = all_forces[rows]
        total = float(forces.sum())
        if total < force_threshold or total <= 0.0:
            readings[sensor_id] = SensorReading(sensor_id, False, _ORIGIN, _ORIGIN, total)
            continue
        weights = forces / total
        if sensor.skin:
            weights = (np.arange(len(rows)) == int(np.argmax(forces))).astype(float)
        location = weights @ on_sensor[rows]
        first = rows[0]
        orientation = orientations[first]
        if normal_source == 'true':
            normal = weights @ true_normals[rows]
        elif sensor.kind == 'sphere':
            normal = sensor_positions[first] - location
        elif sensor.skin:
            normal = _skin_normal(sensor, location, sensor_positions[first], orientation)
        else:
            normal = -rotation_z_axis(orientation)
        norm = np.linalg.norm(normal)
        # A sensed location at a sphere's centre or on a skin's axis: the sensor's own axis, of the normalised
        # orientation (the input check passes quaternions up to UNIT_TOLERANCE off unit length).
        normal = normal / norm if norm > 1e-12 else -rotation_matrix(orientation)[:, 2]
        location = location + rng.normal(0.0, position_noise, 3) if position_noise > 0 else location
        readings[sensor_id] = SensorReading(sensor_id, True, location, normal, total)
    return readings


POINT_FILTERS = ('min_distance', 'voxel')

# Offsets of a hash cell's 27 neighbourhood: a point closer than one cell edge lies in one of them.
_NEIGHBOUR_CELLS = [(x, y, z) for x in (-1, 0, 1) for y in (-1, 0, 1) for z in (-1, 0, 1)]


class OrientedPointSet:
    """Accumulated contacts, de-duplicated in arrival order; the first reading of a place is kept.

    ``min_distance`` (default) keeps a reading when no kept point lies closer than ``spacing``: kept points are
    at least that far apart, and their nearest-neighbour distances vary only as far as the exploration leaves
    gaps (a Poisson-disk-like set). ``voxel`` keeps the first reading per voxel of edge ``spacing``: two points
    of neighbouring voxels can be arbitrarily close, so the set's density varies by the grid alone (receiver,
    180 s, seeds 1-3, from the same readings: median coefficient of variation of the nearest-neighbour
    distances 0.52 with 3 mm voxels, 0.26 with a 2 mm minimum distance; coverage@5mm 0.749 and 0.748).
    Keeping the first (not an average) makes the set independent of how long a finger rests in one place
    and keeps runs bit-for-bit reproducible.
    """

    def __init__(self, spacing, method='min_distance'):
        if not spacing > 0:
            raise ValueError(f'point spacing must be > 0, got {spacing}')
        if method not in POINT_FILTERS:
            raise ValueError(f"point filter must be one of {', '.join(POINT_FILTERS)}, got '{method}'")
        self.spacing = float(spacing)
        self.method = method
        self._cells = {}   # hash cell (edge: spacing) -> (x, y, z) of the kept points in it
        self._points, self._normals, self._stamps, self._sensor_ids = [], [], [], []

    def __len__(self):
        return len(self._points)

    def add(self, position, normal, stamp, sensor_id):
        """Add one reading; return True when it was kept."""
        position = np.asarray(position, dtype=float)
        x, y, z = position.tolist()  # plain floats: a numpy operation per kept neighbour cost more than the test
        cell = (math.floor(x / self.spacing), math.floor(y / self.spacing), math.floor(z / self.spacing))
        if self.method == 'voxel':
            if cell in self._cells:
                return False
        else:
            limit = self.spacing ** 2
            for dx, dy, dz in _NEIGHBOUR_CELLS:
                for kx, ky, kz in self._cells.get((cell[0] + dx, cell[1] + dy, cell[2] + dz), ()):
                    if (kx - x) * (kx - x) + (ky - y) * (ky - y) + (kz - z) * (kz - z) < limit:
                        return False
        self._cells.setdefault(cell, []).append((x, y, z))
        self._points.append(position)
        self._normals.append(np.asarray(normal, dtype=float))
        self._stamps.append(float(stamp))
        self._sensor_ids.append(int(sensor_id))
        return True

    def arrays(self):
        """(points N×3, normals N×3, stamps N, sensor_ids N) as numpy arrays."""
        count = len(self._points)
        return (np.array(self._points).reshape(count, 3), np.array(self._normals).reshape(count, 3),
                np.array(self._stamps), np.array(self._sensor_ids, dtype=int))
