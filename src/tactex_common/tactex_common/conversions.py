"""Conversions between numpy arrays and tactex / standard messages, shared by every node.

The oriented point set travels as ``sensor_msgs/PointCloud2`` with the fields
x, y, z, normal_x, normal_y, normal_z (float32), stamp (float64, sim time of the reading [s]) and
sensor_id (uint32, index of the sensor in the hand description: the sensor links, then the skins).
"""

import array

import numpy as np
from builtin_interfaces.msg import Time
from geometry_msgs.msg import Point, Vector3
from sensor_msgs.msg import PointCloud2, PointField

from tactex_interfaces.msg import RawContactArray, TactileContactArray

CLOUD_DTYPE = np.dtype([
    ('x', '<f4'), ('y', '<f4'), ('z', '<f4'),
    ('normal_x', '<f4'), ('normal_y', '<f4'), ('normal_z', '<f4'),
    ('stamp', '<f8'), ('sensor_id', '<u4'),
])
_POINT_FIELD_TYPES = {np.dtype('<f4'): PointField.FLOAT32, np.dtype('<f8'): PointField.FLOAT64,
                      np.dtype('<u4'): PointField.UINT32}
_NUMPY_TYPES = {PointField.FLOAT32: '<f4', PointField.FLOAT64: '<f8', PointField.UINT32: '<u4',
                PointField.INT32: '<i4', PointField.UINT16: '<u2', PointField.INT16: '<i2',
                PointField.UINT8: 'u1', PointField.INT8: 'i1'}


def time_from_ns(nanoseconds):
    """builtin_interfaces/Time from integer nanoseconds."""
    return Time(sec=int(nanoseconds // 1_000_000_000), nanosec=int(nanoseconds % 1_000_000_000))


def ns_from_time(stamp):
    """Integer nanoseconds of a builtin_interfaces/Time."""
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


def point(xyz):
    """geometry_msgs/Point from three numbers."""
    return Point(x=float(xyz[0]), y=float(xyz[1]), z=float(xyz[2]))


def vector3(xyz):
    """geometry_msgs/Vector3 from three numbers."""
    return Vector3(x=float(xyz[0]), y=float(xyz[1]), z=float(xyz[2]))


def xyz(msg):
    """numpy (3,) from a Point or Vector3."""
    return np.array([msg.x, msg.y, msg.z], dtype=float)


# The float64 arrays of RawContactArray and TactileContactArray and the numbers each holds per entry
RAW_CONTACT_FIELDS = {'sensor_position': 3, 'sensor_orientation': 4, 'position_on_sensor': 3,
                      'position_on_object': 3, 'normal_on_object': 3, 'normal_force': 1}
TACTILE_CONTACT_FIELDS = {'position': 3, 'normal': 3, 'force': 1}


def _float64_array(values):
    """array.array('d') of ``values``: the form a float64[] field takes without a per-element check."""
    packed = array.array('d')
    packed.frombytes(np.ascontiguousarray(values, dtype='<f8').tobytes())
    return packed


def raw_contacts_to_msg(contacts, header):
    """RawContactArray of contact columns: 'sensor_id' (n), 'sensor' (n names) and the n×k arrays (n for k = 1)
    of RAW_CONTACT_FIELDS."""
    arrays = {name: _float64_array(contacts[name]) for name in RAW_CONTACT_FIELDS}
    return RawContactArray(header=header, sensor_id=array.array('H', np.asarray(contacts['sensor_id'], dtype=int)),
                           sensor=list(contacts['sensor']), **arrays)


def _entry_arrays(msg, topic, widths, per_entry=('sensor',)):
    """{name: n×k array} of the float64 arrays ``widths`` (name: k) of a message of n = len(sensor_id) entries.

    Raises ValueError naming the first array (of those and of ``per_entry``) whose length does not fit.
    """
    count = len(msg.sensor_id)
    for name in per_entry:
        if len(getattr(msg, name)) != count:
            raise ValueError(f'{topic} {name} holds {len(getattr(msg, name))} entries for {count} sensor ids')
    arrays = {}
    for name, width in widths.items():
        values = np.frombuffer(getattr(msg, name), dtype=float)
        if len(values) != width * count:
            raise ValueError(f'{topic} {name} holds {len(values)} numbers, not {width} for each of '
                             f'{count} sensor ids')
        arrays[name] = values.reshape(count, width)
    return arrays


def raw_contacts_from_msg(msg):
    """(sensor ids (n,), {name: n×k array} of RAW_CONTACT_FIELDS) of a RawContactArray.

    Raises ValueError naming the first array whose length does not fit the number of sensor ids.
    """
    return np.array(msg.sensor_id, dtype=int), _entry_arrays(msg, 'raw_contacts', RAW_CONTACT_FIELDS)


def tactile_contacts_to_msg(names, readings, header):
    """TactileContactArray of sensor readings (sensor_id, in_contact, position, normal, force); ``names`` maps
    a sensor id to its name."""
    return TactileContactArray(
        header=header, sensor=[names[r.sensor_id] for r in readings],
        sensor_id=array.array('H', [r.sensor_id for r in readings]), in_contact=[bool(r.in_contact) for r in readings],
        position=_float64_array([r.position for r in readings]), normal=_float64_array([r.normal for r in readings]),
        force=_float64_array([r.force for r in readings]))


def tactile_contacts_from_msg(msg):
    """(sensor names, in_contact (n,) bool, {name: n×k array} of TACTILE_CONTACT_FIELDS) of a TactileContactArray.

    Raises ValueError naming the first array whose length does not fit the number of sensor ids.
    """
    arrays = _entry_arrays(msg, 'contacts', TACTILE_CONTACT_FIELDS, per_entry=('sensor', 'in_contact'))
    return list(msg.sensor), np.array(msg.in_contact, dtype=bool), arrays


def structured_cloud(data, header):
    """PointCloud2 of a numpy structured array (one point per element; fields float32, float64 or uint32)."""
    fields = [PointField(name=name, offset=data.dtype.fields[name][1],
                         datatype=_POINT_FIELD_TYPES[data.dtype.fields[name][0]], count=1) for name in data.dtype.names]
    return PointCloud2(header=header, height=1, width=len(data), fields=fields, is_bigendian=False,
                       point_step=data.dtype.itemsize, row_step=data.dtype.itemsize * len(data),
                       data=data.tobytes(), is_dense=True)


def cloud_to_msg(points, normals, stamps, sensor_ids, header):
    """Pack an oriented point set (N×3 points and normals, N stamps [s], N sensor ids) into a PointCloud2."""
    count = len(points)
    data = np.zeros(count, dtype=CLOUD_DTYPE)
    if count:
        data['x'], data['y'], data['z'] = np.asarray(points, dtype=float).T
        data['normal_x'], data['normal_y'], data['normal_z'] = np.asarray(normals, dtype=float).T
        data['stamp'] = stamps
        data['sensor_id'] = sensor_ids
    return structured_cloud(data, header)


def cloud_from_msg(msg):
    """Unpack a PointCloud2 with at least x, y, z, normal_x, normal_y, normal_z.

    Returns (points N×3, normals N×3, stamps N, sensor_ids N); stamps and sensor ids are zero when the
    cloud lacks them. Raises ValueError for a cloud that is malformed or lacks the oriented fields.
    """
    if msg.is_bigendian:
        raise ValueError('big-endian point clouds are not supported')
    count = int(msg.width) * int(msg.height)
    if count * msg.point_step > len(msg.data) or (count and msg.point_step == 0):
        raise ValueError(f'point cloud data holds {len(msg.data)} bytes, fewer than {count} points '
                         f'of {msg.point_step} bytes')
    fields = {}
    for field in msg.fields:
        if field.datatype not in _NUMPY_TYPES or field.count != 1:
            continue
        fields[field.name] = (np.dtype(_NUMPY_TYPES[field.datatype]), field.offset)
    missing = [name for name in ('x', 'y', 'z', 'normal_x', 'normal_y', 'normal_z') if name not in fields]
    if missing:
        raise ValueError(f'point cloud lacks the fields {", ".join(missing)}')
    for name, (dtype, offset) in fields.items():
        if offset + dtype.itemsize > msg.point_step:
            raise ValueError(f"point cloud field '{name}' lies outside the point step")
    layout = np.dtype({'names': list(fields), 'formats': [f[0] for f in fields.values()],
                       'offsets': [f[1] for f in fields.values()], 'itemsize': msg.point_step})
    raw = np.frombuffer(bytes(msg.data[:count * msg.point_step]), dtype=layout, count=count)
    points = np.stack([raw['x'], raw['y'], raw['z']], axis=1).astype(float)
    normals = np.stack([raw['normal_x'], raw['normal_y'], raw['normal_z']], axis=1).astype(float)
    stamps = raw['stamp'].astype(float) if 'stamp' in fields else np.zeros(count)
    sensor_ids = raw['sensor_id'].astype(int) if 'sensor_id' in fields else np.zeros(count, dtype=int)
    return points, normals, stamps, sensor_ids
