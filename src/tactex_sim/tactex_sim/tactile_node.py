"""ROS 2 shell of the tactile sensor model: raw_contacts -> contacts (per step) and contact_cloud (accumulated)."""

from pathlib import Path

import numpy as np
from rclpy.node import Node
from sensor_msgs.msg import PointCloud2
from std_msgs.msg import Header

from tactex_common.bounds import MAX_COORDINATE, UNIT_TOLERANCE
from tactex_common.conversions import cloud_to_msg, ns_from_time, raw_contacts_from_msg, tactile_contacts_to_msg
from tactex_common.node_main import run_node
from tactex_common.parameters import declare
from tactex_common.qos import LOCKSTEP
from tactex_interfaces.msg import ExplorationStatus, RawContactArray, TactileContactArray
from tactex_sim.sensor_model import POINT_FILTERS, OrientedPointSet, read_sensors, sensors_from_urdf

# The raw contacts' positions: one beyond MAX_COORDINATE is no contact of the hand.
POSITION_FIELDS = ('sensor_position', 'position_on_sensor', 'position_on_object')
# A normal force beyond this [N] is no contact of the hand either (its motors hold a few newtons); negative ones
# are none at all. Both would skew the force-weighted contact location.
MAX_FORCE = 1e4


class TactileNode(Node):
    """Turns simulator contacts into sensor readings and the de-duplicated oriented point set."""

    def __init__(self):
        super().__init__('tactile', start_parameter_services=False)
        urdf_path = declare(self, 'urdf_path', '', 'Hand URDF file; its *_sensor links define the sensors.')
        self._force_threshold = declare(self, 'force_threshold', 0.05, 'Minimum sensed normal force [N].',
                                        minimum=0.0, maximum=100.0)
        self._position_noise = declare(self, 'position_noise', 0.0005,
                                       'Std. dev. of the contact location noise [m].', minimum=0.0, maximum=0.05)
        self._normal_source = declare(self, 'normal_source', 'sensor',
                                      "'sensor': normal estimated from the sensor geometry (paper); "
                                      "'true': simulator normals, for ablation.")
        point_spacing = declare(self, 'point_spacing', 0.002,
                                'The point set keeps readings at least this far apart (point_filter '
                                "'min_distance') or the first per voxel of this edge ('voxel') [m].",
                                minimum=1e-5, maximum=0.1)
        point_filter = declare(self, 'point_filter', 'min_distance',
                               f"De-duplication of the point set: {', '.join(POINT_FILTERS)}.")
        self._seed = declare(self, 'seed', 0, 'Seed of the sensor noise (combined with the step time).',
                             minimum=0, maximum=2**31 - 1)
        self._cloud_period_ns = round(1e9 * declare(self, 'cloud_publish_period', 0.5,
                                                     'Sim time between contact_cloud messages [s].',
                                                     minimum=0.0, maximum=3600.0))
        self._max_step_ns = round(1e9 * declare(self, 'max_step', 5.0, 'A raw_contacts stamped more than this '
                                                'sim time after the last step answered is off the lockstep and '
                                                'dropped; above the sim\'s control period (40 ms, at most 2 s) [s].',
                                                minimum=0.04, maximum=3600.0))
        self._frame_id = declare(self, 'world_frame', 'world', 'Frame id of world-frame data.')
        if self._normal_source not in ('sensor', 'true'):
            raise ValueError(f"parameter 'normal_source' must be 'sensor' or 'true', got '{self._normal_source}'")
        if not urdf_path:
            raise ValueError("parameter 'urdf_path' is empty")
        self._sensors = sensors_from_urdf(Path(urdf_path).read_text())
        self._sensor_names = [sensor.name for sensor in self._sensors]
        if point_filter not in POINT_FILTERS:
            raise ValueError(f"parameter 'point_filter' must be one of {', '.join(POINT_FILTERS)}, "
                             f"got '{point_filter}'")
        self._points = OrientedPointSet(point_spacing, point_filter)
        self._last_stamp = None
        self._last_cloud_ns = None
        self._cloud_pub = self.create_publisher(PointCloud2, 'contact_cloud', LOCKSTEP)
        self._contacts_pub = self.create_publisher(TactileContactArray, 'contacts', LOCKSTEP)
        self.create_subscription(RawContactArray, 'raw_contacts', self._on_raw_contacts, LOCKSTEP)
        self.create_subscription(ExplorationStatus, 'exploration_status', self._on_status, LOCKSTEP)
        skins = sum(sensor.skin for sensor in self._sensors)
        self.get_logger().info(f'{len(self._sensors) - skins} tactile sensor links and {skins} skins, normals from '
                               f'{self._normal_source}')

    def _on_raw_contacts(self, msg):
        stamp_ns = ns_from_time(msg.header.stamp)
        last_ns = None if self._last_stamp is None else ns_from_time(self._last_stamp)
        if last_ns is not None and stamp_ns <= last_ns:
            return  # a repeated or stale step (e.g. transient-local history after a restart)
        if stamp_ns < 0 or (last_ns is not None and stamp_ns - last_ns > self._max_step_ns):
            # answered, it would become the last step and every real one after it stale: the loop would stall
            self.get_logger().warn(f'dropping raw_contacts stamped {stamp_ns * 1e-9:.3f} s: before the start of sim '
                                   'time or further ahead of the last step than max_step', throttle_duration_sec=2.0)
            return
        try:
            sensor_ids, arrays = raw_contacts_from_msg(msg)
        except ValueError as error:  # the step is still answered, as one without contacts
            self.get_logger().warn(f'dropping the contacts of a malformed raw_contacts: {error}',
                                   throttle_duration_sec=2.0)
            sensor_ids, arrays = raw_contacts_from_msg(RawContactArray())
        valid = (np.all(np.isfinite(np.hstack(list(arrays.values()))), axis=1) & (sensor_ids < len(self._sensors))
                 & (np.abs(np.linalg.norm(arrays['sensor_orientation'], axis=1) - 1.0) < UNIT_TOLERANCE)
                 & np.all(np.abs(np.hstack([arrays[name] for name in POSITION_FIELDS])) < MAX_COORDINATE, axis=1)
                 & (arrays['normal_force'][:, 0] >= 0.0) & (arrays['normal_force'][:, 0] <= MAX_FORCE))
        for sensor_id in sensor_ids[~valid]:
            self.get_logger().warn(f'dropping a malformed raw contact of sensor {sensor_id}', throttle_duration_sec=2.0)
        contacts = {name: values[valid] for name, values in arrays.items()}
        contacts['sensor_id'] = sensor_ids[valid]
        rng = np.random.default_rng([self._seed, stamp_ns])
        readings = read_sensors(self._sensors, contacts, self._force_threshold, self._position_noise, rng,
                                self._normal_source)
        self._contacts_pub.publish(tactile_contacts_to_msg(  # first: the field waits for it, the point set does not
            self._sensor_names, readings, Header(stamp=msg.header.stamp, frame_id=self._frame_id)))
        stamp_s = stamp_ns / 1e9
        for r in readings:
            if r.in_contact:
                self._points.add(r.position, r.normal, stamp_s, r.sensor_id)
        self._last_stamp = msg.header.stamp
        if self._last_cloud_ns is None or stamp_ns - self._last_cloud_ns >= self._cloud_period_ns:
            self._publish_cloud()

    def _on_status(self, msg):
        if msg.state == ExplorationStatus.FINISHED and self._last_stamp is not None:
            self._publish_cloud()

    def _publish_cloud(self):
        points, normals, stamps, sensor_ids = self._points.arrays()
        self._cloud_pub.publish(cloud_to_msg(points, normals, stamps, sensor_ids,
                                             Header(stamp=self._last_stamp, frame_id=self._frame_id)))
        self._last_cloud_ns = ns_from_time(self._last_stamp)


def main(args=None):
    """Run the tactile node."""
    run_node(TactileNode, args)


if __name__ == '__main__':
    main()
