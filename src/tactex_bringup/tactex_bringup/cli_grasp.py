"""``tactex grasps`` and ``tactex grasp-test``: grasp affordances of a recorded exploration, and their lift test.

``grasps`` feeds the bag's final oriented point set to the grasp node's service (a node started here in a
private ROS domain, or with ``--live`` the one of a running graph) and prints the ranking. ``grasp-test``
realises the best affordances in a fresh PyBullet world with the object dynamic, lifts and reports the success.
"""

import math
from pathlib import Path
import sys
import tempfile
import time

import numpy as np
from rich.table import Table

from tactex_bringup import arguments

EXIT_USAGE = 2
EXIT_FAILURE = 1
SERVICE = 'get_grasp_affordances'


class InputError(ValueError):
    """A command-line input is unusable; the message names it."""


def register(subparsers):
    """Add the ``grasps`` and ``grasp-test`` sub-commands."""
    grasps = subparsers.add_parser('grasps', help='grasp affordances of a bag\'s final point set')
    grasps.add_argument('bag', help='bag directory of an exploration')
    grasps.add_argument('--top', type=arguments.positive_int32, default=5, help='show this many affordances')
    grasps.add_argument('--report', help='write grasps.png into this directory')
    grasps.add_argument('--json', help='write the ranked list (score, filters, grasp points) to this file')
    grasps.add_argument('--live', action='store_true',
                        help='call the grasp service of a running graph instead of starting a node')
    grasps.add_argument('--namespace', type=arguments.namespace, default='/tactex',
                        help='namespace of the grasp node')
    grasps.add_argument('--timeout', type=arguments.positive, default=60.0, help='seconds to wait for the service')
    grasps.add_argument('--resend-period', type=arguments.positive, default=10.0,
                        help='seconds after which an unanswered request is sent again (Fast DDS can drop the '
                             'answer to a request sent right after discovery)')
    grasps.set_defaults(handler=grasps_command)
    test = subparsers.add_parser('grasp-test', help='lift-test the best affordances of a bag in simulation')
    test.add_argument('bag', help='bag directory of an exploration')
    test.add_argument('--trials', type=arguments.positive_int, default=5,
                      help='trials: the explored pose, then small seeded pose perturbations')
    test.add_argument('--seed', type=arguments.seed, default=0, help='seed of the pose perturbations')
    test.add_argument('--friction', type=float, default=1.0, help='friction coefficient of object and hand')
    test.add_argument('--mass', type=float, default=0.15, help='object mass [kg]')
    test.add_argument('--torsional-friction', type=float, default=0.003,
                      help='soft-finger contact: torque resisted about a contact normal per newton of normal '
                           'force and unit friction [m]; 0 = point contacts')
    test.add_argument('--json', help='write trials, top1_success_rate, top3_success_rate and details here')
    test.add_argument('--no-fixture', action='store_true',
                      help='an object explored in a pose it cannot rest in on the table tips over and the '
                           'trial fails (default: a fixture holds it there until the hand has closed)')
    test.set_defaults(handler=grasp_test_command)


# ---- shared -------------------------------------------------------------------------------------------------
def _affordance_records(response):
    from tactex_common.conversions import xyz
    from tactex_grasp.grasp_msgs import affordance_dict

    records = []
    for rank, msg in enumerate(response.affordances, start=1):
        record = affordance_dict(msg, rank)
        record['boundaries'] = [[xyz(p).tolist() for p in msg.boundary_a], [xyz(p).tolist() for p in msg.boundary_b]]
        records.append(record)
    return records


# ---- grasps -------------------------------------------------------------------------------------------------
def request_affordances(points, normals, max_results, namespace, live, timeout, log_dir, resend_period):
    """Call the grasp service with the point set; start a grasp node in a private domain unless ``live``.
    A request unanswered for ``resend_period`` s is sent again."""
    import rclpy
    from rclpy.node import Node
    from rclpy.signals import SignalHandlerOptions
    from std_msgs.msg import Header

    from tactex_bringup.processes import NodeProcess, sigint_held, stop_all
    from tactex_common.conversions import cloud_to_msg
    from tactex_common.domains import DomainLease, ros_environment
    from tactex_common.resend import resend_until_answered
    from tactex_interfaces.srv import GetGraspAffordances

    lease, processes, context, node = None, [], rclpy.Context(), None
    try:
        if live:
            rclpy.init(context=context, signal_handler_options=SignalHandlerOptions.NO)
        else:
            lease = DomainLease()
            env = ros_environment(lease.domain_id)
            processes.append(NodeProcess('grasp', 'tactex_grasp.grasp_node', ['-r', f'__ns:={namespace}'], env,
                                         Path(log_dir) / 'grasp.log'))
            rclpy.init(context=context, domain_id=lease.domain_id, signal_handler_options=SignalHandlerOptions.NO)
        node = Node('grasps_cli', namespace=namespace, context=context)
        client = node.create_client(GetGraspAffordances, SERVICE)
        executor = rclpy.executors.SingleThreadedExecutor(context=context)
        executor.add_node(node)

        def spin(period):
            with sigint_held():
                executor.spin_once(timeout_sec=period)

        deadline = time.monotonic() + timeout
        while not client.service_is_ready():
            spin(0.1)
            if processes and not processes[0].alive():
                raise RuntimeError(f'the grasp node exited:\n{processes[0].tail()}')
            if time.monotonic() > deadline:
                raise RuntimeError(f'service {namespace.rstrip("/")}/{SERVICE} not available within {timeout:.0f} s')
        count = len(points)
        request = GetGraspAffordances.Request(
            cloud=cloud_to_msg(points, normals, np.zeros(count), np.zeros(count, dtype=int), Header(frame_id='world')),
            max_results=int(max_results))
        try:
            response = resend_until_answered(lambda: client.call_async(request), spin, resend_period,
                                             max(1.0, deadline - time.monotonic()), 'grasp service')
        except TimeoutError as error:
            raise RuntimeError(f'the grasp service did not answer in time: {error}') from None
        executor.shutdown()
        return response
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown(context=context)
        stop_all(processes)
        if lease is not None:
            lease.release()


def _error(message):
    """A command's error goes to stderr; its console (stdout) holds the results."""
    print(message, file=sys.stderr)


def grasps_command(args, console):
    """``tactex grasps BAG``: print (and optionally save) the ranked grasp affordances."""
    try:
        if args.json:
            arguments.require_output_file(args.json, '--json')
        if args.report:
            arguments.require_output_directory(args.report, '--report')
        from tactex_bringup.bag_io import require_final_cloud
        points, normals, _, _ = require_final_cloud(args.bag)
    except ValueError as error:  # an unusable bag (InputError, BagError) or output path
        _error(f'tactex grasps: {error}')
        return EXIT_USAGE
    with tempfile.TemporaryDirectory(prefix='tactex-grasps-') as log_dir:
        try:
            response = request_affordances(points, normals, args.top, args.namespace, args.live, args.timeout,
                                           log_dir, args.resend_period)
        except RuntimeError as error:
            _error(f'tactex grasps: {error}')
            return EXIT_FAILURE
    if not response.success:
        _error(f'tactex grasps: the planner refused the point set: {response.message}')
        return EXIT_FAILURE
    records = _affordance_records(response)
    table = Table(title=f'grasp affordances: {args.bag}', caption=response.message)
    for column in ('rank', 'score', 'centre', 'filters p/s/v/d/a', 'width', 'grasp points a | b [mm]'):
        table.add_column(column, justify='right')
    for r in records:
        filters = '/'.join(f'{v:.2f}' for v in r['filters'].values())
        table.add_row(str(r['rank']), f"{r['score']:.2f}", f"{r['centre_term']:.2f}", filters,
                      f"{r['width'] * 1e3:.0f} mm",
                      f"{_fmt(r['grasp_points'][0])} | {_fmt(r['grasp_points'][1])}")
    console.print(table)
    if args.json:
        arguments.write_output_json(args.json, [{k: v for k, v in r.items() if k != 'boundaries'} for r in records])
    if args.report:
        from tactex_grasp.report import render
        Path(args.report).mkdir(parents=True, exist_ok=True)
        target = Path(args.report) / 'grasps.png'
        render(target, points, records, title=f'{Path(args.bag).name}: {len(records)} grasp affordances')
        console.print(f'report: {target}')
    return 0


def _fmt(vector):
    return ' '.join(f'{v * 1e3:.0f}' for v in vector)


# ---- grasp-test ---------------------------------------------------------------------------------------------
def perturbations(trials, seed, position=0.005, yaw=math.radians(5.0)):
    """Object pose offsets (dx, dy, yaw) of the trials: the explored pose first, then seeded uniform ones."""
    rng = np.random.default_rng(seed)
    offsets = [(0.0, 0.0, 0.0)]
    for _ in range(trials - 1):
        offsets.append((float(rng.uniform(-position, position)), float(rng.uniform(-position, position)),
                        float(rng.uniform(-yaw, yaw))))
    return offsets


def lift_test(bag, trials, seed=0, config=None, top=3, planner=None):
    """Plan on the bag's final point set and lift-test the ``top`` best affordances in each trial.

    Returns the JSON-ready result: trials, top1_success_rate, top3_success_rate (a trial succeeds within the
    top 3 when one of the three best lifts), and per-trial outcomes.
    """
    from tactex_bringup.bag_io import SCENE_KEYS, read_summary, require_final_cloud
    from tactex_bringup.evaluation import scene_from_summary
    from tactex_grasp.affordances import plan_grasps
    from tactex_grasp.execution import TrialConfig, run_trial
    from tactex_grasp.hand_model import PinchModel, default_parameters
    from tactex_grasp.requests import DEFAULT_MAX_POINTS, DEFAULT_MIN_POINTS, validate_points
    from tactex_sim.hand_description import default_urdf_path

    points, normals, _, _ = require_final_cloud(bag)  # first: a path that is no bag is named so
    summary = read_summary(bag, SCENE_KEYS)
    error = validate_points(points, normals, DEFAULT_MIN_POINTS, DEFAULT_MAX_POINTS)
    if error:
        raise InputError(f'bag {bag}: {error}')
    scene_object = scene_from_summary(summary, Path(bag) / 'summary.json')
    urdf = str(default_urdf_path())
    pinch, params = planner or (None, None)
    if pinch is None:
        pinch = PinchModel(urdf)
        params = default_parameters(urdf, pinch)
    result = plan_grasps(points, normals, params, max_results=top)
    scene = (scene_object.mesh_path, scene_object.scale, scene_object.position, scene_object.orientation)
    outcomes = []
    for offset in perturbations(trials, seed):
        ranks = []
        for affordance in result.affordances:
            outcome = run_trial(urdf, pinch, scene, (affordance.grasp_point_a, affordance.grasp_point_b,
                                                     affordance.approach), config or TrialConfig(), offset, points)
            ranks.append({'success': outcome.success, 'lifted': round(outcome.lifted, 4), 'in_hand': outcome.in_hand,
                          'reason': outcome.reason, 'held': outcome.held,
                          'swing_deg': round(math.degrees(outcome.swing), 1)})
            if outcome.success:
                break
        outcomes.append({'offset': offset, 'ranks': ranks})
    top1 = [bool(o['ranks']) and o['ranks'][0]['success'] for o in outcomes]
    topk = [any(r['success'] for r in o['ranks']) for o in outcomes]
    return {'bag': str(bag), 'object': summary.get('object'), 'seed': summary.get('seed'),
            'contacts': len(points), 'faces': len(result.faces), 'affordances': len(result.affordances),
            'plan_time_s': result.compute_time, 'trials': trials,
            'top1_success_rate': float(np.mean(top1)), 'top3_success_rate': float(np.mean(topk)),
            'results': outcomes}


def grasp_test_command(args, console):
    """``tactex grasp-test BAG``: lift success of the best affordances over perturbed trials."""
    from tactex_grasp.execution import TrialConfig

    if not (math.isfinite(args.friction) and args.friction > 0 and math.isfinite(args.mass) and args.mass > 0):
        _error('tactex grasp-test: --friction and --mass must be positive numbers')
        return EXIT_USAGE
    if not (math.isfinite(args.torsional_friction) and args.torsional_friction >= 0):
        _error(f'tactex grasp-test: --torsional-friction must be a length >= 0 [m], got {args.torsional_friction}')
        return EXIT_USAGE
    try:
        if args.json:
            arguments.require_output_file(args.json, '--json')
        report = lift_test(args.bag, args.trials, args.seed, TrialConfig(
            object_mass=args.mass, friction=args.friction, torsional_friction=args.torsional_friction,
            hold_unrestable=not args.no_fixture))
    except ValueError as error:  # an unusable output path, bag or summary (InputError, BagError among them)
        _error(f'tactex grasp-test: {error}')
        return EXIT_USAGE
    table = Table(title=f'grasp test: {args.bag}')
    table.add_column('quantity')
    table.add_column('value', justify='right')
    for key in ('object', 'contacts', 'faces', 'affordances', 'trials', 'top1_success_rate', 'top3_success_rate'):
        value = report[key]
        table.add_row(key, f'{value:.2f}' if isinstance(value, float) else str(value))
    console.print(table)
    if args.json:
        arguments.write_output_json(args.json, report)
    return 0
