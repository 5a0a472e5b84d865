"""ROS 2 shell of the dynamic potential field: the Explore action server and the per-step RCP targets.

Event-driven: when rcp_states and contacts of the same step have both arrived and an exploration is
running, the field is updated and rcp_targets for that step is published. No targets, no next step: the
lockstep loop idles between goals and stops exactly at the end of the budget.
"""

from dataclasses import fields

import numpy as np
from rclpy.action import ActionServer, CancelResponse, GoalResponse
from rclpy.node import Node
from sensor_msgs.msg import PointCloud2
from std_msgs.msg import ColorRGBA, Header
from visualization_msgs.msg import Marker, MarkerArray

from tactex_common.bounds import MAX_COORDINATE, UNIT_TOLERANCE
from tactex_common.conversions import (ns_from_time, point, structured_cloud, tactile_contacts_from_msg, time_from_ns,
                                       vector3, xyz)
from tactex_common.node_main import run_node
from tactex_common.parameters import declare
from tactex_common.qos import LOCKSTEP
from tactex_field.exploration import STRATEGIES, TERMINATIONS, Exploration, ExplorationConfig, validate_goal
from tactex_field.potential_field import FieldConfig, ObjectEstimate, SourceGrid
from tactex_field.reconfiguration import ReconfigurationConfig
from tactex_field.refinement import REFINE_METHODS
from tactex_interfaces.action import Explore
from tactex_interfaces.msg import (ExplorationStatus, RcpStateArray, RcpTarget, RcpTargetArray,
                                   TactileContactArray)

# field_sources: one point per source, its charge signed (attractive positive, repulsive negative)
SOURCES_DTYPE = np.dtype([('x', '<f4'), ('y', '<f4'), ('z', '<f4'), ('charge', '<f4')])
FIELD_DESCRIPTIONS = {
    'grid_spacing': 'Spacing of the initial attractive grid [m].',
    'grid_margin': 'Growth of the estimated box the grid fills [m].',
    'gain': 'k_v of v = -k_v grad Phi [m^3/s].',
    'max_speed': 'Speed limit of every RCP [m/s].',
    'attractive_charge': 'Charge of attractive sources.',
    'repulsive_charge': 'Charge of repulsive (contact) sources.',
    'softening': 'Softening length eps of the 1/r potential [m].',
    'deletion_radius': 'An attractive source an RCP passes this close to without contact is deleted [m].',
    'explored_radius': 'An attractive source this close to a contact is deleted [m].',
    'repulsive_spacing': 'No repulsive source is inserted this close to another [m].',
}
EXPLORATION_DESCRIPTIONS = {
    'reconfiguration': 'Run the reconfiguration observer (dpf, dpf+refine).',
    'refinement': 'Add sources at the largest faces of the periodic triangulation (dpf+refine).',
    'isolated_contacts': 'Put attractive charges at the corners of a cube about each isolated contact, those in '
                         'front of the touched surface (dpf+refine; the paper: all eight).',
    'viewpoints': 'Large reconfigurations move on to the next viewpoint (the vmc node\'s start configurations), '
                  'also when the exploration stalls (dpf+refine).',
    'viewpoint_radius_scale': 'Each viewpoint change scales explored_radius and deletion_radius by this.',
    'grid_growth': 'Grow the grid by a slab on each face of its box a contact comes close to (dpf+refine).',
    'growth_band': 'A contact this close to a face of the grid box grows the grid there [m] ...',
    'growth_step': '... by this much [m] ...',
    'growth_limit': '... each face at most this far beyond the initial box [m].',
    'refine_period': 'Sim time between triangulations [s].',
    'refine_faces': 'Attractive sources added per triangulation (largest faces).',
    'frontier_sources': 'Attractive sources added per ball-pivoting triangulation beyond its open edges (0: off).',
    'frontier_step': 'How far beyond an open edge a frontier source lies [m].',
    'refine_spacing': 'A refinement or frontier source is not added within this of an attractive source [m] '
                      '(0: the paper, every triangulation adds its faces anew).',
    'refine_method': "Triangulation of the refinement: 'hull' (convex hull) or 'ball_pivoting' (surface).",
    'pivot_radii': 'ball_pivoting: the ball radii [m].',
    'refined_radius': 'The refinement\'s sources are deleted only by a contact this close [m] (0: '
                      'explored_radius) ...',
    'refined_free_radius': '... and by an RCP passing without contact this close [m] (0: deletion_radius).',
    'isolation_radius': 'A contact with no other contact this close is isolated [m].',
    'isolation_half_edge': 'Half-edge of the cube of charges around an isolated contact [m].',
    'coverage_radius': 'Hull points this close to a contact count as explored in the coverage estimate [m].',
    'coverage_target': 'End the exploration when the coverage estimate reaches this (0: never).',
    'random_target_timeout': 'random strategy: sim time before a new target [s].',
    'random_reach_radius': 'random strategy: a target this close to an RCP is reached [m].',
}
RECONFIGURATION_DESCRIPTIONS = {
    'tcp_speed_threshold': 'The robot is stuck when the TCP is slower than this [m/s] ...',
    'rcp_speed_threshold': '... and the mean RCP speed is below this [m/s] ...',
    'window': '... for this long [s].',
    'small_duration': 'How long a small reconfiguration inverts the attractive sources [s].',
    'small_attempts': 'Small reconfigurations in a row without progress before a large one.',
    'large_timeout': 'Longest leg (joint-space move) of a large reconfiguration [s].',
    'rest_speed': 'A leg of a large reconfiguration ends when every RCP is slower than this [m/s] ...',
    'min_leg_time': '... and it has lasted this long [s].',
    'stall_window': 'With viewpoints: a large reconfiguration when stall_contacts new contacts have not come in '
                    'within this long since the window began; it begins again at each stall_contacts contacts '
                    '(0: never) [s].',
    'stall_contacts': 'See stall_window.',
}


# Ranges of the numeric fields that [0, 1000] would let break the run: no motion, a division by zero, a
# triangulation more often than every fifth control step (each one costs several steps' time), a target coverage
# above 1, radii growing at each viewpoint change, a ball of no size.
BOUNDS = {'grid_spacing': (0.001, 1.0), 'softening': (1e-4, 1.0), 'gain': (1e-9, 1.0), 'max_speed': (0.001, 10.0),
          'refine_period': (0.2, 1000.0), 'coverage_radius': (0.001, 1.0), 'coverage_target': (0.0, 1.0),
          'viewpoint_radius_scale': (0.01, 1.0), 'random_target_timeout': (0.04, 1000.0),
          'pivot_radii': (1e-4, 1.0)}
# Steps of one lockstep topic kept while the other's message for them has not come (the topics' QoS depth).
MAX_PENDING_STEPS = 200


def declare_dataclass(node, cls, descriptions, prefix=''):
    """Declare one parameter per field of the dataclass ``cls`` (defaults from it) and build an instance; a
    numeric field's range is its ``BOUNDS`` entry, else [0, 1000]."""
    defaults = cls()
    values = {}
    for f in fields(cls):
        default = getattr(defaults, f.name)
        minimum, maximum = BOUNDS.get(f.name, (0, 1000))
        bounds = {} if isinstance(default, bool) else {'minimum': minimum, 'maximum': maximum}
        # ROS parameters hold lists; the dataclasses keep tuples.
        value = declare(node, prefix + f.name, list(default) if isinstance(default, tuple) else default,
                        descriptions[f.name], **bounds)
        values[f.name] = tuple(value) if isinstance(default, tuple) else value
    return cls(**values)


class FieldNode(Node):
    """Serves Explore and closes the loop rcp_states + contacts -> rcp_targets.

    An accepted Explore goal starts its run at once (``_on_accepted``); the lockstep callbacks advance it and,
    when it ends, hand the goal its terminal state and result and only then let it execute (``_deliver``). The
    goal therefore reports ACCEPTED while it runs (its feedback streams meanwhile) and EXECUTING only on the
    way to its terminal state. An execute callback that waited for the run instead (``await`` on a future)
    would be resumed by the events executor at every spin: a busy loop that took this node a whole core.
    """

    def __init__(self):
        super().__init__('field', start_parameter_services=False)
        self._config = declare_dataclass(self, FieldConfig, FIELD_DESCRIPTIONS)
        self._exploration = declare_dataclass(self, ExplorationConfig, EXPLORATION_DESCRIPTIONS)
        self._reconfiguration = declare_dataclass(self, ReconfigurationConfig, RECONFIGURATION_DESCRIPTIONS,
                                                  prefix='reconfiguration.')
        if self._exploration.refine_method not in REFINE_METHODS:
            raise ValueError(f"parameter 'refine_method' = '{self._exploration.refine_method}' is not one of "
                             f"{', '.join(REFINE_METHODS)}")
        if not self._exploration.pivot_radii or min(self._exploration.pivot_radii) <= 0.0:
            raise ValueError(f"parameter 'pivot_radii' must be positive radii, got "
                             f"{list(self._exploration.pivot_radii)}")
        self._rcp_names = declare(self, 'rcp_names', ['thumb_tip_sensor', 'index_tip_sensor', 'middle_tip_sensor',
                                                      'ring_tip_sensor', 'little_tip_sensor', 'palm_sensor'],
                                  'RCPs the field drives; an RCP is in contact when the sensor of the same name is.')
        self._tcp_name = declare(self, 'tcp_name', 'palm_sensor', 'The RCP whose speed is the TCP speed.')
        self._default_strategy = declare(self, 'default_strategy', 'dpf+refine',
                                         f'Strategy of goals that name none: {", ".join(STRATEGIES)}.')
        if len(set(self._rcp_names)) != len(self._rcp_names):  # the vmc drops targets naming an RCP twice
            raise ValueError(f"parameter 'rcp_names' names an RCP twice: {list(self._rcp_names)}")
        if self._tcp_name not in self._rcp_names:
            raise ValueError(f"parameter 'tcp_name' = '{self._tcp_name}' is not one of 'rcp_names'")
        if self._default_strategy not in STRATEGIES:
            raise ValueError(f"parameter 'default_strategy' = '{self._default_strategy}' is not one of {STRATEGIES}")
        self._feedback_every = declare(self, 'feedback_every', 5, 'Control steps between action feedback.',
                                       minimum=1, maximum=100000)
        self._status_every = declare(self, 'status_every', 5, 'Control steps between exploration_status messages '
                                     '(the final FINISHED status is always sent).', minimum=1, maximum=100000)
        self._markers_every = declare(self, 'markers_every', 25, 'Control steps between field_sources and '
                                      'field_markers.', minimum=1, maximum=100000)
        self._max_grid_sources = declare(self, 'max_grid_sources', 200_000, 'Goals whose estimate needs more grid '
                                         'sources are refused (memory and time of each step).',
                                         minimum=1, maximum=2_000_000)
        self._frame_id = declare(self, 'world_frame', 'world', 'Frame id of world-frame data.')
        cancel_poll_period = declare(self, 'cancel_poll_period', 0.2, 'Wall seconds between looks at a cancel '
                                     'request while no step arrives (a stalled loop); else each step looks.',
                                     minimum=0.01, maximum=10.0)

        self._states = {}
        self._contacts = {}
        self._answered_ns = None  # the stamp of the last step answered with targets
        self._latest_stamp_ns = 0   # of the newest step whose inputs have both arrived
        self._run = None
        self._goal = None
        self._outcomes = {}    # goal id -> (terminal state method name, Explore.Result) of a finished run
        self._targets_pub = self.create_publisher(RcpTargetArray, 'rcp_targets', LOCKSTEP)
        self._status_pub = self.create_publisher(ExplorationStatus, 'exploration_status', LOCKSTEP)
        self._sources_pub = self.create_publisher(PointCloud2, 'field_sources', LOCKSTEP)
        self._markers_pub = self.create_publisher(MarkerArray, 'field_markers', LOCKSTEP)
        self.create_subscription(RcpStateArray, 'rcp_states', self._on_states, LOCKSTEP)
        self.create_subscription(TactileContactArray, 'contacts', self._on_contacts, LOCKSTEP)
        self._server = ActionServer(self, Explore, 'explore', execute_callback=self._deliver,
                                    goal_callback=lambda _: GoalResponse.ACCEPT,
                                    handle_accepted_callback=self._on_accepted,
                                    cancel_callback=lambda _: CancelResponse.ACCEPT)
        self.create_timer(cancel_poll_period, self._cancel_if_requested)

    # ---- lockstep inputs -------------------------------------------------------------------------------
    def _on_states(self, msg):
        values = np.array([(r.position.x, r.position.y, r.position.z, r.velocity.x, r.velocity.y, r.velocity.z)
                           for r in msg.rcps], dtype=float).reshape(-1, 6)
        names = [r.name for r in msg.rcps]
        if not np.all(np.isfinite(values)) or np.any(np.abs(values[:, :3]) > MAX_COORDINATE) \
                or len(set(names)) != len(names):
            self.get_logger().warn(f'dropping rcp_states with non-finite values, positions beyond '
                                   f'{MAX_COORDINATE:g} m or an RCP named twice', throttle_duration_sec=2.0)
            return
        self._states[ns_from_time(msg.header.stamp)] = (msg.header.stamp, names, values)
        self._advance()

    def _on_contacts(self, msg):
        try:
            names, in_contact, arrays = tactile_contacts_from_msg(msg)
        except ValueError as error:
            self.get_logger().warn(f'dropping contacts: {error}', throttle_duration_sec=2.0)
            return
        values = np.hstack([arrays['position'], arrays['normal']])
        # A malformed reading counts as no contact: the step is still answered with the sensors' good ones.
        valid = np.all(np.abs(values[:, :3]) <= MAX_COORDINATE, axis=1) \
            & (np.abs(np.linalg.norm(values[:, 3:], axis=1) - 1.0) <= UNIT_TOLERANCE)
        if np.any(in_contact & ~valid):
            self.get_logger().warn(f'{int(np.sum(in_contact & ~valid))} contacts with non-finite positions, '
                                   f'positions beyond {MAX_COORDINATE:g} m or non-unit normals taken as no '
                                   'contact', throttle_duration_sec=2.0)
        in_contact = in_contact & valid
        values = values[in_contact]
        # one reading per sensor: a repeated sensor's last
        touching = dict(zip([n for n, touched in zip(names, in_contact) if touched], values))
        self._contacts[ns_from_time(msg.header.stamp)] = (list(touching),
                                                          np.array(list(touching.values())).reshape(-1, 6))
        self._advance()

    def _advance(self):
        """Process the newest step whose states and contacts have both arrived, if a run is active. A step no
        newer than the last one answered (a repeat, or a message from the past) is dropped: time only runs
        forward for the run's observer, refinement and budget."""
        for pending in (self._states, self._contacts):  # one topic without the other: keep what a step may need
            for stale in sorted(pending)[:-MAX_PENDING_STEPS]:
                del pending[stale]
        complete = sorted(set(self._states) & set(self._contacts))
        if not complete:
            return
        stamp_ns = self._latest_stamp_ns = complete[-1]
        for stale in [s for s in self._states if s < stamp_ns]:
            del self._states[stale]
        for stale in [s for s in self._contacts if s < stamp_ns]:
            del self._contacts[stale]
        if self._answered_ns is not None and stamp_ns <= self._answered_ns:
            self.get_logger().warn(f'dropping step {stamp_ns * 1e-9:.3f} s: not after the last answered '
                                   f'({self._answered_ns * 1e-9:.3f} s)', throttle_duration_sec=2.0)
            del self._states[stamp_ns], self._contacts[stamp_ns]
            return
        if self._run is None:
            return
        if self._step(stamp_ns, self._states[stamp_ns], self._contacts[stamp_ns]):
            self._answered_ns = stamp_ns
            del self._states[stamp_ns], self._contacts[stamp_ns]

    def _step(self, stamp_ns, states, contacts):
        """Answer one step with targets and return True, or finish the run and keep the step for the next goal."""
        run = self._run
        if self._goal.is_cancel_requested:
            return self._finish('canceled', stamp_ns)
        reason = run.termination(stamp_ns)
        if reason:
            return self._finish(reason, stamp_ns)
        stamp, names, rcp_values = states
        row = {name: i for i, name in enumerate(names)}
        missing = [n for n in self._rcp_names if n not in row]
        if missing:
            self.get_logger().error(f'rcp_states lacks the RCPs {missing}; stopping the exploration')
            return self._finish('aborted', stamp_ns, f'rcp_states lacks {missing}')
        rcp_values = rcp_values[[row[n] for n in self._rcp_names]]
        positions, speeds = rcp_values[:, :3], np.linalg.norm(rcp_values[:, 3:], axis=1)
        sensors, contact_values = contacts
        contact_row = {sensor: i for i, sensor in enumerate(sensors)}
        in_contact = np.array([n in contact_row for n in self._rcp_names])
        normals = np.zeros((len(self._rcp_names), 3))
        normals[in_contact] = contact_values[[contact_row[n] for n in self._rcp_names if n in contact_row], 3:]
        velocities, viewpoint = run.step(stamp_ns, positions, speeds, speeds[self._rcp_names.index(self._tcp_name)],
                                         in_contact, normals, contact_values[:, :3], contact_values[:, 3:])
        header = Header(stamp=stamp, frame_id=self._frame_id)
        mode = RcpTargetArray.FIELD if viewpoint is None else RcpTargetArray.HOME
        self._targets_pub.publish(RcpTargetArray(header=header, mode=mode, viewpoint=viewpoint or 0, targets=[
            RcpTarget(name=n, velocity=vector3(v)) for n, v in zip(self._rcp_names, velocities)]))
        if (run.steps - 1) % self._status_every == 0:
            self._publish_status(ExplorationStatus.EXPLORING, header)
        if run.steps % self._feedback_every == 0:
            self._goal.publish_feedback(Explore.Feedback(
                sim_time=run.elapsed_ns(stamp_ns) / 1e9, contact_readings=run.contact_readings,
                attractive_sources=len(run.field.attractive),
                small_reconfigurations=len(run.observer.small_times),
                large_reconfigurations=len(run.observer.large_times)))
        if (run.steps - 1) % self._markers_every == 0:  # the first step's, then every markers_every
            self._publish_markers(header)
        return True

    # ---- action ------------------------------------------------------------------------------------------
    def _cancel_if_requested(self):
        """End a run whose goal is cancelled while no step comes (the sim gone or stalled); while steps come,
        ``_step`` ends it at the next one."""
        if self._run is not None and self._goal.is_cancel_requested:
            self._finish('canceled', max(self._latest_stamp_ns, self._run.start_ns or 0))

    def _on_accepted(self, goal_handle):
        """Start the goal's run, or end the goal at once with the reason it cannot run."""
        goal = goal_handle.request
        pose = goal.object_pose_estimate
        center, size = xyz(pose.position), xyz(goal.object_size_estimate)
        orientation = np.array([pose.orientation.x, pose.orientation.y, pose.orientation.z, pose.orientation.w])
        strategy = goal.strategy or self._default_strategy
        error = validate_goal(goal.sim_time_budget, strategy, center, orientation, size)
        if not error and self._run is not None:
            error = 'an exploration is already running'
        if not error:
            error = self._grid_size_error(size, strategy)
        if error:
            self.get_logger().warn(f'rejecting Explore goal: {error}')
            self._end_goal(goal_handle, 'abort', Explore.Result(success=False, message=error))
            return
        estimate = ObjectEstimate(center, orientation, size)
        self._run = Exploration(estimate, round(goal.sim_time_budget * 1e9), goal.seed, strategy, self._config,
                                self._exploration, self._reconfiguration)
        self._goal = goal_handle
        self.get_logger().info(f'exploring for {goal.sim_time_budget:.1f} s sim time with {strategy}, seed '
                               f'{goal.seed}: {len(self._run.field.attractive)} attractive sources')
        self._advance()

    def _end_goal(self, goal_handle, terminal, result):
        """Let a goal whose run is over execute: ``_deliver`` then gives it ``terminal`` and ``result``."""
        self._outcomes[bytes(goal_handle.goal_id.uuid)] = terminal, result
        goal_handle.execute()

    def _deliver(self, goal_handle):
        """Execute callback: put the goal into its terminal state and return its result."""
        terminal, result = self._outcomes.pop(bytes(goal_handle.goal_id.uuid))
        getattr(goal_handle, terminal)()
        return result

    def _grid_size_error(self, size, strategy):
        # counted with the box grown by growth_limit on every face, the most grid_growth (dpf+refine) can add
        grows = strategy == 'dpf+refine' and self._exploration.grid_growth
        grown = self._exploration.growth_limit if grows else 0.0
        cells = np.prod(SourceGrid.counts(size, self._config.grid_spacing, self._config.grid_margin + grown))
        return '' if cells <= self._max_grid_sources else (
            f'the estimate needs up to {int(cells)} grid sources (max_grid_sources {self._max_grid_sources}); '
            'raise grid_spacing')

    def _finish(self, reason, stamp_ns, message=''):
        run, goal_handle = self._run, self._goal
        header = Header(stamp=time_from_ns(stamp_ns), frame_id=self._frame_id)
        self._publish_status(ExplorationStatus.FINISHED, header)
        self._publish_markers(header)
        result = Explore.Result(
            success=reason in TERMINATIONS, message=message or reason,
            termination=reason, sim_time=run.elapsed_ns(stamp_ns) / 1e9, steps=run.steps,
            contact_readings=run.contact_readings, attractive_sources_left=len(run.field.attractive),
            repulsive_sources=len(run.field.repulsive), small_reconfigurations=len(run.observer.small_times),
            large_reconfigurations=len(run.observer.large_times),
            small_reconfiguration_times=run.observer.small_times, large_reconfiguration_times=run.observer.large_times,
            stall_reconfiguration_times=run.observer.stall_times, coverage_estimate=run.coverage)
        self.get_logger().info(f'exploration finished ({reason}) after {result.sim_time:.2f} s sim time, '
                               f'{result.steps} steps, {result.repulsive_sources} repulsive sources, '
                               f'{result.small_reconfigurations} small / {result.large_reconfigurations} large '
                               'reconfigurations')
        self._run = None
        self._end_goal(goal_handle, 'canceled' if reason == 'canceled' else 'succeed' if result.success else 'abort',
                       result)
        return False

    # ---- output ------------------------------------------------------------------------------------------
    def _publish_status(self, state, header):
        run = self._run
        self._status_pub.publish(ExplorationStatus(
            header=header, state=state, strategy=run.strategy,
            elapsed=run.elapsed_ns(ns_from_time(header.stamp)) / 1e9,
            contact_readings=run.contact_readings, attractive_sources=len(run.field.attractive),
            repulsive_sources=len(run.field.repulsive), coverage_estimate=run.coverage,
            reconfiguration=run.observer.mode, small_reconfiguration_times=run.observer.small_times,
            large_reconfiguration_times=run.observer.large_times))

    def _publish_markers(self, header):
        """The sources as field_sources (a PointCloud2: one marker point per source cost ~0.1 s per message at
        5000 sources, ~3 ms of every control step) and the reconfiguration counts as a text marker."""
        run = self._run
        field = run.field
        sources = np.zeros(len(field.attractive) + len(field.repulsive), dtype=SOURCES_DTYPE)
        sources['x'], sources['y'], sources['z'] = np.vstack([field.attractive.reshape(-1, 3),
                                                              field.repulsive.reshape(-1, 3)]).T
        sources['charge'] = np.repeat([self._config.attractive_charge, -self._config.repulsive_charge],
                                      [len(field.attractive), len(field.repulsive)])
        self._sources_pub.publish(structured_cloud(sources, header))
        times = ', '.join(f'{t:.1f}' for t in run.observer.small_times[-5:])
        text = Marker(header=header, ns='reconfigurations', id=0, type=Marker.TEXT_VIEW_FACING, action=Marker.ADD,
                      text=f'{run.strategy}: small {len(run.observer.small_times)} (last at {times} s), '
                           f'large {len(run.observer.large_times)}', color=ColorRGBA(r=1.0, g=1.0, b=1.0, a=1.0))
        text.pose.position = point(run.estimate.center + np.array([0.0, 0.0, 0.6 * run.estimate.size[2] + 0.05]))
        text.pose.orientation.w = 1.0
        text.scale.z = 0.015
        self._markers_pub.publish(MarkerArray(markers=[text]))


def main(args=None):
    """Run the field node."""
    run_node(FieldNode, args)


if __name__ == '__main__':
    main()
