"""ROS 2 shell of the VMC controller: joint_states -> rcp_states (FK), rcp_targets -> joint_commands."""

import numpy as np
from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_msgs.msg import Header

from tactex_common.bounds import MAX_SPEED
from tactex_common.conversions import ns_from_time, point, vector3, xyz
from tactex_common.node_main import run_node
from tactex_common.parameters import declare
from tactex_common.qos import LOCKSTEP
from tactex_interfaces.msg import RcpState, RcpStateArray, RcpTargetArray
from tactex_vmc.kinematics import HandKinematics
from tactex_vmc.vmc import (VmcConfig, homing_velocities, joint_velocities, viewpoint_configuration,
                            viewpoint_overrides)


class VmcNode(Node):
    """Forward kinematics of the RCPs and the Jacobian-transpose joint controller."""

    def __init__(self):
        super().__init__('vmc', start_parameter_services=False)
        urdf_path = declare(self, 'urdf_path', '', 'Hand URDF file (the same the simulator loads).')
        self._rcp_frames = declare(self, 'rcp_frames', ['thumb_tip_sensor', 'index_tip_sensor', 'middle_tip_sensor',
                                                        'ring_tip_sensor', 'little_tip_sensor', 'palm_sensor'],
                                   'URDF frames used as robot control points.')
        self._config = VmcConfig(
            limit_margin=declare(self, 'limit_margin', 0.02, 'Joints this close to a limit stop moving toward it '
                                 '[rad or m] (the finger joints span 1.6-2 rad: a margin of half would hold them).',
                                 minimum=0.0, maximum=0.2),
            velocity_scale=declare(self, 'velocity_scale', 1.0, 'Fraction of the URDF velocity limits used '
                                   '(0 would hold every joint still).', minimum=0.01, maximum=1.0))
        self._home_gain = declare(self, 'home_gain', 2.0, 'Gain of the joint-space return home [1/s] (0 would '
                                  'never bring the hand home).', minimum=0.01, maximum=100.0)
        viewpoint_names = declare(self, 'viewpoint_joint_names', [''],
                                  'Joints the further start configurations (viewpoints) set; the others keep '
                                  'their initial value.')
        viewpoint_positions = declare(self, 'viewpoint_joint_positions', [0.0],
                                      'Viewpoints 1, 2, ...: one value per viewpoint_joint_names entry each, '
                                      'concatenated [rad or m]; empty: the initial configuration only.')
        self._frame_id = declare(self, 'world_frame', 'world', 'Frame id of world-frame data.')
        if not urdf_path:
            raise ValueError("parameter 'urdf_path' is empty")
        if len(set(self._rcp_frames)) != len(self._rcp_frames):  # the field drops states naming an RCP twice
            raise ValueError(f"parameter 'rcp_frames' names a frame twice: {list(self._rcp_frames)}")
        self._kinematics = HandKinematics(urdf_path, self._rcp_frames)
        viewpoint_names = [n for n in viewpoint_names if n]  # [''] declares the type of an empty list
        self._viewpoints = viewpoint_overrides(self._kinematics.joint_names, viewpoint_names,
                                               viewpoint_positions if viewpoint_names else [])
        self._state = None  # (stamp, q, jacobians) of the newest joint_states
        self._home = None   # the first configuration seen: viewpoint 0
        self._states_pub = self.create_publisher(RcpStateArray, 'rcp_states', LOCKSTEP)
        self._commands_pub = self.create_publisher(JointState, 'joint_commands', LOCKSTEP)
        self.create_subscription(JointState, 'joint_states', self._on_joint_states, LOCKSTEP)
        self.create_subscription(RcpTargetArray, 'rcp_targets', self._on_targets, LOCKSTEP)

    def _on_joint_states(self, msg):
        k = self._kinematics
        if len(msg.position) != len(msg.name) or len(msg.velocity) != len(msg.name) \
                or not np.all(np.isfinite(msg.position)) or not np.all(np.isfinite(msg.velocity)):
            self.get_logger().warn('dropping joint_states: positions/velocities must be finite and as long as name',
                                   throttle_duration_sec=2.0)
            return
        try:
            order = k.index_of(list(msg.name))
        except ValueError as error:
            self.get_logger().warn(f'dropping joint_states: {error}', throttle_duration_sec=2.0)
            return
        if len(set(order.tolist())) != len(k.joint_names) or len(order) != len(k.joint_names):
            self.get_logger().warn('dropping joint_states that do not name every joint exactly once',
                                   throttle_duration_sec=2.0)
            return
        q = np.zeros(len(k.joint_names))
        qdot = np.zeros(len(k.joint_names))
        q[order], qdot[order] = msg.position, msg.velocity
        positions, jacobians = k.forward(q)
        velocities = np.einsum('nkj,j->nk', jacobians, qdot)
        self._state = (msg.header.stamp, q, jacobians)
        if self._home is None:
            self._home = q.copy()
        self._states_pub.publish(RcpStateArray(
            header=Header(stamp=msg.header.stamp, frame_id=self._frame_id),
            rcps=[RcpState(name=n, position=point(p), velocity=vector3(v))
                  for n, p, v in zip(self._rcp_frames, positions, velocities)]))

    def _on_targets(self, msg):
        if self._state is None or ns_from_time(msg.header.stamp) != ns_from_time(self._state[0]):
            self.get_logger().warn('dropping rcp_targets that do not answer the current joint_states',
                                   throttle_duration_sec=2.0)
            return
        targets = {t.name: xyz(t.velocity) for t in msg.targets}
        unknown = sorted(set(targets) - set(self._rcp_frames))
        values = np.array([targets.get(n, np.zeros(3)) for n in self._rcp_frames])
        if unknown or len(targets) != len(msg.targets) or not np.all(np.abs(values) <= MAX_SPEED):  # NaN too
            self.get_logger().warn(f'dropping rcp_targets: unknown RCPs {unknown}, an RCP named twice, or '
                                   f'velocities not finite or beyond {MAX_SPEED:g} m/s', throttle_duration_sec=2.0)
            return
        if msg.mode not in (RcpTargetArray.FIELD, RcpTargetArray.HOME):
            self.get_logger().warn(f'dropping rcp_targets of unknown mode {msg.mode}', throttle_duration_sec=2.0)
            return
        stamp, q, jacobians = self._state
        k = self._kinematics
        if msg.mode == RcpTargetArray.HOME:
            qdot = homing_velocities(q, viewpoint_configuration(self._home, self._viewpoints, msg.viewpoint),
                                     k.velocity_limit, self._home_gain, self._config)
        else:
            qdot = joint_velocities(jacobians, values, q, k.lower, k.upper, k.velocity_limit, self._config)
        self._commands_pub.publish(JointState(header=Header(stamp=stamp, frame_id=self._frame_id),
                                              name=list(k.joint_names), velocity=qdot.tolist()))


def main(args=None):
    """Run the vmc node."""
    run_node(VmcNode, args)


if __name__ == '__main__':
    main()
