"""``tactex bag repair DIR`` and ``tactex replay BAG``: sub-commands added to the ``tactex`` parser by
:func:`register`."""

import argparse
import sys

EXIT_USAGE = 2


def _rate(text):
    """A replay speed factor: 0 (as fast as possible) or one in [replay.MIN_RATE, replay.MAX_RATE]."""
    from tactex_bringup.replay import MAX_RATE, MIN_RATE, check_rate
    try:
        return check_rate(float(text))
    except ValueError:  # not a number, or out of range (ReplayError)
        raise argparse.ArgumentTypeError(f'must be 0 (as fast as possible) or in [{MIN_RATE:g}, {MAX_RATE:g}], '
                                         f'got {text}') from None


def register(subparsers):
    """Add the ``bag`` (``repair DIR``) and ``replay`` parsers to ``subparsers``; each sets ``handler``."""
    bag = subparsers.add_parser('bag', help='bag maintenance')
    bag_commands = bag.add_subparsers(dest='bag_command', required=True, parser_class=type(bag))
    repair = bag_commands.add_parser('repair', help='recover a bag whose recorder was killed')
    repair.add_argument('dir', metavar='DIR', help='bag directory with a damaged .mcap file')
    repair.set_defaults(handler=bag_repair)

    replay = subparsers.add_parser('replay', help="republish a bag's messages with its own /clock")
    replay.add_argument('bag', metavar='BAG', help='bag directory')
    replay.add_argument('--rate', type=_rate, default=1.0, help='speed factor against the wall clock; 0: max')
    replay.add_argument('--namespace', help="publish the bag's namespace (e.g. /tactex) under this one")
    replay.add_argument('--topics', nargs='+', metavar='TOPIC',
                        help='only these topics (absolute, or relative to the bag namespace)')
    replay.add_argument('--loop', action='store_true', help='start again at the end, until Ctrl-C')
    replay.set_defaults(handler=replay_command)


def _fail(message):
    print(f'tactex: error: {message}', file=sys.stderr)
    return EXIT_USAGE


def bag_repair(args, console):
    """Handler of ``tactex bag repair DIR``: repair and print what was recovered; 2 on a bad input."""
    from tactex_bringup.bag_repair import BagRepairError, repair_bag
    try:
        result = repair_bag(args.dir)
    except BagRepairError as error:
        return _fail(error)
    if not result['repaired']:
        console.print(f'{args.dir}: intact, nothing to repair', markup=False, highlight=False)
        return 0
    console.print(f'{args.dir}: damaged: {result["damage"]}', markup=False, highlight=False, soft_wrap=True)
    console.print(f'recovered {result["recovered"]} messages on {len(result["topics"])} topics from the first '
                  f'{result["valid_bytes"]} bytes ({result["reason"] or "the data section is complete"}; '
                  f'{result["dropped_bytes"]} bytes after them not used); original kept as {result["damaged"]}',
                  markup=False, highlight=False, soft_wrap=True)
    for topic, count in sorted(result['topics'].items()):
        console.print(f'  {topic}: {count}')
    return 0


def replay_command(args, console):
    """Handler of ``tactex replay BAG``: republish until done (Ctrl-C ends a loop: 130); 2 on a bad input."""
    from tactex_bringup.bag_io import BagError
    from tactex_bringup.replay import ReplayError, replay_bag
    try:
        replay_bag(args.bag, rate=args.rate, namespace=args.namespace, topics=args.topics, loop=args.loop,
                   log=console.print)
    except (ReplayError, BagError) as error:
        return _fail(error)
    return 0
