"""The ``tactex`` command line."""

import argparse
from pathlib import Path
import signal
import sys

from rich.console import Console
from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn
from rich.table import Table

from tactex_bringup import arguments

EXIT_USAGE = 2


class _Parser(argparse.ArgumentParser):
    """argparse that reports errors in one line and exits 2."""

    def error(self, message):
        print(f'tactex: error: {message}', file=sys.stderr)
        sys.exit(EXIT_USAGE)


def build_parser():
    """The argument parser of every sub-command."""
    parser = _Parser(prog='tactex', description='Tactile exploration with dynamic potential fields (ROS 2).')
    commands = parser.add_subparsers(dest='command', required=True, parser_class=_Parser)
    explore = commands.add_parser('explore', help='explore an object by touch and record a bag')
    explore.add_argument('--object', default='receiver',
                         help='receiver, box, cylinder, sphere, duck, or a path to an .obj/.stl (metres)')
    explore.add_argument('--size', type=arguments.positive, help='rescale so the largest extent is SIZE metres (at '
                         'most 1; the default field grid takes up to about 0.4)')
    explore.add_argument('--sim-time', type=arguments.sim_time, default=60.0, help='simulated exploration time [s]')
    explore.add_argument('--seed', type=arguments.seed, default=1)
    explore.add_argument('--strategy', default='dpf+refine', choices=('dpf', 'dpf+refine', 'random'),
                         help='exploration strategy (default dpf+refine)')
    explore.add_argument('--viewpoints', type=int, choices=range(1, 5), default=4, metavar='{1..4}',
                         help='start configurations around the object that large reconfigurations of dpf+refine '
                              'cycle through (default 4; 1: always back to the start, as in the paper)')
    explore.add_argument('--skin', action=argparse.BooleanOptionalAction, default=True,
                         help='the hand with tactile skins on its phalanges and palm (default); --no-skin: the '
                              "paper's plain hand, sensors on the fingertips, phalanx pads and the palm pad only")
    explore.add_argument('--bag', help='bag directory to create (default bags/<object>-seed<N>-<time>)')
    explore.add_argument('--summary', help='also write the summary JSON here')
    explore.add_argument('--realtime', action='store_true', help='pace the simulation to the wall clock')
    explore.add_argument('--namespace', type=arguments.namespace, default='/tactex',
                         help='ROS namespace of the graph')
    explore.add_argument('--params-file', help='node parameters (default config/tactex.yaml)')
    explore.add_argument('--discovery', choices=('localhost', 'subnet'), default='localhost',
                         help='DDS discovery range (default: this host only)')
    explore.add_argument('--domain-id', type=arguments.domain_id, metavar='N',
                         help='run the graph in ROS_DOMAIN_ID N, for your own nodes to join (default: a free '
                              'private domain, so that concurrent runs never meet)')
    explore.add_argument('--recog-db', metavar='FILE',
                         help='model database (tactex recog learn) of the recognition node, for its recognize '
                              'service')
    explore.add_argument('--hold', action='store_true',
                         help='after the exploration keep the graph up, its services answering on the final point '
                              'set, until Ctrl-C or SIGTERM (then exit 0)')
    explore.add_argument('--report', metavar='DIR', help='also write exploration.png (scene, point set, coverage)')
    explore.add_argument('--foxglove', nargs='?', type=arguments.port, const=8765, default=0, metavar='PORT',
                         help='serve the run live on a Foxglove WebSocket (default port 8765)')
    explore.add_argument('--no-progress', action='store_true', help='do not draw the progress bar')
    explore.set_defaults(handler=_explore)

    bench = commands.add_parser('bench', help='benchmarks (results in bench/results)')
    benches = bench.add_subparsers(dest='bench', required=True, parser_class=_Parser)
    exploration = benches.add_parser('exploration', help='strategies × objects × seeds')
    exploration.add_argument('--strategies', nargs='+', default=['dpf+refine', 'dpf', 'random'],
                             choices=('dpf+refine', 'dpf', 'random'))
    exploration.add_argument('--objects', nargs='+', default=['receiver', 'box', 'cylinder', 'sphere', 'duck'])
    exploration.add_argument('--seeds', nargs='+', type=arguments.seed, default=[1, 2, 3])
    exploration.add_argument('--sim-time', type=arguments.sim_time, default=180.0)
    exploration.add_argument('--jobs', type=int, default=2, help='explorations run at once')
    exploration.add_argument('--out', default='bench/results')
    exploration.add_argument('--params-file', help='node parameters of every run (default config/tactex.yaml)')
    exploration.add_argument('--skin', action=argparse.BooleanOptionalAction, default=True,
                             help='every run with the skinned hand (default; --no-skin: the plain hand)')
    exploration.set_defaults(handler=_bench_exploration)
    real_time = benches.add_parser('rtf', help='the real-time factor alone: one run strict, one pipelined, and '
                                   'the physics alone (a few minutes)')
    real_time.add_argument('--object', default='receiver')
    real_time.add_argument('--seed', type=arguments.seed, default=1)
    real_time.add_argument('--out', default='bench/results')
    real_time.add_argument('--params-file', help='node parameters (default config/tactex.yaml)')
    real_time.add_argument('--repeats', type=arguments.positive_int, default=3,
                           help='measure this many times in a row and report the medians (default 3)')
    real_time.add_argument('--skin', action=argparse.BooleanOptionalAction, default=True,
                           help='the skinned hand (default; --no-skin: the plain hand)')
    real_time.set_defaults(handler=_bench_real_time)

    from tactex_bringup import cli_grasp, cli_recog, cli_tools
    cli_grasp.register(commands)
    cli_recog.register(commands)
    cli_tools.register(commands)
    return parser


def _bench_exploration(args, console):
    import yaml
    from tactex_bringup.bench_exploration import configured_max_speed, run_benchmark
    from tactex_sim.objects import resolve_object
    for spec in args.objects:
        resolve_object(spec)  # an unknown object fails now, in one line, not after an hour of runs
    if args.jobs < 1:
        raise ValueError(f'--jobs must be at least 1, got {args.jobs}')
    if args.params_file:
        if not Path(args.params_file).is_file():
            raise ValueError(f'--params-file {args.params_file}: no such file')
        try:
            configured_max_speed(args.params_file)
        except (yaml.YAMLError, KeyError, TypeError, ValueError) as error:
            raise ValueError(f'--params-file {args.params_file}: not a tactex parameter file (no /**/field '
                             f'max_speed: {error!r})') from None
    _, ratios = run_benchmark(args.out, args.strategies, args.objects, args.seeds, args.sim_time, args.jobs,
                              log=console.print, params_file=args.params_file, skin=args.skin)
    for key, value in ratios.items():
        console.print(f'{key}: {value:.3f}')
    console.print(f'results in {args.out}/exploration.md')
    return 0


def _bench_real_time(args, console):
    from tactex_bringup.bench_exploration import run_real_time_benchmark
    from tactex_sim.objects import resolve_object
    resolve_object(args.object)  # an unknown object fails now, in one line
    if args.params_file and not Path(args.params_file).is_file():
        raise ValueError(f'--params-file {args.params_file}: no such file')
    ratios = run_real_time_benchmark(args.out, args.object, args.seed, log=console.print,
                                     params_file=args.params_file, skin=args.skin, repeats=args.repeats)
    for key, value in ratios.items():
        console.print(f'{key}: {value:.3f}')
    console.print(f'results in {args.out}/real_time.md')
    return 0


def _explore(args, console):
    from tactex_bringup import evaluation
    from tactex_bringup.orchestrator import ExploreOptions, run_exploration
    from tactex_common.conversions import cloud_from_msg

    if args.summary:
        arguments.require_output_file(args.summary, '--summary')
    if args.report:
        arguments.require_output_directory(args.report, '--report')
    if args.foxglove:
        arguments.require_free_port(args.foxglove, '--foxglove')
    extra = {}
    if args.recog_db:
        from tactex_recog.recognition import ModelDatabase
        ModelDatabase.load(args.recog_db)  # a missing or malformed database fails now, in one line naming it
        extra['recognition'] = {'database_path': str(Path(args.recog_db).resolve())}
    options = ExploreOptions(object=args.object, size=args.size, sim_time=args.sim_time, seed=args.seed,
                             bag=args.bag, summary=args.summary, realtime=args.realtime, strategy=args.strategy,
                             viewpoints=args.viewpoints, skin=args.skin, namespace=args.namespace,
                             params_file=args.params_file, discovery_range=args.discovery.upper(),
                             domain_id=args.domain_id, foxglove_port=args.foxglove, extra=extra)
    progress = Progress(TextColumn('[bold]exploring'), BarColumn(), TextColumn('{task.fields[status]}'),
                        TimeElapsedColumn(), console=console, transient=True, disable=args.no_progress)
    state = {'task': None, 'samples': None, 'scored': None, 'coverage': 0.0}

    def on_progress(feedback, cloud):
        if state['task'] is None:
            state['task'] = progress.add_task('explore', total=options.sim_time, status='starting')
        if cloud is not None and cloud is not state['scored']:
            if state['samples'] is None:
                from tactex_sim.objects import resolve_object
                state['samples'] = evaluation.surface_samples(resolve_object(options.object, options.size).world_mesh())
            state['coverage'] = evaluation.coverage(cloud_from_msg(cloud)[0], state['samples'], 0.005)
            state['scored'] = cloud
        sim_time = feedback.sim_time if feedback is not None else 0.0
        contacts = cloud.width if cloud is not None else 0
        progress.update(state['task'], completed=sim_time,
                        status=f'sim {sim_time:5.1f}/{options.sim_time:.0f} s  contacts {contacts:5d}  '
                               f'coverage@5mm {state["coverage"]:.2f}')

    def hold(run, summary):
        progress.stop()
        _print_summary(console, summary, run.bag_path)
        _hold_graph(run, options.namespace, console, recognizes=bool(args.recog_db))

    with progress:
        summary = run_exploration(options, on_progress, hold if args.hold else None)
    if args.hold:
        console.print(f'graph stopped; bag {summary["bag"]}')
    else:
        _print_summary(console, summary, summary['bag'])
    if args.report:
        from tactex_bringup.report import exploration_report
        console.print(f'report: {exploration_report(summary["bag"], args.report)}')
    return 0


def _print_summary(console, summary, bag):
    table = Table(title=f'tactex explore: {summary["object"]}, seed {summary["seed"]}', show_header=False)
    for key in ('termination', 'sim_time_s', 'wall_time_s', 'real_time_factor', 'contacts', 'coverage_5mm',
                'coverage_10mm', 'chamfer_contacts_to_surface_mm'):
        table.add_row(key, str(summary[key]))
    table.add_row('bag', str(bag))
    console.print(table)


def _hold_graph(run, namespace, console, recognizes):
    """Keep the graph of ``run`` up until Ctrl-C or SIGTERM; a node that dies meanwhile ends it (GraphError).
    ``recognizes``: the recognition node has a model database (without one, ``recognize`` refuses requests)."""
    from tactex_bringup.orchestrator import GraphError, SERVICES
    stop = []
    previous = signal.signal(signal.SIGTERM, lambda _signum, _frame: stop.append(True))
    try:
        prefix = namespace.rstrip('/')
        services = [f'{prefix}/{name}' + ('' if recognizes or name != 'recognize' else ' (no --recog-db)')
                    for name in SERVICES]
        console.print(f'graph up: ROS_DOMAIN_ID={run.domain_id}, services {", ".join(services)}; the bag is '
                      'final; Ctrl-C stops it', soft_wrap=True)
        while not stop:
            try:
                run.spin(0.2)
            except GraphError:  # after a SIGTERM to the process group the nodes end too: still a stop
                if not stop:
                    raise
    except KeyboardInterrupt:
        pass
    finally:
        signal.signal(signal.SIGTERM, previous)


def main(argv=None):
    """Entry point of ``tactex``; returns the exit status."""
    args = build_parser().parse_args(argv)
    # Ctrl-C stops the graph and finalises the bag, also when started from a shell that ignores SIGINT in
    # background jobs (CI runners do): Python leaves an inherited SIG_IGN in place otherwise.
    signal.signal(signal.SIGINT, signal.default_int_handler)
    # SIGTERM (a supervisor's or CI's stop) goes Ctrl-C's way, held as SIGINT is while rclpy runs callbacks:
    # the graph stops and the bag is finalised, where the default action would end this process at once.
    terminated = []

    def on_sigterm(signum, _frame):
        terminated.append(signum)
        signal.raise_signal(signal.SIGINT)

    previous_sigterm = signal.signal(signal.SIGTERM, on_sigterm)
    try:
        return _run_command(args, terminated)
    finally:
        signal.signal(signal.SIGTERM, previous_sigterm)


def _run_command(args, terminated):
    """Run the parsed command; its errors are one line on stderr and an exit status."""
    console = Console(stderr=False)
    try:  # rclpy and pybullet load here, for a second or so: a stop meanwhile is still one line
        from tactex_bringup.orchestrator import GraphError
        from tactex_sim.objects import ObjectError
    except KeyboardInterrupt:
        return _interrupted(args, terminated)
    try:
        return args.handler(args, console)
    except (ObjectError, ValueError) as error:
        print(f'tactex: error: {error}', file=sys.stderr)
        return EXIT_USAGE
    except (FileNotFoundError, FileExistsError) as error:  # an input path missing, an output path taken
        print(f'tactex: error: {error}', file=sys.stderr)
        return EXIT_USAGE
    except OSError as error:  # a file the run could not read or write (a full disk, permissions): a failed run
        print(f'tactex: error: {error.filename}: {error.strerror}' if error.filename else f'tactex: error: {error}',
              file=sys.stderr)
        return 1
    except GraphError as error:
        print(f'tactex: error: {error}', file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        return _interrupted(args, terminated)


def _interrupted(args, terminated):
    """Say that a Ctrl-C or SIGTERM stopped the command; its exit status (128 + the signal)."""
    print(f"tactex: {'terminated' if terminated else 'interrupted'}"  # only explore runs a graph and records a bag
          + ('; the graph was stopped and the bag finalised' if args.command == 'explore' else ''), file=sys.stderr)
    return 128 + (signal.SIGTERM if terminated else signal.SIGINT)


if __name__ == '__main__':
    sys.exit(main())
