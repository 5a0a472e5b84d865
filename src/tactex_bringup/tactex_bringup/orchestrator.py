"""Runs one exploration: starts the graph, waits until it is ready, sends the Explore goal, shows progress,
shuts everything down, and writes the summary.

The orchestrator is also a small ROS node of the run (action client, progress subscriptions); it lives in
the run's ROS domain, leased so that concurrent runs never see each other: a free one, or the one asked for.
"""

from dataclasses import dataclass, field
import datetime
import json
import math
import numbers
import os
import re
from pathlib import Path
import shutil
import signal
import tempfile
import time
import uuid

from action_msgs.msg import GoalStatus, GoalStatusArray
import numpy as np
import rclpy
from rclpy._rclpy_pybind11 import RCLError
from rclpy.action import ActionClient
from rclpy.action.client import ClientGoalHandle
from rclpy.exceptions import InvalidNamespaceException
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import qos_profile_action_status_default
from rclpy.signals import SignalHandlerOptions
from rclpy.task import Future
from rclpy.validate_namespace import validate_namespace
from sensor_msgs.msg import PointCloud2
from unique_identifier_msgs.msg import UUID
import yaml

from tactex_bringup import bag_io, evaluation
from tactex_bringup.arguments import require_output_file
from tactex_bringup.placement import object_estimate, start_configuration, StartPlacement, viewpoint_parameters, \
    VIEWPOINT_YAWS
from tactex_bringup.processes import NodeProcess, sigint_held, stop_all
from tactex_bringup.recorder_node import READER_NAME as RECORDER_READER
from tactex_common.conversions import cloud_from_msg, ns_from_time
from tactex_common.domains import check_domain_id, DomainLease, DomainTaken, ros_environment
from tactex_common.parameters import declare, refuse_undeclared_overrides
from tactex_common.qos import LOCKSTEP
from tactex_common.resend import resend_until_answered
from tactex_common.stdio import quiet_c_output
from tactex_field.exploration import MAX_SIM_TIME_BUDGET, STRATEGIES
from tactex_interfaces.action import Explore
from tactex_interfaces.msg import ExplorationStatus
from tactex_sim.hand_description import default_urdf_path
from tactex_sim.objects import resolve_object

NODES = (  # (node name, module)
    ('recorder', 'tactex_bringup.recorder_node'),
    ('sim', 'tactex_sim.sim_node'),
    ('tactile', 'tactex_sim.tactile_node'),
    ('field', 'tactex_field.field_node'),
    ('vmc', 'tactex_vmc.vmc_node'),
    ('grasp', 'tactex_grasp.grasp_node'),
    ('recognition', 'tactex_recog.recog_node'),
)
GRAPH_TOPICS = ('joint_states', 'raw_contacts', 'contacts', 'contact_cloud', 'rcp_states', 'rcp_targets',
                'joint_commands', 'field_sources', 'field_markers', 'exploration_status')
SERVICES = ('get_grasp_affordances', 'fit_superquadric', 'reconstruct_surface', 'recognize')  # a held graph's
# The largest object extent a run takes [m]: the field refuses estimates beyond 2 m per axis, and the estimate's
# size error reaches +50 %; the hand spans about 20 cm.
MAX_OBJECT_SIZE = 1.0
GOAL_ENDED = (GoalStatus.STATUS_SUCCEEDED, GoalStatus.STATUS_CANCELED, GoalStatus.STATUS_ABORTED)
RUN_ENVIRONMENT = ('ROS_DOMAIN_ID', 'ROS_AUTOMATIC_DISCOVERY_RANGE', 'AMENT_PREFIX_PATH')


class GraphError(RuntimeError):
    """The graph could not start or a node died; the message names the node and why."""


@dataclass
class ExploreOptions:
    """What `tactex explore` was asked to do."""

    object: str = 'receiver'
    size: float | None = None
    sim_time: float = 60.0
    seed: int = 1
    bag: str | None = None
    summary: str | None = None
    realtime: bool = False
    strategy: str = 'dpf+refine'
    viewpoints: int = 4        # start configurations around the object a large reconfiguration cycles through
    skin: bool = True          # tactile skins on the phalanges and palm (False: the plain hand's tip and pad sensors)
    namespace: str = '/tactex'
    params_file: str | None = None
    discovery_range: str = 'LOCALHOST'
    domain_id: int | None = None   # None: a free private domain (11..101); a number: that one, for your own nodes
    startup_timeout: float = 60.0
    foxglove_port: int = 0     # 0: no live view
    extra: dict = field(default_factory=dict)   # extra node parameters: {node: {name: value}}

    def __post_init__(self):
        """Refuse a bad option before any node starts: ValueError naming it."""
        def number(value):
            return isinstance(value, numbers.Real) and not isinstance(value, bool) and math.isfinite(value)

        def integer(value):
            return isinstance(value, numbers.Integral) and not isinstance(value, bool)

        def namespace(value):
            try:
                return isinstance(value, str) and value.startswith('/') and validate_namespace(value)
            except InvalidNamespaceException:
                return False

        checks = (
            ('sim_time', number(self.sim_time) and 0 < self.sim_time <= MAX_SIM_TIME_BUDGET,
             f'a number of seconds in (0, {MAX_SIM_TIME_BUDGET:g}]'),
            ('size', self.size is None or (number(self.size) and 0 < self.size <= MAX_OBJECT_SIZE),
             f'None or a number of metres in (0, {MAX_OBJECT_SIZE:g}]'),
            ('seed', integer(self.seed) and 0 <= self.seed < 2**31, 'an integer in [0, 2^31)'),
            ('strategy', self.strategy in STRATEGIES, f'one of {", ".join(STRATEGIES)}'),
            ('viewpoints', integer(self.viewpoints) and 1 <= self.viewpoints <= len(VIEWPOINT_YAWS),
             f'an integer in [1, {len(VIEWPOINT_YAWS)}]'),
            ('namespace', namespace(self.namespace), "an absolute ROS namespace such as '/tactex'"),
            ('discovery_range', self.discovery_range in ('LOCALHOST', 'SUBNET'), "'LOCALHOST' or 'SUBNET'"),
            ('startup_timeout', number(self.startup_timeout) and self.startup_timeout > 0, 'a positive number'),
            ('foxglove_port', integer(self.foxglove_port) and 0 <= self.foxglove_port <= 65535,
             'a TCP port, or 0 for none'),
            ('extra', isinstance(self.extra, dict) and all(
                node in dict(NODES) and isinstance(values, dict)
                and all(isinstance(name, str) and _parameter_value(value) is not None for name, value in values.items())
                for node, values in self.extra.items()),
             f'{{node: {{parameter: value}}}} for nodes of {", ".join(name for name, _ in NODES)}, a value a bool, '
             'number or string or a list of one of them'),
        )
        for name, valid, expected in checks:
            if not valid:
                raise ValueError(f'ExploreOptions.{name} must be {expected}, got {getattr(self, name)!r}')
        # numpy's numbers pass the checks; plain ones go into the parameter files and the summary's JSON
        self.sim_time, self.startup_timeout = float(self.sim_time), float(self.startup_timeout)
        self.size = None if self.size is None else float(self.size)
        self.seed, self.viewpoints, self.foxglove_port = int(self.seed), int(self.viewpoints), int(self.foxglove_port)
        self.extra = {node: {name: _parameter_value(value) for name, value in values.items()}
                      for node, values in self.extra.items()}
        if self.domain_id is not None:
            self.domain_id = check_domain_id(self.domain_id)


def _parameter_value(value):
    """``value`` as a plain ROS parameter value (numpy's scalars and arrays made plain), or None if it is none:
    a bool, an int, a float or a string, or a list of one of them."""
    if isinstance(value, (np.generic, np.ndarray)):
        value = value.tolist()
    if isinstance(value, (bool, int, float, str)):
        return value
    if isinstance(value, (list, tuple)) and value:
        items = [_parameter_value(item) for item in value]
        kinds = {type(item) for item in items}
        if len(kinds) == 1 and kinds <= {bool, int, float, str}:
            return items
    return None


def repository_root():
    """The source checkout this package was installed from (editable install), or None."""
    root = Path(__file__).resolve().parents[3]
    return root if (root / 'config' / 'tactex.yaml').is_file() else None


def default_params_file():
    """config/tactex.yaml of the checkout, else the one installed with the package."""
    root = repository_root()
    if root is not None:
        return root / 'config' / 'tactex.yaml'
    from ament_index_python.packages import get_package_share_directory
    return Path(get_package_share_directory('tactex_bringup')) / 'config' / 'tactex.yaml'


def default_bag_path(object_name, seed):
    """bags/<object>-seed<N>-<UTC time> under the checkout (or the working directory)."""
    stamp = datetime.datetime.now(datetime.timezone.utc).strftime('%Y%m%d-%H%M%S')
    base = (repository_root() or Path.cwd()) / 'bags'
    return base / f'{object_name}-seed{seed}-{stamp}'


def _run_parameters(options, scene, bag_path, estimate, placement):
    urdf = default_urdf_path(options.skin)
    center, extents = estimate.center, estimate.size
    start = start_configuration(center, extents, placement=placement)
    params = {
        'sim': {'urdf_path': urdf, 'object_mesh': str(scene.mesh_path), 'object_scale': float(scene.scale),
                'object_position': [float(v) for v in scene.position],
                'object_orientation': [float(v) for v in scene.orientation],
                'home_joint_names': list(start), 'home_joint_positions': list(start.values()),
                'realtime': bool(options.realtime)},
        'tactile': {'urdf_path': urdf, 'seed': int(options.seed)},
        # One viewpoint is the paper: a large reconfiguration goes back to the start, no stall trigger, no narrowing.
        'field': {} if options.viewpoints > 1 else {'viewpoints': False},
        'vmc': {'urdf_path': urdf, **viewpoint_parameters(center, extents, options.viewpoints, placement)},
        'recorder': {'bag_path': str(bag_path), 'use_sim_time': True, 'foxglove_port': int(options.foxglove_port)},
    }
    for node, values in options.extra.items():
        params.setdefault(node, {}).update(values)
    return {f'/**/{node}': {'ros__parameters': values} for node, values in params.items()}


class _Monitor:
    """The orchestrator's ROS side: action client and the progress subscriptions."""

    def __init__(self, context, namespace):
        self.node = Node('orchestrator', namespace=namespace, context=context, start_parameter_services=False)
        self.estimate_noise = (
            declare(self.node, 'estimate_position_noise', 0.01, 'Std. dev. of the object estimate\'s position '
                    'error [m] (the stand-in for a camera).', minimum=0.0, maximum=1.0),
            declare(self.node, 'estimate_orientation_noise', 0.05, 'Std. dev. of its rotation error about a '
                    'random axis [rad].', minimum=0.0, maximum=3.2),
            declare(self.node, 'estimate_size_noise', 0.1, 'Std. dev. of its relative size error per axis '
                    '(clipped to +-50 %).', minimum=0.0, maximum=0.5))
        self.start_placement = StartPlacement(
            side_clearance=declare(self.node, 'start_side_clearance', StartPlacement.side_clearance,
                                   'Start posture: the palm plane this far outside the estimated box side [m].',
                                   minimum=-0.1, maximum=0.5),
            wrist_height=declare(self.node, 'start_wrist_height', StartPlacement.wrist_height,
                                 'Start posture: the wrist this far above the estimated box top [m].',
                                 minimum=0.0, maximum=1.0))
        self.goal_answer = (  # (resend_after, timeout) of resend_until_answered
            declare(self.node, 'goal_resend_period', 5.0, 'An Explore goal not answered within this time [s] is '
                    'sent again (Fast DDS can drop the answer to a goal sent right after discovery).',
                    minimum=0.1, maximum=600.0),
            declare(self.node, 'goal_answer_timeout', 60.0, 'The run fails when no Explore goal is answered within '
                    'this time [s].', minimum=0.1, maximum=3600.0))
        self.final_cloud_timeout = declare(
            self.node, 'final_cloud_timeout', 10.0, 'Wall time [s] to wait after the exploration for the '
            'contact_cloud the tactile node publishes when it ends; without it the last one received is scored '
            "(summary 'final_cloud_received': false).", minimum=0.1, maximum=600.0)
        self.executor = SingleThreadedExecutor(context=context)
        self.executor.add_node(self.node)
        self.client = ActionClient(self.node, Explore, 'explore')
        self.cloud = None
        self.finished_stamp = None
        self.feedback = None
        self.node.create_subscription(PointCloud2, 'contact_cloud', self._on_cloud, LOCKSTEP)
        self.node.create_subscription(ExplorationStatus, 'exploration_status', self._on_status, LOCKSTEP)
        self.goals_seen = set()  # ids of the goals the field's action status has listed (bytes)
        self.node.create_subscription(GoalStatusArray, 'explore/_action/status', self._on_goal_status,
                                      qos_profile_action_status_default)

    def _on_cloud(self, msg):
        if self.cloud is None or ns_from_time(msg.header.stamp) >= ns_from_time(self.cloud.header.stamp):
            self.cloud = msg

    def _on_goal_status(self, msg):
        self.goals_seen.update(bytes(status.goal_info.goal_id.uuid) for status in msg.status_list)

    def _on_status(self, msg):
        if msg.state == ExplorationStatus.FINISHED:
            self.finished_stamp = ns_from_time(msg.header.stamp)

    def cloud_complete(self):
        """True once the cloud published after the exploration finished has arrived."""
        return self.cloud is not None and self.finished_stamp is not None \
            and ns_from_time(self.cloud.header.stamp) >= self.finished_stamp

    def recorder_missing(self, namespace):
        """The topics of the graph (and /clock) the recorder's hidden reader node does not subscribe to yet;
        all of them while it is not discovered."""
        wanted = {'/clock'} | {f'{namespace.rstrip("/")}/{t}' for t in GRAPH_TOPICS}
        try:
            subscriptions = self.node.get_subscriber_names_and_types_by_node(RECORDER_READER, namespace)
        except Exception:  # the recorder is not discovered yet  # noqa: BLE001
            return sorted(wanted)
        return sorted(wanted - {name for name, _ in subscriptions})


def goal_sender(client, goal, feedback, goals_seen):
    """The ``send()`` of resend_until_answered for an Explore ``goal``: each call sends it under a new goal id,
    unless the action status has listed (``goals_seen``, ids as bytes) one sent before. The field then runs that
    goal although its answer was lost (rclpy starts a goal whose answer Fast DDS timed out sending), and a resend
    would start a second run after it: the call returns a future already holding that goal's handle instead."""
    sent = []

    def send():
        started = next((goal_id for goal_id in sent if bytes(goal_id.uuid) in goals_seen), None)
        if started is not None:
            future = Future()
            future.set_result(ClientGoalHandle(client, started, Explore.Impl.SendGoalService.Response(accepted=True)))
            return future
        goal_id = UUID(uuid=list(uuid.uuid4().bytes))
        sent.append(goal_id)
        return client.send_goal_async(goal, feedback_callback=feedback, goal_uuid=goal_id)
    return send


def check_parameter_sections(path, namespace):
    """Raise ValueError naming a section of the parameter file ``path`` that no node of the graph (in
    ``namespace``) reads: its parameters would be dropped without a word (each node refuses the names it does
    not declare itself).

    A section applies as rcl matches it against a node's full name: ``/**/field`` or ``/tactex/field`` (a key
    without its leading slash, ``field``, is ``/field``; nested keys join, ``tactex: {field: ...}``), ``*``
    standing for one name and ``**`` for any number, ``/**`` for every node. A file that is not UTF-8, not YAML
    or not a mapping of sections is refused naming it (and the line YAML stopped at).
    """
    try:
        sections = yaml.safe_load(Path(path).read_text(encoding='utf-8'))
    except UnicodeDecodeError as error:
        raise ValueError(f'{path}: not a UTF-8 text file ({error.reason} at byte {error.start})') from None
    except yaml.YAMLError as error:
        mark = getattr(error, 'problem_mark', None)
        where = f' at line {mark.line + 1}, column {mark.column + 1}' if mark else ''
        problem = getattr(error, 'problem', None) or str(error).splitlines()[0]  # a ReaderError has no problem
        raise ValueError(f'{path}: not YAML: {problem}{where}') from None
    if sections is not None and not isinstance(sections, dict):  # an empty file sets nothing
        raise ValueError(f'{path}: not a parameter file (a mapping of node sections, each with ros__parameters)')
    names = [f"{namespace.rstrip('/')}/{name}" for name in ('orchestrator', *dict(NODES))]
    for key in _section_keys(sections):
        pattern = _section_pattern(key)
        if not any(pattern.fullmatch(name) for name in names):
            raise ValueError(f"{path}: section '{key}' names no node of the graph ({', '.join(names)})")


def rcl_message(error):
    """An RCLError's message on one line, without the C source locations rcl appends (", at /x/parse.c:841")."""
    text = re.sub(r',? at /\S+\.c:\d+', '', str(error)).removeprefix('failed to initialize rcl: ')
    return ' '.join(text.split())


def _section_keys(tree, prefix=''):
    """The node keys of a parameter file's sections: the path of mapping keys down to each ``ros__parameters``
    (rcl's nested form ``robot: {field: {ros__parameters: ...}}`` is ``robot/field``)."""
    for key, value in tree.items() if isinstance(tree, dict) else ():
        if key == 'ros__parameters':
            yield prefix
        else:
            yield from _section_keys(value, f'{prefix}/{key}' if prefix else str(key))


def _section_pattern(key):
    """The full node names a parameter-file section applies to, as rcl matches them (a regular expression)."""
    tokens = [token for token in str(key).split('/') if token]
    return re.compile(''.join('(?:/[^/]+)*' if token == '**' else '/[^/]+' if token == '*' else '/' + re.escape(token)
                              for token in tokens))


class Run:
    """One exploration run and its resources; use as a context manager so everything is always released."""

    def __init__(self, options):
        self.options = options
        self.scene = resolve_object(options.object, options.size)
        if max(self.scene.extents) > MAX_OBJECT_SIZE:
            raise ValueError(f'object {options.object} spans {max(self.scene.extents):.3g} m, more than the '
                             f'{MAX_OBJECT_SIZE:g} m a run explores (rescale it with --size / ExploreOptions.size)')
        self.bag_path = Path(options.bag) if options.bag else default_bag_path(self.scene.name, options.seed)
        if self.bag_path.exists():
            raise FileExistsError(f'bag directory already exists: {self.bag_path}')
        # where the recorder could not make it, one line now and not a failed recorder after the start-up
        require_output_file(self.bag_path, 'bag directory')
        params_file = Path(options.params_file) if options.params_file else default_params_file()
        if not params_file.is_file():
            raise FileNotFoundError(f'parameter file not found: {params_file}')
        check_parameter_sections(params_file, options.namespace)
        self.params_file = params_file
        self.processes = []
        self.lease = None
        self._saved_environment = {}
        self.context = None
        self.monitor = None
        self.estimate = None
        self.exit_codes = {}  # {node: exit code} of the processes close() stopped
        self.workdir = Path(tempfile.mkdtemp(prefix='tactex-run-'))

    def __enter__(self):
        return self

    def __exit__(self, exc_type, exc, traceback):
        try:
            self.close()
        except KeyboardInterrupt:  # held while closing; an error already on its way out is the one to report
            if exc_type is None:
                raise
        return False

    @property
    def domain_id(self):
        """The ROS_DOMAIN_ID of the graph once started (None before); join it: ``rclpy.init(domain_id=...)``."""
        return None if self.lease is None else self.lease.domain_id

    # ---- lifecycle -----------------------------------------------------------------------------------------
    def start(self):
        """Start every node in the run's own domain and wait until the graph is ready."""
        self.bag_path.parent.mkdir(parents=True, exist_ok=True)
        chosen = self.options.domain_id
        if chosen is None:
            try:
                self.lease = DomainLease()
            except DomainTaken as error:
                raise GraphError(str(error)) from None
        else:
            try:
                self.lease = DomainLease(first=chosen, last=chosen)
            except DomainTaken as error:  # the caller asked for a domain another run holds
                raise ValueError(str(error)) from None
        env = ros_environment(self.lease.domain_id, self.options.discovery_range)
        # This process's own nodes (and rclpy.init without a domain) join the run's domain until close().
        self._saved_environment = {k: os.environ.get(k) for k in RUN_ENVIRONMENT}
        os.environ.update({k: env[k] for k in RUN_ENVIRONMENT})
        self.context = rclpy.Context()
        # The orchestrator's own parameters (the estimate noise) come from the same file as the nodes'.
        try:
            with quiet_c_output():  # rcl logs a failed parse on stderr as well as raising it
                rclpy.init(args=['orchestrator', '--ros-args', '--params-file', str(self.params_file)],
                           context=self.context, domain_id=self.lease.domain_id,
                           signal_handler_options=SignalHandlerOptions.NO)  # Ctrl-C stays a KeyboardInterrupt
        except RCLError as error:
            raise ValueError(rcl_message(error)) from None  # rcl's message names the file and the line
        try:
            self.monitor = _Monitor(self.context, self.options.namespace)
            refuse_undeclared_overrides(self.monitor.node)
        except ValueError as error:
            raise ValueError(f'{self.params_file}: orchestrator {error}') from None
        self.estimate = object_estimate(self.scene, self.options.seed, *self.monitor.estimate_noise)
        # Both parameter files go into the bag's logs: with them a bag says how its run was configured.
        shutil.copyfile(self.params_file, self.workdir / 'params.yaml')
        run_params = self.workdir / 'run_params.yaml'
        run_params.write_text(yaml.safe_dump(_run_parameters(self.options, self.scene, self.bag_path.resolve(),
                                                             self.estimate, self.monitor.start_placement)))
        for name, module in NODES:
            ros_args = ['-r', f'__ns:={self.options.namespace}', '-r', f'__node:={name}',
                        '--params-file', str(self.params_file), '--params-file', str(run_params)]
            self.processes.append(NodeProcess(name, module, ros_args, env, self.workdir / f'{name}.log'))
        deadline = time.monotonic() + self.options.startup_timeout
        while True:
            server_ready = self.monitor.client.server_is_ready()
            missing = self.monitor.recorder_missing(self.options.namespace)
            if server_ready and not missing:
                break
            if time.monotonic() > deadline:
                waiting = [] if server_ready else ["the field's Explore action server"]
                waiting += [f"the recorder's subscriptions of {', '.join(missing)}"] if missing else []
                raise GraphError(f'the graph was not ready within {self.options.startup_timeout:.0f} s, still '
                                 'waiting for ' + ' and '.join(waiting))
            self.spin(0.1)

    def spin(self, timeout):
        """Process ROS callbacks for up to ``timeout`` s; raise GraphError if a node has died."""
        with sigint_held():
            self.monitor.executor.spin_once(timeout_sec=timeout)
        for process in self.processes:
            if not process.alive():
                code = process.process.returncode
                how = f'was killed by {signal.Signals(-code).name}' if code < 0 else f'exited with code {code}'
                raise GraphError(f"node '{process.name}' {how}; the graph was stopped. Last lines of its log:\n"
                                 f'{process.tail()}')

    def explore(self, on_progress=None):
        """Send the Explore goal and wait for its result; ``on_progress(feedback, cloud)`` is called as it goes.

        Returns (result, wall seconds, {node: CPU seconds it used meanwhile}).
        """
        goal = Explore.Goal(sim_time_budget=float(self.options.sim_time), strategy=self.options.strategy,
                            seed=int(self.options.seed))
        goal.object_pose_estimate.position.x, goal.object_pose_estimate.position.y, \
            goal.object_pose_estimate.position.z = map(float, self.estimate.center)
        q = goal.object_pose_estimate.orientation
        q.x, q.y, q.z, q.w = map(float, self.estimate.orientation)
        goal.object_size_estimate.x, goal.object_size_estimate.y, goal.object_size_estimate.z = \
            map(float, self.estimate.size)

        def feedback(msg):
            self.monitor.feedback = msg.feedback

        send = goal_sender(self.monitor.client, goal, feedback, self.monitor.goals_seen)
        try:
            handle = resend_until_answered(send, self.spin, *self.monitor.goal_answer, 'Explore goal')
        except TimeoutError as error:
            field = next(p for p in self.processes if p.name == 'field')
            raise GraphError(f'the field did not answer: {error}. Last lines of its log:\n{field.tail()}') from None
        if not handle.accepted:
            raise GraphError('the field rejected the Explore goal')
        started = time.monotonic()
        cpu_before = {process.name: process.cpu_time() for process in self.processes}
        result_future = handle.get_result_async()
        while not result_future.done() and handle.status not in GOAL_ENDED:
            self.spin(0.05)
            if on_progress:
                on_progress(self.monitor.feedback, self.monitor.cloud)
        wall = time.monotonic() - started
        node_cpu = {process.name: after - cpu_before[process.name] for process in self.processes
                    if (after := process.cpu_time()) is not None and cpu_before[process.name] is not None}
        # The goal has ended, so its result is due. The result request went out the moment the goal was accepted
        # and can lose its answer as a goal can (resend.py): if none comes, it is sent again.
        first_request = [result_future]
        try:
            response = resend_until_answered(
                lambda: first_request.pop() if first_request else handle.get_result_async(), self.spin,
                *self.monitor.goal_answer, 'Explore result')
        except TimeoutError as error:
            raise GraphError(f'the field did not send the result of the ended goal: {error}') from None
        result = response.result
        if not result.termination:  # ended before its first step: the field found the goal unusable
            raise GraphError(f'the field refused the Explore goal: {result.message}')
        deadline = time.monotonic() + self.monitor.final_cloud_timeout
        while not self.monitor.cloud_complete() and time.monotonic() < deadline:
            self.spin(0.05)
        if not self.monitor.cloud_complete():
            self.monitor.node.get_logger().warn(
                f'the final contact_cloud did not arrive within {self.monitor.final_cloud_timeout:g} s; the summary '
                'scores the last one received, the bag may hold a later one')
        return result, wall, node_cpu

    def stop_recording(self, settle=0.5):
        """Stop the recorder, which finalises the bag; the rest of the graph stays up, unrecorded. The graph is
        spun for ``settle`` seconds first, so that what it last published reaches the recorder."""
        settled = time.monotonic() + settle
        while time.monotonic() < settled:
            self.spin(0.05)
        recorder = [p for p in self.processes if p.name == 'recorder']
        with sigint_held():  # a Ctrl-C meanwhile is delivered once the bag is final; till then close() still stops it
            code = stop_all(recorder, grace=30.0).get('recorder')
        self.processes = [p for p in self.processes if p.name != 'recorder']
        if code not in (0, None):
            raise GraphError(f'the recorder exited with code {code} while finalising the bag:\n'
                             f'{recorder[0].tail()}')

    def close(self):
        """Stop every process (the recorder finalises its bag), release the domain, keep the logs in the bag.

        A Ctrl-C or SIGTERM meanwhile is held until all of it is done: an interrupted close would leave the
        recorder writing while the logs are copied, and the run's resources taken.
        """
        with sigint_held():
            try:
                self._release()
            finally:
                shutil.rmtree(self.workdir, ignore_errors=True)

    def _release(self):
        # The graph first, then the recorder, which may need a while under load to write the bag's summary.
        codes = stop_all([p for p in self.processes if p.name != 'recorder'], grace=3.0)
        codes.update(stop_all([p for p in self.processes if p.name == 'recorder'], grace=30.0))
        self.processes = []
        if self.monitor is not None:
            self.monitor.executor.shutdown()
            self.monitor.node.destroy_node()
            self.monitor = None
        if self.context is not None:
            rclpy.try_shutdown(context=self.context)
            self.context = None
        if self.lease is not None:
            self.lease.release()
            self.lease = None
        for key, value in self._saved_environment.items():
            if value is None:
                os.environ.pop(key, None)
            else:
                os.environ[key] = value
        self._saved_environment = {}
        self.exit_codes = codes
        if self.bag_path.is_dir():
            shutil.copytree(self.workdir, self.bag_path / 'logs', dirs_exist_ok=True)


def summarize(run, result, wall_time, node_cpu):
    """The run's figures (see README); metrics from the final contact cloud against the true mesh.
    ``node_cpu`` {node: CPU seconds during the exploration} gives the CPU milliseconds per control step."""
    options, scene = run.options, run.scene
    points = cloud_from_msg(run.monitor.cloud)[0] if run.monitor.cloud is not None else np.zeros((0, 3))
    metrics = evaluation.summarize_metrics(points, scene)
    summary = {
        'object': scene.name, 'strategy': options.strategy, 'seed': options.seed,
        'sim_time_s': round(float(result.sim_time), 6), 'wall_time_s': round(wall_time, 3),
        'real_time_factor': round(float(result.sim_time) / wall_time, 3) if wall_time > 0 else None,
        'termination': result.termination, 'message': result.message, 'steps': int(result.steps),
        'contacts': int(len(points)), 'final_cloud_received': bool(run.monitor.cloud_complete()),
        'cpu_ms_per_step': {name: round(1e3 * cpu / max(int(result.steps), 1), 3) for name, cpu in node_cpu.items()},
        'contact_readings': int(result.contact_readings),
        'attractive_sources_left': int(result.attractive_sources_left),
        'repulsive_sources': int(result.repulsive_sources),
        'reconfigurations': {'small': int(result.small_reconfigurations), 'large': int(result.large_reconfigurations),
                             'small_times_s': [round(t, 3) for t in result.small_reconfiguration_times],
                             'large_times_s': [round(t, 3) for t in result.large_reconfiguration_times],
                             'stall_times_s': [round(t, 3) for t in result.stall_reconfiguration_times]},
        'coverage_estimate': round(float(result.coverage_estimate), 6),
        **{k: (round(float(v), 6) if v == v else None) for k, v in metrics.items()},
        'object_mesh': str(scene.mesh_path), 'object_scale': float(scene.scale),
        'object_pose': {'position': [float(v) for v in scene.position],
                        'orientation_xyzw': [float(v) for v in scene.orientation]},
        'object_estimate': {'center': [round(float(v), 6) for v in run.estimate.center],
                            'orientation_xyzw': [round(float(v), 6) for v in run.estimate.orientation],
                            'size': [round(float(v), 6) for v in run.estimate.size]},
    }
    return summary


def run_exploration(options, progress=None, hold=None):
    """Run one exploration end to end and return its summary (also written to the bag and --summary).

    ``hold(run, summary)``, when given, is called after the exploration with the graph still up (the summary
    without the bag's figures yet) and the bag final: its services answer on the final point set until ``hold``
    returns, and what the held graph is sent (a replayed bag, a further goal) stays out of the bag. ``hold``
    should call ``run.spin(timeout)`` while it waits, which raises GraphError when a node dies. Whatever ``hold``
    raises is raised after the summary is written.
    """
    began = time.monotonic()
    held, hold_error = 0.0, None
    with Run(options) as run:
        run.start()
        result, wall, node_cpu = run.explore(progress)
        summary = summarize(run, result, wall, node_cpu)
        if hold is not None:
            hold_began = time.monotonic()
            try:
                run.stop_recording()
                hold(run, summary)
            except BaseException as error:  # the exploration's summary is written first, then it is raised
                hold_error = error
            held = time.monotonic() - hold_began
    if hold_error is not None and not (run.bag_path / 'metadata.yaml').is_file():
        raise hold_error  # the recorder did not finish the bag (stop_recording's GraphError): nothing to add to it
    recorder_code = run.exit_codes.get('recorder')  # a held run's recorder was stopped and checked before
    if recorder_code not in (0, None):
        raise GraphError(f'the recorder exited with code {recorder_code} while finalising the bag {run.bag_path} '
                         f'(its log is in {run.bag_path / "logs"})')
    # after the graph is down and the bag is final; the time the graph was held is not the run's
    summary['total_wall_time_s'] = round(time.monotonic() - began - held, 3)
    summary['bag'] = str(run.bag_path)
    summary['topics'] = bag_io.topic_counts(run.bag_path)
    text = json.dumps(summary, indent=2)
    (run.bag_path / 'summary.json').write_text(text + '\n')
    if options.summary:
        Path(options.summary).parent.mkdir(parents=True, exist_ok=True)
        Path(options.summary).write_text(text + '\n')
    if hold_error is not None:
        raise hold_error
    return summary
