"""Benchmarks of the recognition core: superquadric fits, Poisson reconstruction, recognition.

Run ``python -m tactex_bringup.bench_recognition --parts explore,superquadric,poisson,synthetic,real`` from the
repository root (AMENT_PREFIX_PATH set). Writes ``bench/results/recognition*.json``, a markdown table and PNG plots.
Ground-truth meshes are used here only to make test objects and to score results, never by the recognition code
itself.
"""

import json
import os
import sys
import time
from pathlib import Path

import numpy as np
import trimesh
from scipy.spatial.transform import Rotation

# Procedural variants next to the built-ins; every object is 8-20 cm so the hand can explore it.
PROCEDURAL = {
    'cube': lambda: trimesh.creation.box(extents=(0.08, 0.08, 0.08)),
    'ellipsoid': lambda: _ellipsoid((0.05, 0.035, 0.03)),
    'capsule': lambda: trimesh.creation.capsule(height=0.06, radius=0.025, count=(32, 32)),
    'cone': lambda: trimesh.creation.cone(radius=0.045, height=0.09, sections=48),
    'slab': lambda: trimesh.creation.box(extents=(0.10, 0.09, 0.03)),
}
BUILTINS = ('receiver', 'box', 'cylinder', 'sphere', 'duck')


def _ellipsoid(radii):
    mesh = trimesh.creation.icosphere(subdivisions=4)
    mesh.apply_scale(radii)
    return mesh


def object_mesh(name):
    """Ground-truth mesh of a benchmark object centred at the origin (for making variants and metrics only)."""
    if name in PROCEDURAL:
        return PROCEDURAL[name]()
    from tactex_sim.objects import resolve_object
    mesh = resolve_object(name).world_mesh()
    mesh.apply_translation(-mesh.bounds.mean(axis=0))
    return mesh


def posed_object_file(name, rotation_deg, directory):
    """Write ``name`` rotated by xyz Euler angles [deg] as an .obj under ``directory`` and return its path."""
    mesh = object_mesh(name).copy()
    mesh.apply_transform(_rotation_matrix(rotation_deg))
    mesh.apply_translation(-mesh.bounds.mean(axis=0))
    tag = '_'.join(str(int(a)) for a in rotation_deg)
    path = Path(directory) / f'{name}__r{tag}.obj'
    path.parent.mkdir(parents=True, exist_ok=True)
    if not path.exists():
        mesh.export(path)
    return str(path)


def _rotation_matrix(rotation_deg):
    matrix = np.eye(4)
    matrix[:3, :3] = Rotation.from_euler('xyz', rotation_deg, degrees=True).as_matrix()
    return matrix


def run_explorations(jobs, bag_root, max_parallel=2, sim_time=60.0, log=print):
    """Run ``tactex explore`` for each job dict (label, object, seed, rotation), at most ``max_parallel`` at once;
    a Ctrl-C stops the running ones (their bags finalised) and starts no further one.

    Existing bags are reused. Returns the jobs with a ``bag`` key for those that succeeded.
    """
    from tactex_bringup.processes import parallel_commands
    bag_root = Path(bag_root)
    bag_root.mkdir(parents=True, exist_ok=True)
    tactex = str(Path(sys.executable).with_name('tactex'))

    def explore(job, commands):
        if (Path(job['bag']) / 'summary.json').exists():
            return job, None
        obj = posed_object_file(job['label'], job['rotation'], bag_root / 'objects')
        log(f"explore {Path(job['bag']).name}")
        started = time.monotonic()
        result = commands.run([tactex, 'explore', '--object', obj, '--sim-time', str(sim_time), '--seed',
                               str(job['seed']), '--bag', job['bag'], '--no-progress'])
        if result.returncode == 0:
            log(f"  done {Path(job['bag']).name} in {time.monotonic() - started:.0f} s")
        else:
            log(f"  FAILED {Path(job['bag']).name}: {result.stderr[-300:]}")
        return job, result.returncode

    planned = [dict(job, bag=str(bag_root / f"{job['label']}-seed{job['seed']}-r"
                                            f"{'_'.join(str(int(a)) for a in job['rotation'])}")) for job in jobs]
    with parallel_commands(max_parallel) as (pool, commands):
        return [job for job, code in pool.map(lambda job: explore(job, commands), planned) if not code]


# ---- benchmarks -------------------------------------------------------------------------------------------
def bench_superquadric(trials=20, counts=(30, 100, 300), outlier_fractions=(0.0, 0.2), seed=0):
    """Mean radial error (clean visible points, and the whole true surface) and ms per fit."""
    from tactex_recog.superquadric import fit_superquadric, sample_surface
    from tactex_recog.synthetic import half_view, random_superquadric
    rows = []
    for count in counts:
        for outliers in outlier_fractions:
            rng = np.random.default_rng(seed)
            visible, whole, cpu, wall = [], [], [], []
            for trial in range(trials):
                model = random_superquadric(rng)
                points, normals, clean = half_view(model, count, rng, outliers=outliers)
                start_wall, start_cpu = time.perf_counter(), time.process_time()
                fit = fit_superquadric(points, normals, seed=trial)
                cpu.append(time.process_time() - start_cpu)
                wall.append(time.perf_counter() - start_wall)
                visible.append(fit.model.radial_distance(clean).mean())
                whole.append(fit.model.radial_distance(sample_surface(model, 2000, rng)[0]).mean())
            rows.append({'points': count, 'outliers': outliers, 'trials': trials,
                         'mean_radial_error_mm': 1e3 * float(np.mean(visible)),
                         'median_radial_error_mm': 1e3 * float(np.median(visible)),
                         'whole_surface_radial_error_mm': 1e3 * float(np.mean(whole)),
                         'cpu_ms_per_fit': 1e3 * float(np.mean(cpu)), 'wall_ms_per_fit': 1e3 * float(np.mean(wall)),
                         'wall_ms_per_fit_median': 1e3 * float(np.median(wall))})
    return rows


def _synthetic_objects():
    """The benchmark objects as centred ground-truth meshes (8–20 cm)."""
    return {name: object_mesh(name) for name in BUILTINS + tuple(PROCEDURAL)}


def bench_poisson_synthetic(counts=(100, 200, 300, 600, 1000), seed=0):
    """Chamfer of the Poisson surface of area-uniform samples (complete coverage) against the contact count."""
    from tactex_recog.reconstruction import chamfer_distance, poisson_surface
    from tactex_recog.synthetic import mesh_samples
    rows = []
    for name, mesh in _synthetic_objects().items():
        rng = np.random.default_rng(seed)
        for count in counts:
            points, normals = mesh_samples(mesh, count, rng)
            symmetric, to_truth, from_truth = chamfer_distance(poisson_surface(points, normals), mesh)
            rows.append({'object': name, 'extent_m': float(mesh.extents.max()), 'contacts': count,
                         'chamfer_mm': 1e3 * symmetric, 'surface_to_truth_mm': 1e3 * to_truth,
                         'truth_to_surface_mm': 1e3 * from_truth})
    return rows


def load_exploration(bag):
    """(label, points, outward normals, stamps, ground-truth world mesh, summary) of a benchmark bag."""
    from tactex_bringup.bag_io import read_summary, require_final_cloud
    from tactex_bringup.cli_recog import bag_label
    from tactex_sim.objects import resolve_object
    summary = read_summary(bag, ('object_mesh',))
    points, normals, stamps, _ = require_final_cloud(bag)
    truth = resolve_object(summary['object_mesh']).world_mesh()  # benchmark bags are explored unscaled
    return bag_label(bag), points, normals, stamps, truth, summary


def _prefix(points, normals, stamps, count):
    """The first ``count`` contacts in time: the point set of a shorter exploration."""
    order = np.argsort(stamps, kind='stable')[:count]
    return points[order], normals[order]


def bench_real(bags_db, bags_test, counts=(50, 100, 200, 300, None), log=print):
    """Recognition accuracy and Poisson Chamfer on real explorations: database from ``bags_db``, queries from
    the first N contacts of each ``bags_test`` bag (None = all)."""
    from tactex_recog.reconstruction import chamfer_distance, poisson_surface
    from tactex_recog.recognition import ModelDatabase, tactile_model
    database = ModelDatabase()
    for bag in bags_db:
        label, points, normals, _, _, _ = load_exploration(bag)
        database.add(label, tactile_model(points, normals).descriptor, source=str(bag))
        log(f'learned {Path(bag).name} ({len(points)} contacts)')
    queries = []
    for bag in bags_test:
        label, points, normals, stamps, truth, summary = load_exploration(bag)
        for count in counts:
            if count is not None and count >= len(points):
                continue
            subset = _prefix(points, normals, stamps, count or len(points))
            model = tactile_model(*subset)
            result = database.recognize(model.descriptor)
            symmetric, to_truth, from_truth = chamfer_distance(model.mesh, truth)
            without_prior = chamfer_distance(poisson_surface(*subset), truth)[0]  # the baseline
            queries.append({'bag': Path(bag).name, 'label': label, 'contacts': len(subset[0]),
                            'all_contacts': count is None, 'coverage_10mm': summary.get('coverage_10mm'),
                            'extent_m': float(truth.extents.max()),
                            'predicted': result.label, 'confidence': result.confidence,
                            'alternatives': [r[0] for r in result.ranking[1:4]],
                            'chamfer_mm': 1e3 * symmetric, 'surface_to_truth_mm': 1e3 * to_truth,
                            'truth_to_surface_mm': 1e3 * from_truth, 'chamfer_without_prior_mm': 1e3 * without_prior})
            log(f"  {Path(bag).name} {len(subset[0])} contacts -> {result.label} ({result.confidence:.2f})")
    return {'database': [str(b) for b in bags_db], 'labels': database.labels, 'queries': queries}


def bench_recognition_synthetic(counts=(30, 60, 100, 200, 300), learn_count=300, per_label=2, trials=2, seed=0):
    """Accuracy on idealised explorations (area-uniform samples, random poses) against the contact count."""
    from tactex_recog.recognition import ModelDatabase, tactile_model
    from tactex_recog.synthetic import mesh_samples, posed
    rng = np.random.default_rng(seed)
    objects = _synthetic_objects()
    database = ModelDatabase()
    for name, mesh in objects.items():
        for _ in range(per_label):
            database.add(name, tactile_model(*mesh_samples(posed(mesh, rng), learn_count, rng)).descriptor)
    rows = []
    for count in counts:
        correct = 0
        for name, mesh in objects.items():
            for _ in range(trials):
                correct += database.recognize(
                    tactile_model(*mesh_samples(posed(mesh, rng), count, rng)).descriptor).label == name
        queries = trials * len(objects)
        rows.append({'contacts': count, 'queries': queries, 'accuracy': correct / queries})
    return rows


# ---- report -----------------------------------------------------------------------------------------------
def _real_summary(real):
    queries = real['queries']
    full = [q for q in queries if q['all_contacts']]
    by_count = {}
    for q in queries:
        key = 'all' if q['all_contacts'] else q['contacts']
        by_count.setdefault(key, []).append(q['predicted'] == q['label'])
    poisson = [q for q in full if q['contacts'] >= 300 and q['extent_m'] <= 0.105]
    return {'objects': len({q['label'] for q in full}), 'explorations': len(full),
            'top1_accuracy': float(np.mean([q['predicted'] == q['label'] for q in full])) if full else None,
            'top3_accuracy': float(np.mean([q['label'] in [q['predicted']] + q['alternatives'][:2] for q in full]))
            if full else None,
            'accuracy_by_contacts': {str(k): float(np.mean(v)) for k, v in by_count.items()},
            'poisson_8_10cm_300plus': {
                'explorations': len(poisson),
                'chamfer_mm_mean': float(np.mean([q['chamfer_mm'] for q in poisson])) if poisson else None,
                'surface_to_truth_mm_mean': float(np.mean([q['surface_to_truth_mm'] for q in poisson]))
                if poisson else None,
                'truth_to_surface_mm_mean': float(np.mean([q['truth_to_surface_mm'] for q in poisson]))
                if poisson else None,
                'chamfer_without_prior_mm_mean': float(np.mean([q['chamfer_without_prior_mm'] for q in poisson]))
                if poisson else None}}


def write_report(results, directory):
    """``recognition.md`` and PNG plots from the results dict."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    directory = Path(directory)
    lines = ['# Recognition benchmarks (tactex_recog)', '',
             f"Generated by `python -m tactex_bringup.bench_recognition`; "
             f"machine load during the run: {results['load_average']} (2 shared cores).", '']
    if 'superquadric' in results:
        lines += ['## Superquadric fit (synthetic half views, 0.5 mm noise)', '',
                  '| points | outliers | mean radial error [mm] | median [mm] | whole surface [mm] | CPU ms/fit '
                  '| wall ms/fit |',
                  '|---|---|---|---|---|---|---|']
        lines += [f"| {r['points']} | {r['outliers']:.0%} | {r['mean_radial_error_mm']:.2f} | "
                  f"{r['median_radial_error_mm']:.2f} | {r['whole_surface_radial_error_mm']:.2f} | "
                  f"{r['cpu_ms_per_fit']:.0f} | {r['wall_ms_per_fit']:.0f} |" for r in results['superquadric']]
        lines += ['', 'Radial error: mean distance, along the fitted model\'s rays, of the noise-free visible '
                  'samples to the fitted surface; "whole surface" uses samples of the entire true superquadric '
                  '(the hidden half is extrapolated).', '']
    if 'poisson_synthetic' in results:
        rows = results['poisson_synthetic']
        counts = sorted({r['contacts'] for r in rows})
        lines += ['## Poisson surface, complete coverage (area-uniform samples, 0.5 mm noise)', '',
                  '| contacts | ' + ' | '.join(map(str, counts)) + ' |',
                  '|---|' + '---|' * len(counts)]
        small = [r for r in rows if r['extent_m'] <= 0.105]
        lines.append('| Chamfer 8–10 cm objects [mm] | ' + ' | '.join(
            f"{np.mean([r['chamfer_mm'] for r in small if r['contacts'] == c]):.2f}" for c in counts) + ' |')
        lines.append('| Chamfer all objects [mm] | ' + ' | '.join(
            f"{np.mean([r['chamfer_mm'] for r in rows if r['contacts'] == c]):.2f}" for c in counts) + ' |')
        lines.append('')
        figure, axes = plt.subplots(figsize=(6, 4))
        for name in sorted({r['object'] for r in rows}):
            mine = [r for r in rows if r['object'] == name]
            axes.plot([r['contacts'] for r in mine], [r['chamfer_mm'] for r in mine], marker='o', label=name)
        if 'real' in results:
            real = [q for q in results['real']['queries']]
            axes.scatter([q['contacts'] for q in real], [q['chamfer_mm'] for q in real], c='k', s=8,
                         label='real explorations')
        axes.set_xscale('log')
        axes.set_xlabel('contacts')
        axes.set_ylabel('symmetric Chamfer [mm]')
        axes.legend(fontsize=6, ncol=2)
        figure.tight_layout()
        figure.savefig(directory / 'recognition_poisson.png', dpi=110)
        plt.close(figure)
    if 'real' in results:
        summary = results['real_summary']
        p = summary['poisson_8_10cm_300plus']
        lines += ['## Real explorations (60 s, `tactex explore`)', '',
                  f"Database: {len(results['real']['database'])} explorations of {len(results['real']['labels'])} "
                  f"objects ({', '.join(results['real']['labels'])}); queries: {summary['explorations']} "
                  f"explorations of {summary['objects']} objects with other seeds and poses.", '',
                  f"- top-1 accuracy: **{summary['top1_accuracy']:.0%}**, top-3: {summary['top3_accuracy']:.0%}",
                  '- accuracy by contacts (first N in time): ' + ', '.join(
                      f'{k}: {v:.0%}' for k, v in summary['accuracy_by_contacts'].items()),
                  f"- Poisson on 8–10 cm objects with ≥ 300 contacts ({p['explorations']} explorations): symmetric "
                  f"Chamfer {p['chamfer_mm_mean']:.1f} mm (surface→truth {p['surface_to_truth_mm_mean']:.1f} mm, "
                  f"truth→surface {p['truth_to_surface_mm_mean']:.1f} mm: the unexplored part of the object); "
                  f"without the superquadric shape prior {p['chamfer_without_prior_mm_mean']:.1f} mm"
                  if p['explorations'] else '- no 8–10 cm exploration with ≥ 300 contacts', '',
                  '| query | contacts | coverage@10mm | predicted | confidence | Chamfer [mm] | without prior [mm] |',
                  '|---|---|---|---|---|---|---|']
        lines += [f"| {q['bag']} | {q['contacts']} | {q['coverage_10mm']:.2f} | {q['predicted']}"
                  f"{'' if q['predicted'] == q['label'] else ' ✗'} | {q['confidence']:.2f} | {q['chamfer_mm']:.1f} | "
                  f"{q['chamfer_without_prior_mm']:.1f} |"
                  for q in results['real']['queries'] if q['all_contacts']]
        lines.append('')
    if 'recognition_synthetic' in results:
        rows = results['recognition_synthetic']
        lines += ['## Recognition, synthetic (area-uniform samples, random poses)', '',
                  '| contacts | ' + ' | '.join(str(r['contacts']) for r in rows) + ' |', '|---|' + '---|' * len(rows),
                  '| top-1 accuracy | ' + ' | '.join(f"{r['accuracy']:.0%}" for r in rows) + ' |', '']
        figure, axes = plt.subplots(figsize=(6, 4))
        axes.plot([r['contacts'] for r in rows], [r['accuracy'] for r in rows], marker='o', label='synthetic')
        if 'real' in results:
            acc = results['real_summary']['accuracy_by_contacts']
            numeric = sorted((int(k), v) for k, v in acc.items() if k != 'all')
            axes.plot([k for k, _ in numeric], [v for _, v in numeric], marker='s', label='real (prefixes)')
        axes.set_xlabel('contacts')
        axes.set_ylabel('top-1 accuracy')
        axes.set_ylim(0, 1.05)
        axes.legend()
        figure.tight_layout()
        figure.savefig(directory / 'recognition_accuracy.png', dpi=110)
        plt.close(figure)
    (directory / 'recognition.md').write_text('\n'.join(lines) + '\n', encoding='utf-8')


def exploration_plan(db_seeds=(1, 2, 3, 4), test_seeds=(11, 12)):
    """The benchmark explorations: database seeds at the canonical pose (seed 4 turned by -45° about z),
    test seeds at poses the database never saw (35° about z; 15° about x then 70° about z)."""
    labels = BUILTINS + tuple(PROCEDURAL)
    db_rotation = {4: (0, 0, -45)}
    test_rotations = [(0, 0, 35), (15, 0, 70)]
    jobs = [dict(label=l, seed=s, rotation=db_rotation.get(s, (0, 0, 0))) for s in db_seeds for l in labels]
    jobs += [dict(label=l, seed=s, rotation=test_rotations[i % 2]) for i, s in enumerate(test_seeds) for l in labels]
    return jobs


def main(argv=None):
    """Run the benchmarks (``--parts``) and write bench/results/recognition*.json, .md and .png."""
    import argparse
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument('--parts', default='superquadric,poisson,synthetic,real',
                        help='comma-separated; add "explore" to (re)run the missing benchmark explorations first')
    parser.add_argument('--bags', default='bench/bags', help='benchmark bags (see run_explorations)')
    parser.add_argument('--db-seeds', default='1,2,3,4')
    parser.add_argument('--test-seeds', default='11,12')
    parser.add_argument('--results', default='bench/results')
    args = parser.parse_args(argv)
    parts = set(args.parts.split(','))
    results_dir = Path(args.results)
    results_dir.mkdir(parents=True, exist_ok=True)
    path = results_dir / 'recognition.json'
    results = json.loads(path.read_text()) if path.exists() else {}
    results['load_average'] = [round(v, 1) for v in os.getloadavg()]
    if 'explore' in parts:
        run_explorations(exploration_plan(), args.bags)
    if 'superquadric' in parts:
        results['superquadric'] = bench_superquadric()
    if 'poisson' in parts:
        results['poisson_synthetic'] = bench_poisson_synthetic()
    if 'synthetic' in parts:
        results['recognition_synthetic'] = bench_recognition_synthetic()
    if 'real' in parts:
        bags = sorted(p for p in Path(args.bags).glob('*-seed*') if (p / 'summary.json').exists()
                      and json.loads((p / 'summary.json').read_text())['contacts'] > 0)
        seed_of = lambda p: int(p.name.split('-seed')[1].split('-')[0])  # noqa: E731
        db_seeds = {int(s) for s in args.db_seeds.split(',')}
        test_seeds = {int(s) for s in args.test_seeds.split(',')}
        results['real'] = bench_real([p for p in bags if seed_of(p) in db_seeds],
                                     [p for p in bags if seed_of(p) in test_seeds])
        results['real_summary'] = _real_summary(results['real'])
    path.write_text(json.dumps(results, indent=1), encoding='utf-8')
    write_report(results, results_dir)
    print(f'wrote {path}')


if __name__ == '__main__':
    main()
