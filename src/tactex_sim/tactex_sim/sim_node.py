"""ROS 2 shell of the PyBullet simulation: publishes /clock, joint_states and raw_contacts, applies joint_commands.

Lockstep: the world advances only when a joint_commands message stamped with the last published step's time
has arrived (``simulation.Lockstep``; ``pipelined`` lets the world run one step ahead so that its physics step
overlaps the graph's computation). A command that does not come within ``command_timeout`` of wall time is
reported; the step is never skipped.
"""

import time

import numpy as np
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.parameter import Parameter
from rosgraph_msgs.msg import Clock as ClockMsg
from sensor_msgs.msg import JointState
from std_msgs.msg import Header

from tactex_common.bounds import UNIT_TOLERANCE
from tactex_common.conversions import ns_from_time, raw_contacts_to_msg, time_from_ns
from tactex_common.node_main import run_node
from tactex_common.parameters import declare
from tactex_common.qos import LOCKSTEP
from tactex_interfaces.msg import RawContactArray
from tactex_sim.simulation import HandSimulation, Lockstep, PhysicsConfig, command_velocities, physics_config


class SimNode(Node):
    """Owns the HandSimulation and its lockstep clock."""

    def __init__(self):
        super().__init__('sim', start_parameter_services=False,
                         parameter_overrides=[Parameter('use_sim_time', value=False)])
        urdf_path = declare(self, 'urdf_path', '', 'Hand URDF file.')
        object_mesh = declare(self, 'object_mesh', '', 'Object mesh file (OBJ/STL) of the static object.')
        object_scale = declare(self, 'object_scale', 1.0, 'Uniform scale applied to the object mesh.',
                               minimum=1e-6, maximum=1e6)
        object_position = declare(self, 'object_position', [0.0, 0.0, 0.25], 'World position of the mesh frame [m].')
        object_orientation = declare(self, 'object_orientation', [0.0, 0.0, 0.0, 1.0],
                                     'World orientation of the mesh frame, quaternion x y z w.')
        home_names = declare(self, 'home_joint_names', [''], 'Joints with a non-zero start position.')
        home_positions = declare(self, 'home_joint_positions', [0.0], 'Start positions of home_joint_names [rad or m].')
        defaults = PhysicsConfig()
        physics = {  # the PhysicsConfig fields, which the world gets
            'time_step': declare(self, 'time_step', defaults.time_step, 'Physics time step [s].',
                                 minimum=1e-4, maximum=0.02),
            'substeps': declare(self, 'substeps', defaults.substeps, 'Physics steps per control step.',
                                minimum=1, maximum=100),
            'solver_iterations': declare(self, 'solver_iterations', defaults.solver_iterations,
                                         'Constraint solver iterations per physics step.', minimum=1, maximum=1000),
            'gravity': declare(self, 'gravity', defaults.gravity, 'World z gravity [m/s^2].',
                               minimum=-20.0, maximum=20.0),
            'hand_friction': declare(self, 'hand_friction', defaults.hand_friction,
                                     'Lateral friction of the hand links.', minimum=0.0, maximum=5.0),
            'object_friction': declare(self, 'object_friction', defaults.object_friction,
                                       'Lateral friction of the object.', minimum=0.0, maximum=5.0),
            'object_collision': declare(self, 'object_collision', defaults.object_collision,
                                        "Object collision shape: 'concave' triangle mesh, 'convex' hull, or 'auto' "
                                        '(the hull when the mesh is convex: a fingertip cannot slip inside it).'),
            'collision_faces': declare(self, 'collision_faces', defaults.collision_faces,
                                       'A concave collision mesh is decimated to this many triangles (0: never).',
                                       minimum=0, maximum=10000000),
            'contact_breaking_threshold': declare(
                self, 'contact_breaking_threshold', defaults.contact_breaking_threshold,
                "Bullet's contactBreakingThreshold: contact points are kept up to this factor times the smaller "
                "body's bounding radius apart (relative).", minimum=1e-4, maximum=0.1),
            'contact_surface_tolerance': declare(
                self, 'contact_surface_tolerance', defaults.contact_surface_tolerance,
                "A contact point whose object-side point lies farther than this off the object's collision surface "
                '(a physics engine artefact) is not reported [m]; 0: every point.', minimum=0.0, maximum=0.1),
            'contact_erp': declare(
                self, 'contact_erp', defaults.contact_erp,
                "Bullet's contactERP: the share of a contact's penetration the solver undoes per physics step.",
                minimum=0.01, maximum=1.0)}
        self._command_timeout = declare(self, 'command_timeout', 2.0,
                                        'Wall time after which a missing command is reported [s].',
                                        minimum=0.01, maximum=3600.0)
        self._realtime = declare(self, 'realtime', False, 'Pace the simulation to the wall clock.')
        pipelined = declare(self, 'pipelined', True,
                            'Step the world under command k while the graph computes command k+1 (a one-control-'
                            'period actuation delay; the physics overlaps the graph) instead of strictly in turn.')
        self._frame_id = declare(self, 'world_frame', 'world', 'Frame id of world-frame data.')

        if not urdf_path:
            raise ValueError("parameter 'urdf_path' is empty")
        if not object_mesh:
            raise ValueError("parameter 'object_mesh' is empty")
        home_names = [n for n in home_names if n]
        if home_names and len(home_positions) != len(home_names):
            raise ValueError("parameters 'home_joint_names' and 'home_joint_positions' differ in length")
        if len(object_position) != 3 or len(object_orientation) != 4 or \
                not np.isclose(np.linalg.norm(object_orientation), 1.0, atol=UNIT_TOLERANCE):
            raise ValueError("parameters 'object_position' (3) / 'object_orientation' (unit quaternion, 4) are "
                             'malformed')
        config = physics_config(physics)
        self._sim = HandSimulation(urdf_path, object_mesh, object_scale, object_position, object_orientation,
                                   dict(zip(home_names, home_positions)), config)
        self._joint_index = {name: i for i, name in enumerate(self._sim.joint_names)}
        self._control_period_ns = self._sim.control_period_ns
        self._step = 0

        self._clock_pub = self.create_publisher(ClockMsg, '/clock', LOCKSTEP)
        self._joint_pub = self.create_publisher(JointState, 'joint_states', LOCKSTEP)
        self._contact_pub = self.create_publisher(RawContactArray, 'raw_contacts', LOCKSTEP)
        self.create_subscription(JointState, 'joint_commands', self._on_command, LOCKSTEP)
        wall = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(0.25, self._check_timeout, clock=wall)
        self._last_progress = time.monotonic()
        self._stall_reported = None  # the step whose missing command was reported
        self._wall_start = None
        self._lockstep = Lockstep(self._sim, pipelined)
        self._lockstep.begin(self._publish_state)
        self.get_logger().info(f'simulating {len(self._sim.joint_names)} joints, {len(self._sim.sensor_links)} '
                               f'sensors, control period {self._control_period_ns / 1e9:.3f} s; '
                               'waiting for step 0 commands')

    def _stamp(self):
        return time_from_ns(self._step * self._control_period_ns)

    def _publish_state(self, state):
        stamp = self._stamp()
        header = Header(stamp=stamp, frame_id=self._frame_id)
        self._clock_pub.publish(ClockMsg(clock=stamp))
        self._joint_pub.publish(JointState(header=header, name=self._sim.joint_names,
                                           position=state.positions.tolist(), velocity=state.velocities.tolist(),
                                           effort=state.efforts.tolist()))
        self._contact_pub.publish(raw_contacts_to_msg(state.contacts, header))

    def _on_command(self, msg):
        velocities, reason = command_velocities(ns_from_time(msg.header.stamp), self._step * self._control_period_ns,
                                                msg.name, msg.velocity, self._joint_index)
        if velocities is None:
            self.get_logger().warn(reason, throttle_duration_sec=2.0)
            return
        self._step += 1
        self._lockstep.answer(velocities, self._paced_publish_state)
        self._last_progress = time.monotonic()

    def _paced_publish_state(self, state):
        if self._realtime:
            if self._wall_start is None:
                self._wall_start = time.monotonic() - self._step * self._control_period_ns / 1e9
            delay = self._wall_start + self._step * self._control_period_ns / 1e9 - time.monotonic()
            if delay > 0:
                time.sleep(delay)
        self._publish_state(state)

    def _check_timeout(self):
        # Once per step: a graph idle between goals (or held after one) would repeat it for as long as it idles.
        waited = time.monotonic() - self._last_progress
        if self._step > 0 and waited > self._command_timeout and self._stall_reported != self._step:
            self._stall_reported = self._step
            self.get_logger().warn(f'no joint_commands for step {self._step} ({self._stamp().sec}.'
                                   f'{self._stamp().nanosec:09d} s) after {waited:.1f} s wall time; holding (no '
                                   'exploration running, or a node of the loop stalled)')

    def destroy_node(self):
        """Disconnect PyBullet before the node goes."""
        self._sim.close()
        super().destroy_node()


def main(args=None):
    """Run the sim node."""
    run_node(SimNode, args)


if __name__ == '__main__':
    main()
