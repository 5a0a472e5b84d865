"""``tactex recog learn``, ``tactex recognize`` and ``tactex analyze``: recognition from recorded bags.

Only the final ``contact_cloud`` of a bag is read (it is the whole oriented point set), and only that topic
is decoded, so bags recorded with older versions of the project's own interfaces still load.
"""

import json
from pathlib import Path
import sys

import numpy as np

from tactex_bringup import arguments
from tactex_bringup.bag_io import BagError, read_summary, require_final_cloud

EXIT_OK, EXIT_USAGE = 0, 2


def bag_label(bag):
    """The object name in the bag's summary.json (text before any '__' variant suffix), or the bag's name when it
    has none; ValueError naming the file when it is there but malformed (a wrong label would go unnoticed)."""
    if not (Path(bag) / 'summary.json').exists():
        return Path(bag).name.split('__')[0]
    return str(read_summary(bag, ('object',))['object']).split('__')[0]


def register(subparsers):
    """Add the ``recog`` (``learn``), ``recognize`` and ``analyze`` sub-commands to ``subparsers``."""
    recog = subparsers.add_parser('recog', help='manage the object recognition database')
    recog_commands = recog.add_subparsers(dest='recog_command', required=True,
                                          parser_class=type(recog))
    learn = recog_commands.add_parser('learn', help='add the objects of recorded bags to a model database')
    learn.add_argument('bags', nargs='+', metavar='BAG')
    learn.add_argument('--db', required=True, help='database JSON (created when missing)')
    learn.add_argument('--label', help='label of every bag (default: the object name in its summary.json; the '
                       'bag directory\'s name for a bag without one)')
    learn.set_defaults(handler=learn_handler)

    recognize = subparsers.add_parser('recognize', help='recognise the object of a bag')
    recognize.add_argument('bag', metavar='BAG')
    recognize.add_argument('--db', required=True, help='database JSON from `tactex recog learn`')
    recognize.add_argument('--json', help='write label, confidence and alternatives here')
    recognize.set_defaults(handler=recognize_handler)

    analyze = subparsers.add_parser('analyze', help='offline figures of a bag: superquadric, Poisson surface, '
                                    'coverage curve')
    analyze.add_argument('bag', metavar='BAG')
    analyze.add_argument('--report', required=True, help='directory for analysis.png and analysis.json')
    analyze.set_defaults(handler=analyze_handler)


def _fail(message):
    """Report ``message`` as the command's error on stderr (the console is for results) and return exit 2."""
    print(f'tactex: error: {message}', file=sys.stderr)
    return EXIT_USAGE


def _model(bag):
    from tactex_recog.recognition import tactile_model

    points, normals, _, _ = require_final_cloud(bag)
    try:
        return tactile_model(points, normals), points, normals
    except ValueError as error:
        raise BagError(f'bag {bag}: {error}') from None


def learn_handler(args, console):
    """Add each bag's descriptor to the database ``--db`` (created when missing)."""
    from tactex_recog.recognition import ModelDatabase

    db_path = Path(args.db)
    try:
        arguments.require_output_file(db_path, '--db')  # before the bags are read, not after
        database = ModelDatabase.load(db_path) if db_path.exists() else ModelDatabase()
    except ValueError as error:
        return _fail(str(error))
    for bag in args.bags:
        try:
            label = args.label or bag_label(bag)
            model, points, _ = _model(bag)
        except ValueError as error:  # BagError among them
            return _fail(str(error))
        database.add(label, model.descriptor, source=str(bag))
        console.print(f'learned {label} from {bag} ({len(points)} contacts)', markup=False, highlight=False)
    db_path.parent.mkdir(parents=True, exist_ok=True)
    database.save(db_path)
    console.print(f'{db_path}: {len(database.entries)} entries, labels {", ".join(database.labels)}',
                  markup=False, highlight=False)
    return EXIT_OK


def recognize_handler(args, console):
    """Print (and optionally write as JSON) the label, confidence and ranked alternatives of a bag."""
    from tactex_recog.recognition import ModelDatabase

    try:
        if args.json:
            arguments.require_output_file(args.json, '--json')
        database = ModelDatabase.load(args.db)
        if not database.entries:
            raise ValueError(f'model database {args.db} is empty')
    except ValueError as error:
        return _fail(str(error))
    try:
        model, points, _ = _model(args.bag)
    except BagError as error:
        return _fail(str(error))
    result = database.recognize(model.descriptor)
    answer = {'bag': str(args.bag), 'contacts': int(len(points)), 'label': result.label,
              'confidence': result.confidence,
              'alternatives': [{'label': label, 'confidence': confidence, 'distance': distance}
                               for label, confidence, distance in result.ranking[1:]]}
    console.print(f'{result.label} (confidence {result.confidence:.2f}); then '
                  + ', '.join(f'{a["label"]} {a["confidence"]:.2f}' for a in answer['alternatives'][:4]),
                  markup=False, highlight=False)
    if args.json:
        arguments.write_output_json(args.json, answer, indent=1)
    return EXIT_OK


def analyze_handler(args, console):
    """Write ``analysis.png`` (superquadric over the contacts; the Poisson surface) and ``analysis.json``."""
    from tactex_bringup.report import exploration_report, report_summary

    try:
        arguments.require_output_directory(args.report, '--report')
        model, points, _ = _model(args.bag)
    except ValueError as error:  # BagError among them
        return _fail(str(error))
    # a recorded `tactex explore` run (its summary places the object) also gets the scene and coverage curve
    explored = (Path(args.bag) / 'summary.json').is_file()
    if explored:
        try:
            report_summary(args.bag)
        except ValueError as error:
            console.print(f'no scene and coverage curve: {error}', markup=False, highlight=False)
            explored = False
    report = Path(args.report)
    try:
        report.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        return _fail(f'cannot create report directory {report}: {error.strerror}')
    sq = model.fit.model
    figures = {'bag': str(args.bag), 'contacts': int(len(points)),
               'superquadric': {'sizes_m': list(sq.sizes), 'epsilons': list(sq.epsilons),
                                'center_m': list(sq.center), 'orientation_xyzw': list(sq.rotation),
                                'mean_radial_error_m': model.fit.error,
                                'inlier_fraction': model.fit.inlier_fraction},
               'poisson': {'vertices': int(len(model.mesh.vertices)), 'faces': int(len(model.mesh.faces)),
                           'area_m2': float(model.mesh.area)}}
    (report / 'analysis.json').write_text(json.dumps(figures, indent=1), encoding='utf-8')
    plot_analysis(points, sq.mesh(), model.mesh, report / 'analysis.png', title=Path(args.bag).name)
    console.print(f'{report / "analysis.png"}: superquadric a={np.round(np.array(sq.sizes) * 1e3, 1)} mm '
                  f'eps={np.round(sq.epsilons, 2)}, Poisson {len(model.mesh.faces)} faces',
                  markup=False, highlight=False)
    if explored:
        console.print(f'{exploration_report(args.bag, report)}: scene, oriented point set, coverage curve',
                      markup=False, highlight=False)
    return EXIT_OK


def plot_analysis(points, superquadric_mesh, surface_mesh, path, title=''):
    """Two 3-D panels like the paper's Fig. 4: superquadric over the contacts; the Poisson surface."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    figure = plt.figure(figsize=(11, 5))
    lower, upper = points.min(axis=0), points.max(axis=0)
    center, half = (lower + upper) / 2, 0.6 * float(np.max(upper - lower))
    panels = ((superquadric_mesh, 'superquadric and contacts', (0.55, 0.7, 0.9), True),
              (surface_mesh, 'Poisson surface', (0.85, 0.75, 0.55), False))
    for index, (mesh, name, color, show_points) in enumerate(panels, start=1):
        axes = figure.add_subplot(1, 2, index, projection='3d')
        axes.add_collection3d(Poly3DCollection(mesh.vertices[mesh.faces], facecolors=[color],
                                               alpha=0.45 if show_points else 1.0, shade=True))
        if show_points:
            axes.scatter(*points.T, s=4, c='k', depthshade=False)
        for setter, c in zip((axes.set_xlim, axes.set_ylim, axes.set_zlim), center):
            setter(c - half, c + half)
        axes.set_box_aspect((1, 1, 1))
        axes.set_title(name)
        axes.set_xlabel('x [m]')
        axes.set_ylabel('y [m]')
        axes.set_zlabel('z [m]')
    figure.suptitle(title)
    figure.tight_layout()
    figure.savefig(path, dpi=110)
    plt.close(figure)
